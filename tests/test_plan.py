"""Plans: fragments joined, two-hand steps absorbing, one join step per snap by membership,
dependencies only where needed, goals in the parts' frames, merging by effect, JSON and RDF."""
import itertools
import json
from dataclasses import replace

import networkx as nx
import numpy as np
import pytest

from vrdemo.reasoner.knowledge.namespace import VR
from vrdemo.reasoner.knowledge.sparql import run_query, shipped_query
from vrdemo.reasoner.records import Connector, Header, ObjectSpec, Segment
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.taskgraph import (FramePoses, Pose, build_plan, build_task_graph, consolidate_segments,
                                       idle_activities, merge_plans, plan_to_dict, plan_warnings,
                                       pose_spread, relative_pose, task_graph_rdf_text, task_graph_to_rdf,
                                       write_task_graph)
from vrdemo.reasoner.taskgraph.consolidate import join_fragments

RULES = load_rules()
C = (0, 0, 0)


def header(*objects):
    return Header(rate_hz=10.0, hands=("left", "right"), objects=tuple(
        ObjectSpec(o, o.split("_")[0], connectors=tuple(Connector(c, C, (0, 0, 1), (0, 1, 0)) for c in cs))
        for o, cs in objects))


def seg(ch, act, f0, f1, ih=None, ao=None, objs=()):
    return Segment(ch, act, f0, f1, f0 / 10, f1 / 10, ih, ao, tuple(objs))


def hand_take(ch, obj, f0):
    """Reach for ``obj`` from frame f0, take it, carry it (30 frames)."""
    return [seg(ch, "Reach", f0, f0 + 9, ao=obj), seg(ch, "Take", f0 + 10, f0 + 14, ih=obj),
            seg(ch, "PutSomethingSomewhere", f0 + 15, f0 + 29, ih=obj)]


def join(f0, left, right, hold_left=True, hold_right=True):
    """Approach and pin (frames f0..f0+19); both hands go on holding underneath."""
    segs = [seg("both", "Approach", f0, f0 + 9, objs=(left, right)),
            seg("both", "PinInHole", f0 + 10, f0 + 19, objs=(left, right))]
    if hold_left:
        segs.append(seg("left", "PutSomethingSomewhere", f0, f0 + 19, ih=left))
    if hold_right:
        segs.append(seg("right", "PutSomethingSomewhere", f0, f0 + 19, ih=right))
    return segs


def truss():
    """node_1 in the left hand meets rod_1, then rod_2; then node_2 in the left hand meets rod_1's
    other end while the right hand holds node_1 (the issue's third join)."""
    h = header(("node_1", ["c0", "c1"]), ("node_2", ["c2"]), ("rod_1", ["a", "b"]), ("rod_2", ["a"]))
    segs = (hand_take("left", "node_1", 0) + hand_take("right", "rod_1", 0) + join(30, "node_1", "rod_1")
            + [seg("right", "Release", 50, 59)]
            + hand_take("right", "rod_2", 60) + join(90, "node_1", "rod_2")
            + [seg("right", "Release", 110, 119), seg("left", "Release", 110, 119)]
            + hand_take("right", "node_1", 120) + hand_take("left", "node_2", 120) + join(150, "node_2", "node_1")
            + [seg("left", "Release", 170, 179), seg("right", "PutSomethingSomewhere", 170, 189, ih="node_1"),
               seg("right", "Release", 190, 199)])
    snaps = [{"t": 5.0, "frame": 50, "connectors": ["rod_1.a", "node_1.c0"]},
             {"t": 11.0, "frame": 110, "connectors": ["rod_2.a", "node_1.c1"]},
             {"t": 17.0, "frame": 170, "connectors": ["node_2.c2", "rod_1.b"]}]
    return segs, snaps, h


