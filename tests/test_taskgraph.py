"""Task graph: steps, edges and snap effects of a small demonstration; merge; exports."""
import json
import shutil
import subprocess
from pathlib import Path

import networkx as nx
import pytest
from rdflib import Graph, URIRef

from vrdemo.reasoner.knowledge.namespace import DATA, VR
from vrdemo.reasoner.records import Connector, Header, ObjectSpec, Segment
from vrdemo.reasoner.taskgraph import (TaskGraphError, build_task_graph, merge_task_graphs,
                                       task_graph_to_dot, task_graph_to_rdf, transitive_reduction,
                                       write_task_graph)

DEMO = Path(__file__).parent / "data" / "rdf" / "demo.json"


def load_demo(path=DEMO):
    d = json.loads(Path(path).read_text())
    segs = [Segment(c, a, s, e, ts, te, ih, ao, tuple(o)) for c, a, s, e, ts, te, ih, ao, o in d["segments"]]
    header = Header(rate_hz=10.0, hands=tuple(d["hands"]), objects=tuple(
        ObjectSpec(o["id"], o["type"], connectors=tuple(Connector(c, (0, 0, 0), (0, 0, 1), (0, 1, 0))
                                                        for c in o["connectors"])) for o in d["objects"]))
    return segs, d["snaps"], header


@pytest.fixture
def demo():
    segs, snaps, header = load_demo()
    return build_task_graph(segs, snaps, header)


def test_steps_leave_idle_out_and_follow_start_time(demo):
    acts = [(demo.nodes[n]["activity"], demo.nodes[n]["channel"]) for n in sorted(demo, key=lambda n: demo.nodes[n]["index"])]
    assert acts == [("Reach", "right"), ("Reach", "left"), ("Take", "left"), ("Take", "right"),
                    ("PutSomethingSomewhere", "left"), ("PutSomethingSomewhere", "right"),
                    ("Approach", "both"), ("PinInHole", "both"), ("PutSomethingSomewhere", "left"),
                    ("Release", "right")]
    s2 = demo.nodes["s2"]
    assert (s2["object"], s2["target"], s2["objects"], s2["t_start"], s2["t_end"], s2["segment"]) == \
        ("node_1", None, ["node_1"], 0.6, 1.0, 2)
    assert demo.nodes["s1"]["target"] == "node_1"
    assert demo.nodes["s7"]["objects"] == ["node_1", "rod_1"] and demo.nodes["s7"]["hands"] == ["left", "right"]


def test_next_edges(demo):
    nxt = {(u, v) for u, v, e in demo.edges(data=True) if e["next"]}
    chain = {(f"s{i}", f"s{i + 1}") for i in range(9)}
    assert chain <= nxt                                  # all steps by start time
    assert ("s0", "s3") in nxt and "right" in demo.edges["s0", "s3"]["next_on"]   # on the right hand
    assert ("s7", "s9") in nxt                           # right hand after PinInHole
    assert nx.is_directed_acyclic_graph(demo)


def test_depends_on_hand_object_and_snap(demo):
    dep = {(u, v): set(e["reasons"]) for u, v, e in demo.edges(data=True) if e["depends"]}
    assert dep[("s1", "s2")] == {"hand:left", "object:node_1"}
    assert dep[("s0", "s3")] == {"hand:right", "object:rod_1"}
    assert dep[("s6", "s7")] >= {"hand:left", "hand:right", "object:node_1", "object:rod_1", "snap"}
    assert dep[("s7", "s9")] == {"hand:right"}           # Release holds nothing
    assert ("s2", "s3") not in dep                      # different hands and objects: order only
    assert set(demo.predecessors("s7")) == {"s6"}


def test_snap_effect_on_the_pin_in_hole_it_ends(demo):
    assert demo.nodes["s7"]["effects"] == [{"type": "snap", "connectors": ["rod_1.a", "node_1.c0"],
                                            "t": 2.9, "frame": 29, "derived": False}]
    assert all(not demo.nodes[n]["effects"] for n in demo if n != "s7")
    segs, _, header = load_demo()
    G = build_task_graph(segs, [{"t": 9.0, "frame": 90, "connectors": ["rod_1.b", "x.y"]}], header)
    assert G.graph["unattached_effects"][0]["connectors"] == ["rod_1.b", "x.y"]


def test_snap_edges_from_both_parts_preceding_steps():
    segs = [Segment("left", "Take", 0, 4, 0.0, 0.4, object_in_hand="node"),
            Segment("right", "Take", 5, 9, 0.5, 0.9, object_in_hand="rod"),
            Segment("both", "PinInHole", 10, 14, 1.0, 1.4, objects=("node", "rod"))]
    G = build_task_graph(segs, [{"t": 1.4, "frame": 14, "connectors": ["rod.a", "node.b"]}])
    assert "snap" in G.edges["s0", "s2"]["reasons"] and "snap" in G.edges["s1", "s2"]["reasons"]


