"""The plan's quality bar on every shipped example: one join step per snap, every
snapped connector pair named, at most 1.25 times as many steps as true non-idle segments."""
import pytest

from vrdemo.reasoner.tree import load_model
from vrdemo.reasoner.pipeline import reason
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.taskgraph import task_graph_from_results
from vrdemo.sim.examples import EXAMPLES_DIR

RULES = load_rules()
EXAMPLES = sorted(EXAMPLES_DIR.glob("*.jsonl.gz"))


@pytest.fixture(scope="module")
def results():
    model = load_model(None, RULES)
    return {p.name: reason(p, model) for p in EXAMPLES}


def true_segments(res) -> int:
    """Runs of one non-idle truth label, every channel."""
    idle = RULES.with_role("idle")
    n = 0
    for col in res.truth.values():
        prev = object()
        for x in col:
            x = RULES.name_of(x) if x else x
            if x != prev and x and x not in idle:
                n += 1
            prev = x
    return n


def test_every_shipped_example_is_measured():
    assert len(EXAMPLES) >= 11


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name.split(".")[0])
def test_plan_meets_the_quality_bar(results, path):
    res = results[path.name]
    G = task_graph_from_results([res], RULES)
    joins = [n for n in G if G.nodes[n]["role"] == "join"]
    assert res.snaps and len(joins) == len(res.snaps)
    named = [tuple(sorted(e["connectors"])) for n in joins for e in G.nodes[n]["effects"]]
    assert sorted(named) == sorted(tuple(sorted(s["connectors"])) for s in res.snaps)
    assert not G.graph["unattached_effects"]
    assert len(G) <= 1.25 * true_segments(res)
    # every part a hand held is taken (a regrasp is a second take), by a step whose goal has the grasp
    takes = [d["goal"] for _, d in G.nodes(data=True) if d["goal"]["type"] == "take"]
    assert {g["object"] for g in takes} == {s.object_in_hand for s in res.segments if s.object_in_hand}
    assert all(g["grasp"] is not None for g in takes)
    # any topological order is a robot order: each hand's steps stay in order, each join after
    # the takes of the parts it joins; and the hands' first steps are not ordered
    import networkx as nx
    order = sorted(G, key=lambda n: G.nodes[n]["index"])
    for h in G.graph["hands"]:
        on = [n for n in order if h in G.nodes[n]["hands"]]
        assert all(nx.has_path(G, u, v) for u, v in zip(on, on[1:]))
    for j in joins:
        parts = set(G.nodes[j]["effects"][0]["parts"])
        for n in order:
            if G.nodes[n]["goal"]["type"] == "take" and G.nodes[n]["object"] in parts and \
                    G.nodes[n]["index"] < G.nodes[j]["index"]:
                assert nx.has_path(G, n, j)
    firsts = [next(n for n in order if G.nodes[n]["hands"] == [h]) for h in G.graph["hands"]]
    assert not nx.has_path(G, firsts[0], firsts[1]) and not nx.has_path(G, firsts[1], firsts[0])
    # goals carry poses read from the recording
    assert all(G.nodes[n]["goal"]["pose"] is not None for n in joins)


def test_merging_eight_demonstrations_keeps_one_step_per_join(results):
    truss = [results[p.name] for p in EXAMPLES if p.name.startswith("truss_p")]
    assert len(truss) == 8
    M = task_graph_from_results(truss, RULES)
    joins = [d for _, d in M.nodes(data=True) if d["role"] == "join"]
    assert sorted(tuple(sorted(d["goal"]["connectors"])) for d in joins) == [
        ("node_1.c0", "rod_1.a"), ("node_1.c1", "rod_2.a")]
    assert [d["demonstrations"] for d in joins] == [8, 8]
    # the same person-independent goal: the rod's pose in the node's frame at the snap agrees
    assert all(d["goal"]["pose_spread"]["position_m"] < 0.005 for d in joins)