def test_fragments_join_their_neighbours_by_the_rules_min_duration():
    runs = [seg("left", "Take", 0, 9, ih="rod"), seg("left", "PutSomethingSomewhere", 10, 10, ih="rod"),
            seg("left", "Take", 11, 20, ih="rod"), seg("left", "PutSomethingSomewhere", 21, 40, ih="rod")]
    of = lambda s: RULES.activity(s.activity, "hand").min_duration     # noqa: E731
    out = join_fragments(runs, of, 0.1)
    assert [(s.activity, s.start, s.end) for s in out] == [("Take", 0, 20), ("PutSomethingSomewhere", 21, 40)]
    # with no minimum every run stays
    assert len(join_fragments(runs, lambda s: 0.0, 0.1)) == 4
    # a fragment between runs of different kinds joins the one holding the same part
    runs = [seg("left", "Reach", 0, 9, ao="rod"), seg("left", "Release", 10, 10),
            seg("left", "Take", 11, 30, ih="rod")]
    assert [s.activity for s in join_fragments(runs, of, 0.1)] == ["Reach", "Take"]


def test_a_two_hand_step_absorbs_the_one_hand_steps_it_overlaps_and_a_grasp_is_kept():
    segs, snaps, h = truss()
    runs = consolidate_segments(segs, RULES, idle_activities(RULES), 10.0)
    for b in (r for r in runs if r.channel == "both"):
        assert not any(r.channel != "both" and r.start <= b.end and b.start <= r.end for r in runs)
    # a one-frame grasp survives (it is where the plan takes the part)
    short = [seg("left", "Reach", 0, 9, ao="rod"), seg("left", "Take", 10, 10, ih="rod"),
             seg("left", "PutSomethingSomewhere", 11, 30, ih="rod")]
    got = consolidate_segments(short, RULES, idle_activities(RULES), 10.0)
    assert [s.activity for s in got] == ["Reach", "Take", "PutSomethingSomewhere"]


def test_one_join_step_per_snap_attached_by_sub_assembly_membership():
    segs, snaps, h = truss()
    G = build_plan(segs, snaps, h)
    joins = [n for n in G if G.nodes[n]["role"] == "join"]
    assert len(joins) == 3 and not G.graph["unattached_effects"]
    got = [G.nodes[n]["effects"][0]["connectors"] for n in sorted(joins, key=lambda n: G.nodes[n]["index"])]
    assert got == [s["connectors"] for s in snaps]
    third = G.nodes[max(joins, key=lambda n: G.nodes[n]["index"])]
    assert third["needs"] == ["node_2", "node_1"]               # the hand holds node_1, the snap is rod_1's
    assert third["effects"][0]["assemblies"] == [["node_2"], ["node_1", "rod_1", "rod_2"]]
    assert third["goal"]["moved"] == "node_2" and third["goal"]["reference"] == "rod_1"
    # the old graph, by held objects, could not attach it
    assert build_task_graph(segs, snaps, h).graph["unattached_effects"][0]["connectors"] == ["node_2.c2", "rod_1.b"]


def test_an_effect_no_step_takes_is_written_and_reported():
    segs, snaps, h = truss()
    lost = {"t": 19.5, "frame": 195, "connectors": ["rod_2.b", "node_2.c3"]}
    G = build_plan(segs, snaps + [lost], h, rec_id="demo")
    assert [e["connectors"] for e in G.graph["unattached_effects"]] == [["rod_2.b", "node_2.c3"]]
    assert plan_warnings(G) == ["warning: demo: snap rod_2.b+node_2.c3 at 19.500 s is no join step's effect "
                                "(kept in the graph as unattached)"]
    g = task_graph_to_rdf(G)
    (ef,) = g.objects(None, VR.unattachedEffect)
    assert (ef, None, VR.Snap) in g and len(list(g.objects(ef, VR.joins))) == 2
    assert plan_to_dict(G)["unattached"][0]["connectors"] == ["rod_2.b", "node_2.c3"]