def demo_order(first, second):
    """Reach and Take one object with one hand, then the other with the other hand, then pin."""
    def hand_steps(hand, obj, t):
        return [Segment(hand, "Reach", int(t * 10), int(t * 10) + 4, t, t + 0.4, object_acted_on=obj),
                Segment(hand, "Take", int(t * 10) + 5, int(t * 10) + 9, t + 0.5, t + 0.9, object_in_hand=obj)]
    return (hand_steps(first[0], first[1], 0.0) + hand_steps(second[0], second[1], 1.0)
            + [Segment("both", "PinInHole", 20, 24, 2.0, 2.4, objects=("node", "rod"))])


def test_merge_keeps_only_agreed_order():
    a = build_task_graph(demo_order(("left", "node"), ("right", "rod")), [], rec_id="a")
    b = build_task_graph(demo_order(("left", "rod"), ("right", "node")), [], rec_id="b")   # other order, hands swapped
    M = merge_task_graphs([a, b])
    assert M.number_of_nodes() == 5
    assert all(M.nodes[n]["demonstrations"] == 2 for n in M)
    key = {(M.nodes[n]["activity"], tuple(M.nodes[n]["objects"])): n for n in M}
    rn, tn, rr, tr, pin = (key[("Reach", ("node",))], key[("Take", ("node",))], key[("Reach", ("rod",))],
                           key[("Take", ("rod",))], key[("PinInHole", ("node", "rod"))])
    assert M.nodes[tn]["channel"] == "any"                # left in a, right in b
    assert set(M.edges) == {(rn, tn), (rr, tr), (tn, pin), (tr, pin)}
    assert not M.has_edge(tn, rr) and not M.has_edge(tr, rn)   # the two demonstrations disagree
    assert M.edges[tn, pin]["agreed"] == 2


def test_merge_counts_steps_only_some_demonstrations_had():
    a = build_task_graph(demo_order(("left", "node"), ("right", "rod")), [])
    segs = demo_order(("left", "node"), ("right", "rod"))
    segs.append(Segment("right", "Release", 25, 29, 2.5, 2.9))
    b = build_task_graph(segs, [])
    M = merge_task_graphs([a, b, a])
    rel = [n for n in M if M.nodes[n]["activity"] == "Release"]
    assert len(rel) == 1 and M.nodes[rel[0]]["demonstrations"] == 1
    assert M.graph["demonstrations"] == 3
    with pytest.raises(TaskGraphError):
        merge_task_graphs([])


def test_transitive_reduction_matches_networkx():
    G = nx.DiGraph([(0, 1), (1, 2), (0, 2), (2, 3), (0, 3), (1, 4), (4, 3), (1, 3)])
    assert set(transitive_reduction(G).edges) == set(nx.transitive_reduction(G).edges)
    chain = nx.DiGraph([(i, j) for i in range(300) for j in range(i + 1, min(i + 4, 300))])
    assert set(transitive_reduction(chain).edges) == {(i, i + 1) for i in range(299)}


def test_rdf_export(demo):
    g = task_graph_to_rdf(demo)
    step = lambda i: URIRef(DATA + f"demo/step/{i}")   # noqa: E731
    assert (step(7), VR.activity, VR.PinInHole) in g
    assert (step(0), VR.next, step(1)) in g
    assert (step(7), VR.dependsOn, step(6)) in g and (step(6), VR.dependsOn, step(7)) not in g
    assert (step(2), VR.segment, URIRef(DATA + "demo/segment/2")) in g
    effect = g.value(step(7), VR.effect)
    assert (effect, None, VR.Snap) in g and len(list(g.objects(effect, VR.joins))) == 2
    assert len(list(g.objects(None, VR.step))) == 10


def test_write_formats(demo, tmp_path):
    for ext in ("ttl", "nt", "graphml", "dot", "png"):
        write_task_graph(demo, tmp_path / f"g.{ext}")
    assert set(Graph().parse(tmp_path / "g.ttl", format="turtle")) == set(task_graph_to_rdf(demo))
    assert set(Graph().parse(tmp_path / "g.nt", format="nt")) == set(task_graph_to_rdf(demo))
    H = nx.read_graphml(tmp_path / "g.graphml")
    assert H.number_of_nodes() == 10 and json.loads(H.nodes["s7"]["effects"])[0]["type"] == "snap"
    dot = (tmp_path / "g.dot").read_text()
    assert dot.startswith("digraph") and '"s6" -> "s7"' in dot and "PinInHole" in dot
    assert task_graph_to_dot(demo) == dot
    assert (tmp_path / "g.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(TaskGraphError, match="unknown"):
        write_task_graph(demo, tmp_path / "g.xyz")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"g.{e}" for e in ("ttl", "nt", "graphml", "dot", "png"))