def _valid(G, order, segs_order):
    """A robot order: each hand's steps in the demonstrated order, every step after the
    previous step on its sub-assembly, every join after the steps that brought its parts."""
    pos = {n: i for i, n in enumerate(order)}
    for u, v in segs_order:
        if pos[u] > pos[v]:
            return False
    return True


def test_dependencies_only_where_needed_and_any_topological_order_is_a_robot_order():
    segs, snaps, h = truss()
    G = build_plan(segs, snaps, h)
    assert nx.is_directed_acyclic_graph(G) and all(e["depends"] for *_, e in G.edges(data=True))
    by = lambda **kw: [n for n in G if all(G.nodes[n].get(k) == v for k, v in kw.items())]  # noqa: E731
    (reach_node,) = [n for n in by(activity="Reach", channel="left") if G.nodes[n]["target"] == "node_1"]
    (reach_rod,) = [n for n in by(activity="Reach", channel="right") if G.nodes[n]["target"] == "rod_1"]
    # the two hands' first takes are independent branches
    assert not nx.has_path(G, reach_node, reach_rod) and not nx.has_path(G, reach_rod, reach_node)
    # what must hold in every order: same hand in time order; same sub-assembly in time order
    idx = {n: G.nodes[n]["index"] for n in G}
    must = set()
    for u, v in itertools.combinations(sorted(G, key=idx.get), 2):
        du, dv = G.nodes[u], G.nodes[v]
        if set(du["hands"]) & set(dv["hands"]):
            must.add((u, v))
    joins = sorted((n for n in G if G.nodes[n]["role"] == "join"), key=idx.get)
    for j in joins:
        for p in G.nodes[j]["effects"][0]["parts"]:
            for u in G:
                if idx[u] < idx[j] and G.nodes[u]["needs"] and p in G.nodes[u]["needs"]:
                    must.add((u, j))
    rng = np.random.default_rng(7)
    for _ in range(200):                                  # random topological orders
        indeg = {n: G.in_degree(n) for n in G}
        ready, order = [n for n in G if indeg[n] == 0], []
        while ready:
            n = ready.pop(rng.integers(len(ready)))
            order.append(n)
            for v in G.successors(n):
                indeg[v] -= 1
                if indeg[v] == 0:
                    ready.append(v)
        assert len(order) == len(G) and _valid(G, order, must)
    # and the orders differ: the plan is not one chain
    assert len(list(itertools.islice(nx.all_topological_sorts(G), 3))) == 3


def test_a_part_passed_near_makes_no_dependency():
    h = header(("rod_1", []), ("node_1", []))
    segs = (hand_take("left", "node_1", 0)
            + [seg("right", "Reach", 0, 9, ao="rod_1"), seg("right", "Take", 10, 14, ih="rod_1"),
               seg("right", "PutSomethingSomewhere", 15, 40, ih="rod_1", ao="node_1")])   # carries rod past node
    G = build_plan(segs, [], h)
    (put,) = [n for n in G if G.nodes[n]["channel"] == "right" and G.nodes[n]["object"] == "rod_1"
              and G.nodes[n]["activity"] == "PutSomethingSomewhere"]
    assert all(G.nodes[u]["channel"] == "right" for u in nx.ancestors(G, put))


def _poses(h, frames, rng):
    """Random but known poses of every hand and part at every frame."""
    def rand_pose():
        q = rng.normal(size=4)
        return rng.normal(size=3), q / np.linalg.norm(q)
    return {f: FramePoses({hd: rand_pose() for hd in h.hands}, {o.id: rand_pose() for o in h.objects})
            for f in frames}


def _compose(pa, qa, pb, qb):
    from vrdemo.reasoner.geometry import quat_multiply, quat_rotate
    return pa + quat_rotate(qa, pb), quat_multiply(qa, qb)


def test_goals_are_in_the_parts_own_frames():
    segs, snaps, h = truss()
    rng = np.random.default_rng(3)
    poses = _poses(h, range(0, 200), rng)
    G = build_plan(segs, snaps, h, poses=poses)
    take = next(d for _, d in G.nodes(data=True) if d["goal"]["type"] == "take" and d["object"] == "rod_1")
    op, oq = poses[take["start"]].objects["rod_1"]
    hp, hq = poses[take["start"]].hands[take["channel"]]
    g = take["goal"]["grasp"]
    p, q = _compose(op, oq, np.array(g["position"]), np.array(g["quaternion"]))  # object * grasp = hand
    assert np.allclose(p, hp, atol=1e-5) and abs(abs(q @ hq) - 1) < 1e-5
    j = next(d for _, d in G.nodes(data=True) if d["role"] == "join")
    goal, f = j["goal"], j["effects"][0]["frame"]
    assert goal["connectors"] == ["rod_1.a", "node_1.c0"] and (goal["moved"], goal["reference"]) == ("rod_1", "node_1")
    rp, rq = poses[f].objects["node_1"]
    mp, mq = poses[f].objects["rod_1"]
    p, q = _compose(rp, rq, np.array(goal["pose"]["position"]), np.array(goal["pose"]["quaternion"]))
    assert np.allclose(p, mp, atol=1e-5) and abs(abs(q @ mq) - 1) < 1e-5
    place = [d for _, d in G.nodes(data=True) if d["goal"]["type"] == "place"]
    last = max(place, key=lambda d: d["index"])
    assert last["goal"]["assembly"] == ["node_1", "node_2", "rod_1", "rod_2"]
    assert np.allclose(last["goal"]["pose"]["position"], poses[last["end"]].objects["node_1"][0], atol=1e-5)
    # without poses the goals still name their parts
    bare = build_plan(segs, snaps, h)
    assert all(d["goal"] for _, d in bare.nodes(data=True))
    assert next(d for _, d in bare.nodes(data=True) if d["role"] == "join")["goal"]["pose"] is None