def test_a_failed_write_leaves_the_old_file_and_no_temporary(demo, tmp_path, monkeypatch):
    # the write fails at its very end, when the file would take its name: a
    # writer that wrote in place would already have replaced the old file
    from vrdemo.reasoner import atomic, taskgraph
    from vrdemo.cli import TASKGRAPH_FORMATS
    assert TASKGRAPH_FORMATS == taskgraph.FORMATS

    def no_rename(src, dst):
        raise OSError("disk full")
    for ext in ("ttl", "nt", "dot", "graphml", "png"):
        p = tmp_path / f"g.{ext}"
        p.write_text("old")
        with monkeypatch.context() as m:
            m.setattr(atomic.os, "replace", no_rename)
            with pytest.raises(OSError, match="disk full"):
                write_task_graph(demo, p)
        assert p.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.dot", "g.graphml", "g.nt", "g.png", "g.ttl"]


@pytest.mark.skipif(shutil.which("dot") is None, reason="needs graphviz dot")
def test_dot_renders_with_graphviz(demo):
    svg = subprocess.run(["dot", "-Tsvg"], input=task_graph_to_dot(demo), text=True, check=True,
                         capture_output=True).stdout
    # every step is drawn, and the snap's pin-in-hole with it
    assert svg.count('class="node"') == demo.number_of_nodes() and "PinInHole" in svg


# --------------------------------------------------------------------------- vocabulary from the rules

def _with_roles(**roles):
    """The packaged rules with the given activities' roles changed."""
    from dataclasses import replace
    from vrdemo.reasoner.rules import load_rules
    rules = load_rules()
    return replace(rules, activities=tuple(replace(a, role=roles.get(a.name, a.role)) for a in rules.activities))


def test_idle_steps_are_the_rules_idle_activities():
    from vrdemo.reasoner.taskgraph import idle_activities
    segs, snaps, header = load_demo()
    assert sorted(idle_activities()) == ["Idle", "TwoHandIdle"]
    rules = _with_roles(Release="idle")
    assert "Release" in idle_activities(rules)
    G = build_task_graph(segs, snaps, header, rules=rules)
    assert [G.nodes[n]["activity"] for n in G].count("Release") == 0
    assert build_task_graph(segs, snaps, header).number_of_nodes() == G.number_of_nodes() + 1
    # the ontology's name of two-hand Idle (facts read back carry it) is no step either
    G = build_task_graph([Segment("both", "TwoHandIdle", 0, 9, 0.0, 0.9),
                          Segment("left", "Take", 0, 9, 0.0, 0.9, object_in_hand="rod")])
    assert [G.nodes[n]["activity"] for n in G] == ["Take"]


def test_snaps_attach_to_the_rules_join_activity():
    segs, snaps, header = load_demo()
    rules = _with_roles(PinInHole="action", Approach="join")
    # Approach (frames 20-24) is the join now; the snap at frame 29 ends nearest to it
    G = build_task_graph(segs, snaps, header, rules=rules)
    assert G.nodes["s6"]["activity"] == "Approach" and G.nodes["s6"]["effects"][0]["connectors"] == \
        ["rod_1.a", "node_1.c0"]
    assert not G.nodes["s7"]["effects"]
    G = build_task_graph(segs, snaps, header, rules=_with_roles(PinInHole="action"))
    assert G.graph["unattached_effects"][0]["connectors"] == ["rod_1.a", "node_1.c0"]


def test_picture_colours_come_from_the_rules():
    from dataclasses import replace
    from vrdemo.reasoner.taskgraph import box_colour
    rules = _with_roles()
    assert box_colour("Take", rules, lighten=0.0) == rules.colour("Take") != ""
    assert box_colour("Take", rules, lighten=1.0) == "#ffffff"
    red = replace(rules, activities=tuple(replace(a, colour="#ff0000") if a.name == "Take" else a
                                          for a in rules.activities))
    assert box_colour("Take", red) == "#ffa6a6" and box_colour("Take", red) != box_colour("Take", rules)
    assert box_colour("NoSuchActivity", rules) == "#eeeeee"


def test_task_graph_from_results_one_or_merged():
    from types import SimpleNamespace
    from vrdemo.reasoner.taskgraph import task_graph_from_results
    segs, snaps, header = load_demo()
    one = SimpleNamespace(segments=segs, snaps=snaps, header=header, source="/data/truss_p9.jsonl.gz")
    G = task_graph_from_results([one])
    assert G.graph["rec_id"] == "truss_p9" and G.graph["demonstrations"] == 1
    from vrdemo.reasoner.taskgraph import build_plan
    assert nx.utils.graphs_equal(G, build_plan(segs, snaps, header, rec_id="truss_p9"))   # no file: no poses
    M = task_graph_from_results([one, one])
    assert M.graph["demonstrations"] == 2 and M.number_of_nodes() == G.number_of_nodes()
    assert all(M.nodes[n]["demonstrations"] == 2 for n in M)
    with pytest.raises(TaskGraphError, match="no demonstrations"):
        task_graph_from_results([])