def test_relative_pose_and_spread():
    r = relative_pose([1, 2, 3], [0, 0, 0, 1], [1, 2, 4], [0, 0, 0, 1])
    assert r == Pose((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    a = Pose((0, 0, 0), (0, 0, 0, 1))
    b = Pose((0, 0, 0), (0, 0, np.sin(np.radians(5)), np.cos(np.radians(5))))     # 10 degrees about z
    s = pose_spread([a, b])
    assert s["angle_deg"] == pytest.approx(5.0, abs=1e-3) and s["samples"] == 2 and s["position_m"] == 0


def test_merging_keeps_one_step_per_effect_with_its_count_and_spread():
    segs, snaps, h = truss()
    rng = np.random.default_rng(5)
    a = build_plan(segs, snaps, h, poses=_poses(h, range(200), rng), rec_id="a")
    swapped = [replace(s, channel={"left": "right", "right": "left"}.get(s.channel, s.channel)) for s in segs]
    b = build_plan(swapped, snaps, h, poses=_poses(h, range(200), rng), rec_id="b")
    M = merge_plans([a, b, a])
    joins = [d for _, d in M.nodes(data=True) if d["role"] == "join"]
    assert sorted(tuple(sorted(d["goal"]["connectors"])) for d in joins) == sorted(
        tuple(sorted(s["connectors"])) for s in snaps)
    assert all(d["demonstrations"] == 3 for d in joins)
    assert all(d["goal"]["pose_spread"]["samples"] == 3 and d["goal"]["pose_spread"]["position_m"] > 0
               for d in joins)
    assert M.number_of_nodes() == a.number_of_nodes() and nx.is_directed_acyclic_graph(M)
    takes = [d for _, d in M.nodes(data=True) if d["goal"]["type"] == "take"]
    assert {d["channel"] for d in takes} == {"any"}          # left in one, right in the other
    assert "grasp_spread" in takes[0]["goal"]


def test_plan_json_lists_steps_in_a_valid_order_with_goals_and_snaps(tmp_path):
    segs, snaps, h = truss()
    G = build_plan(segs, snaps, h, poses=_poses(h, range(200), np.random.default_rng(1)), rec_id="truss")
    write_task_graph(G, tmp_path / "plan.json")
    doc = json.loads((tmp_path / "plan.json").read_text())
    assert (doc["format"], doc["version"], doc["rec_id"], doc["hands"]) == ("vrdemo-plan", 1, "truss",
                                                                           ["left", "right"])
    assert doc["objects"]["rod_1"] == "rod"
    seen = set()
    for s in doc["steps"]:
        assert set(s) == {"id", "index", "activity", "role", "hand", "hands", "objects", "depends_on",
                          "t_start", "t_end", "demonstrations", "goal"}
        assert set(s["depends_on"]) <= seen
        seen.add(s["id"])
        assert (s["hand"] is None) == (len(s["hands"]) == 2)
    assert [sn["connectors"] for sn in doc["snaps"]] == [s["connectors"] for s in snaps]
    assert all(sn["step"] in seen for sn in doc["snaps"]) and doc["unattached"] == []
    j = next(s for s in doc["steps"] if s["role"] == "join")
    assert len(j["goal"]["pose"]["position"]) == 3 and len(j["goal"]["pose"]["quaternion"]) == 4


def test_rdf_carries_the_goals_as_numbers_and_the_join_goals_query_reads_them():
    segs, snaps, h = truss()
    G = build_plan(segs, snaps, h, poses=_poses(h, range(200), np.random.default_rng(2)))
    g = task_graph_to_rdf(G)
    assert len(set(g.subjects(VR.goalType, None))) == G.number_of_nodes()
    out = run_query(G, shipped_query("join_goals"), fmt="csv").splitlines()
    assert len(out) == 1 + 3
    joins = sorted((d for _, d in G.nodes(data=True) if d["role"] == "join"), key=lambda d: d["index"])
    for line, d in zip(out[1:], joins):
        cells = line.split(",")
        goal = d["goal"]
        assert cells[1:5] == [goal["moved"], goal["reference"], *goal["connectors"]]
        assert [float(c) for c in cells[5:]] == pytest.approx(goal["pose"]["position"] + goal["pose"]["quaternion"])
    # the shipped queries keep working on a plan
    joined = run_query(G, shipped_query("connectors_joined"), fmt="csv").splitlines()
    assert len(joined) == 1 + 3
    taken = run_query(G, shipped_query("objects_in_order_taken"), fmt="csv").splitlines()[1:]
    assert [r.split(",")[0] for r in taken][:2] in (["node_1", "rod_1"], ["rod_1", "node_1"])
    assert task_graph_rdf_text(G, fmt="ttl").count("vr:Pose") >= 3


def test_the_cli_writes_a_plan_for_an_executor(tmp_path, capsys):
    from vrdemo.cli import main
    from vrdemo.sim.examples import EXAMPLES_DIR
    ex = EXAMPLES_DIR / "truss_full_unity_p6.jsonl.gz"
    assert main(["reason", str(ex), "--taskgraph", str(tmp_path / "plan.json")]) == 0
    doc = json.loads((tmp_path / "plan.json").read_text())
    assert doc["rec_id"] == "truss_full_unity_p6" and len(doc["snaps"]) == 4 and doc["unattached"] == []
    assert sorted(map(sorted, (s["connectors"] for s in doc["snaps"]))) == [
        ["node_1.c0", "rod_1.a"], ["node_1.c1", "rod_2.a"], ["node_2.c2", "rod_1.b"], ["node_2.c3", "rod_3.a"]]
    steps = {s["id"]: s for s in doc["steps"]}
    assert all(steps[sn["step"]]["role"] == "join" for sn in doc["snaps"])
    # a shipped query on the recording answers from the plan
    capsys.readouterr()
    assert main(["query", str(ex), "join_goals", "--format", "csv"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 1 + 4


def test_a_pause_is_no_step_and_a_paused_approach_is_one():
    h = header(("rod_1", ["a"]), ("node_1", ["c0"]))
    segs = (hand_take("left", "node_1", 0) + hand_take("right", "rod_1", 0)
            + [seg("left", "Take", 30, 39, ih="node_1"), seg("right", "Take", 30, 39, ih="rod_1"),   # both pause
               seg("both", "Approach", 20, 29, objs=("node_1", "rod_1")),
               seg("both", "Idle", 30, 39, objs=("node_1", "rod_1")),
               seg("both", "Approach", 40, 49, objs=("node_1", "rod_1")),
               seg("both", "PinInHole", 50, 59, objs=("node_1", "rod_1"))])
    G = build_plan(segs, [{"t": 6.0, "frame": 60, "connectors": ["rod_1.a", "node_1.c0"]}], h)
    acts = [(G.nodes[n]["channel"], G.nodes[n]["activity"]) for n in sorted(G, key=lambda n: G.nodes[n]["index"])]
    assert acts.count(("both", "Approach")) == 1 and acts.count(("left", "Take")) == 1
    (app,) = [d for _, d in G.nodes(data=True) if d["activity"] == "Approach"]
    assert (app["start"], app["end"]) == (20, 49)


def test_read_poses_gives_the_recordings_poses_at_the_frames_asked_for():
    import gzip
    from vrdemo.reasoner.taskgraph import read_poses
    from vrdemo.sim.examples import EXAMPLES_DIR
    path = EXAMPLES_DIR / "truss_p1.jsonl.gz"
    with gzip.open(path, "rt") as f:
        lines = [json.loads(line) for _, line in zip(range(1202), f)]
    got = read_poses(path, [1200, 0, 10**7])             # past the end: left out
    assert sorted(got) == [0, 1200]
    for frame in (0, 1200):
        raw = lines[1 + frame]                           # line 1 is the header (z-up: no conversion)
        pos, quat = got[frame].objects["node_1"]
        assert np.allclose(pos, raw["objects"]["node_1"]["pos"]) and np.allclose(quat, raw["objects"]["node_1"]["quat"])
        hpos, _ = got[frame].hands["right"]
        assert np.allclose(hpos, raw["hands"]["right"]["pos"])


def test_an_approach_resumed_while_the_hands_keep_their_parts_is_one_step():
    # node_1 is held still, rod_1 approaches it, is carried a little off (the pair out of alpha:
    # no two-hand activity), and approaches again: the robot has one approach to make
    segs = (hand_take("left", "node_1", 0) + hand_take("right", "rod_1", 0)
            + [seg("both", "Approach", 30, 39, objs=("node_1", "rod_1")),
               seg("right", "PutSomethingSomewhere", 30, 59, ih="rod_1"),
               seg("left", "Take", 30, 89, ih="node_1"),
               seg("both", "Approach", 50, 59, objs=("node_1", "rod_1")),
               seg("both", "PinInHole", 60, 69, objs=("node_1", "rod_1"))])
    runs = consolidate_segments(segs, RULES, idle_activities(RULES), 10.0)
    both = [(s.activity, s.start, s.end) for s in runs if s.channel == "both"]
    assert both == [("Approach", 30, 59), ("PinInHole", 60, 69)]
    assert not any(r.channel == "right" and r.start <= 59 and 30 <= r.end for r in runs)   # the carry is the approach's
    # if a hand lets go of its part (or takes another) in between, they are two
    apart = [s for s in segs if not (s.channel == "left" and s.start == 30)] + [
        seg("left", "Take", 30, 42, ih="node_1"), seg("left", "Release", 43, 46),
        seg("left", "Take", 47, 89, ih="node_1")]
    runs = consolidate_segments(apart, RULES, idle_activities(RULES), 10.0)
    assert [s.activity for s in runs if s.channel == "both"] == ["Approach", "Approach", "PinInHole"]
