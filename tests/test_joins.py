"""Joins derived from the connector mechanism where a recording logs no snap events."""
import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from builders import header_record, split_chunk
from test_attributes import TH, min_jerk, scene
from vrdemo.reasoner.attributes import AttributeEngine, StreamingAttributes, compute_attributes, frame_inputs
from vrdemo.reasoner.attributes.joins import JoinDeriver, releases

NODE = np.array([0.4, 0.0, 1.0])
SOCKET = NODE + [0, 0, -0.025]          # node_1.c0 with the node upside down (forward +z in world)
INSERT, LET_GO, REGRASP, N = 120, 140, 170, 200
EXAMPLE = Path(__file__).parent.parent / "sim" / "examples" / "truss_p2.jsonl.gz"


def insertion(aligned=True, given_held=True, events=None, connectable=None):
    """Left holds the node; the right hand brings rod_1.a into node_1.c0, lets go at
    LET_GO and takes the rod again at REGRASP (both hands hold parts again)."""
    ends = np.concatenate([min_jerk(SOCKET + [0, 0, -0.20], SOCKET, INSERT),
                           np.tile(SOCKET, (N - INSERT, 1))])
    rod = ends - [0, 0, 0.15]
    op = np.stack([rod, np.tile(NODE, (N, 1))], axis=1)
    oq = np.tile([0, 0, 0, 1.0], (N, 2, 1))
    oq[:, 1] = [0, 1.0, 0, 0] if aligned else [0, 0, 0, 1.0]
    hp = np.stack([np.tile(NODE + [0.0, 0.03, 0.0], (N, 1)), rod], axis=1)
    hp[LET_GO:REGRASP, 1] += [0.0, -0.12, 0.0]          # the open hand moves off the rod
    grip = np.ones((N, 2), int)
    grip[LET_GO:REGRASP, 1] = 0
    held = None
    if given_held:
        held = [(1, 0)] * N
        held[LET_GO:REGRASP] = [(1, -1)] * (REGRASP - LET_GO)
    return scene(N, hp, grip=grip, obj_pos=op, obj_quat=oq, held=held, events=events,
                 connectable=connectable)


def run_batch(c, size=4096):
    engine = AttributeEngine(header_record(), TH)
    parts = list(compute_attributes(header_record(), split_chunk(c, size), TH, engine))
    return engine, np.concatenate([p.both_valid for p in parts])


def run_streaming(c):
    s = StreamingAttributes(header_record(), TH)
    out = []
    for f in frame_inputs(c):
        out += s.push(f)
    out += s.flush()
    return s.engine, np.array([f.both_valid for f in out])


def test_releases_are_grips_opening_on_a_part():
    assert releases((1, 1), (1, 0), (1, 0)) == [(1, 0)]
    assert releases((1, 1), (1, 0), (0, 0)) == [(0, 1), (1, 0)]
    assert releases((0, 1), (-1, 0), (0, 1)) == []          # nothing opened
    assert releases((1, 1), (-1, -1), (0, 0)) == []         # closed on nothing


@pytest.mark.parametrize("given_held", [True, False])
@pytest.mark.parametrize("size", [1, 7, LET_GO, 4096])      # the release on a chunk's first frame, too
def test_a_connectable_pair_let_go_snaps_once_and_joins_from_then_on(given_held, size):
    c = insertion(given_held=given_held)
    engine, valid = run_batch(c, size)
    assert engine.snaps == [{"t": float(c.t[LET_GO]), "frame": LET_GO,
                             "connectors": ["rod_1.a", "node_1.c0"], "derived": True}]
    assert engine.derived_snaps == 1
    # one sub-assembly after the snap: taking the rod again holds no pair of two
    assert valid[:LET_GO].all() and not valid[LET_GO:].any()
    s_engine, s_valid = run_streaming(c)
    assert s_engine.snaps == engine.snaps and np.array_equal(s_valid, valid)


def test_a_pair_let_go_unaligned_does_not_snap():
    c = insertion(aligned=False)            # the ends meet, the axes do not (equation 2)
    engine, valid = run_batch(c)
    assert engine.snaps == []
    assert valid[REGRASP:].all()            # still two sub-assemblies when both hands hold again
    assert run_streaming(c)[0].snaps == []


def test_a_given_connectable_decides_not_the_geometry():
    # unaligned, but the recording says the pair is connectable: it snaps
    conn = [frozenset({((0, 0), (1, 0))})] * N
    engine, _ = run_batch(insertion(aligned=False, connectable=conn))
    assert [s["connectors"] for s in engine.snaps] == [["rod_1.a", "node_1.c0"]]
    # aligned, but the recording says nothing is connectable: no snap
    engine, _ = run_batch(insertion(aligned=True, connectable=[frozenset()] * N))
    assert engine.snaps == []


def test_given_snap_events_are_used_and_nothing_is_derived():
    events = [[] for _ in range(N)]
    events[LET_GO] = [{"type": "snap", "connectors": ["rod_1.a", "node_1.c0"]}]
    engine, valid = run_batch(insertion(events=events))
    assert engine.snaps == [{"t": engine.snaps[0]["t"], "frame": LET_GO,
                             "connectors": ["rod_1.a", "node_1.c0"], "derived": False}]
    assert not valid[LET_GO:].any()


def test_a_snap_event_after_derived_joins_withdraws_them():
    # the release derives a join; a later snap event says the recording logs snaps:
    # the derived join is withdrawn, the sub-assemblies are the given snaps' alone
    events = [[] for _ in range(N)]
    events[REGRASP + 10] = [{"type": "snap", "connectors": ["rod_1.b", "node_1.c0"]}]
    for engine, _ in (run_batch(insertion(events=events)), run_streaming(insertion(events=events))):
        assert [(s["frame"], s["derived"]) for s in engine.snaps] == [(REGRASP + 10, False)]
        assert [(s["frame"], s["derived"]) for s in engine.withdrawn] == [(LET_GO, True)]
        assert engine.given_snaps and engine.asm.find(0) == engine.asm.find(1)


def test_the_nearest_connectable_pair_snaps():
    three = [{"id": "rod_1", "type": "rod", "size": [0.02, 0.02, 0.3],
              "connectors": [{"id": "a", "pos": [0, 0, 0.15], "forward": [0, 0, 1], "up": [0, 1, 0]}]},
             {"id": "node_1", "type": "node", "size": [0.05, 0.05, 0.05],
              "connectors": [{"id": "c0", "pos": [0, 0, 0], "forward": [0, 0, 1], "up": [0, 1, 0]},
                             {"id": "c1", "pos": [0, 0, 0], "forward": [0, 0, 1], "up": [0, 1, 0]}]}]
    eps = TH.epsilon_d
    three[1]["connectors"][1]["pos"] = [0, 0, 0.5 * eps]
    d = JoinDeriver(header_record(objects=three), TH)
    pos = np.array([[0.0, 0.0, -0.15 - 0.2 * eps], [0.0, 0.0, 0.0]])   # rod_1.a 0.2 eps from c0, 0.7 from c1
    quat = np.tile([0, 0, 0, 1.0], (2, 1))
    a, b = d.snap_for((0,), pos, quat)
    assert (d.names[a], d.names[b]) == ("rod_1.a", "node_1.c0")
    assert d.snap_for((1,), pos, quat) is not None               # either side may be let go
    assert d.snap_for((0, 1), pos, quat) is None                 # one sub-assembly: nothing to join


def test_the_kernel_finds_the_pair_the_plain_connector_test_finds():
    # kernels.nearest_connectable (every derived join) against geometry.connector_test,
    # the readable equations 1 and 2, on random connectors near each other
    from vrdemo.reasoner.attributes import kernels
    from vrdemo.reasoner.geometry import connector_test, connector_world
    rng = np.random.default_rng(5)
    eps_d, eps_cos = 0.05, 0.3
    found = 0
    for _ in range(300):
        O, C = 3, 6
        pos = rng.uniform(-0.03, 0.03, (O, 3))
        q = np.tile([0, 0, 0, 1.0], (O, 1)) + rng.normal(0, 0.15, (O, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        owner = rng.integers(0, O, C)
        local = np.zeros((C, 3, 3))
        local[:, 0] = rng.uniform(-0.02, 0.02, (C, 3))
        local[:, 1], local[:, 2] = [0, 0, 1.0], [0, 1.0, 0]
        inside = owner == 0
        out = np.empty(2, np.int64)
        kernels.nearest_connectable(pos, kernels.object_axes(q), owner, local, inside, eps_d, eps_cos, out)
        w = [connector_world(pos[owner[c]], q[owner[c]], *local[c]) for c in range(C)]
        ok = [(np.linalg.norm(w[a][0] - w[b][0]), a, b) for a in range(C) for b in range(C)
              if inside[a] and not inside[b]
              and connector_test(w[a][0], w[b][0], w[a][1], w[b][1], w[a][2], w[b][2],
                                 epsilon_d=eps_d, epsilon_cos=eps_cos)]
        want = min(ok)[1:] if ok else (-1, -1)
        assert tuple(out.tolist()) == want
        found += bool(ok)
    assert 30 < found < 270                 # both answers are exercised


def _copy_without(src, dst, fields):
    with gzip.open(src, "rt") as f, gzip.open(dst, "wt") as g:
        g.write(f.readline())
        for line in f:
            d = json.loads(line)
            for k in fields:
                d.pop(k, None)
            g.write(json.dumps(d) + "\n")
    return dst


@pytest.fixture(scope="module")
def example_runs(tmp_path_factory):
    """A shipped example reasoned as it is, without its snap events, and without
    held/contacts/connectable/events (every one of them derived)."""
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.reasoner.tree import load_model
    model = load_model(None, load_rules())
    d = tmp_path_factory.mktemp("stripped")
    runs = {"given": reason(EXAMPLE, model)}
    for name, fields in (("no_events", ["events"]), ("bare", ["held", "contacts", "connectable", "events"])):
        runs[name] = reason(_copy_without(EXAMPLE, d / f"{name}.jsonl.gz", fields), model)
    return model, runs


@pytest.mark.parametrize("variant", ["no_events", "bare"])
def test_an_example_without_snap_events_has_the_same_joins(example_runs, variant):
    _, runs = example_runs
    given, derived = runs["given"].snaps, runs[variant].snaps
    assert len(given) >= 2 and not any(s["derived"] for s in given)
    assert all(s["derived"] for s in derived)
    assert [frozenset(s["connectors"]) for s in derived] == [frozenset(s["connectors"]) for s in given]
    # the same release: within a few frames (the grip opens where the engine snapped)
    assert all(abs(a["frame"] - b["frame"]) <= 3 for a, b in zip(derived, given))


def test_the_report_and_the_plan_say_the_joins_were_derived(example_runs):
    from vrdemo.reasoner.report import report_lines
    from vrdemo.reasoner.taskgraph import plan_to_dict, task_graph_from_results
    model, runs = example_runs
    n = len(runs["no_events"].snaps)
    assert any(f"{n} joins derived from the connector mechanism" in line
               for line in report_lines(runs["no_events"]))
    assert not any("derived from" in line for line in report_lines(runs["given"]))
    plans = {name: plan_to_dict(task_graph_from_results([runs[name]], model.rules))
             for name in ("given", "no_events")}
    for name, derived in (("given", False), ("no_events", True)):
        snaps = plans[name]["snaps"] + plans[name]["unattached"]
        assert len(snaps) == len(runs[name].snaps)
        assert all(s["derived"] is derived for s in snaps)
    # join steps name the same connector pairs as with the events
    joined = {name: [frozenset(s["connectors"]) for s in p["snaps"] if s["step"]] for name, p in plans.items()}
    assert joined["no_events"] == joined["given"] and joined["given"]


@pytest.mark.parametrize("fmt", ["ttl", "nt"])
def test_the_task_graph_rdf_says_which_joins_were_derived(example_runs, fmt):
    import rdflib
    from vrdemo.reasoner.knowledge.namespace import VR
    from vrdemo.reasoner.taskgraph import task_graph_from_results, task_graph_rdf_text
    model, runs = example_runs
    for name, derived in (("given", False), ("no_events", True)):
        g = rdflib.Graph().parse(data=task_graph_rdf_text(task_graph_from_results([runs[name]], model.rules),
                                                         fmt=fmt), format="turtle" if fmt == "ttl" else "nt")
        snaps = set(g.subjects(rdflib.RDF.type, VR.Snap))
        assert len(snaps) == len(runs[name].snaps)
        assert [g.value(s, VR.derived).toPython() for s in snaps] == [derived] * len(snaps)


def test_online_recogniser_derives_the_joins_the_pipeline_derives(example_runs, tmp_path):
    from builders import online_labels
    model, runs = example_runs
    path = _copy_without(EXAMPLE, tmp_path / "no_events.jsonl.gz", ["events"])
    online, labels = online_labels(path, model)
    res = runs["no_events"]
    assert res.snaps and all(s["derived"] for s in res.snaps)
    assert online.snaps == res.snaps and online.withdrawn == []
    assert [x.both for x in labels] == res.labels("both")


def test_joins_withdrawn_when_snap_events_begin_late_are_reported(example_runs, tmp_path):
    # A recording that logs its second snap but not its first: the first join is derived at its
    # release, then withdrawn when the first snap event says the recording logs its own snaps.
    # The report and the segments document say so; nothing is withdrawn silently.
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.report import report_lines, segments_document
    model, runs = example_runs
    given = runs["given"].snaps
    dst = tmp_path / "late.jsonl.gz"
    with gzip.open(EXAMPLE, "rt") as f, gzip.open(dst, "wt") as g:
        g.write(f.readline())
        for line in f:
            d = json.loads(line)
            if any(e.get("type") == "snap" and e["connectors"] == given[0]["connectors"]
                   for e in d.get("events") or []):
                d.pop("events")
            g.write(json.dumps(d) + "\n")
    res = reason(dst, model)
    assert [s["connectors"] for s in res.snaps] == [s["connectors"] for s in given[1:]]
    assert [(frozenset(s["connectors"]), s["derived"]) for s in res.withdrawn] == [
        (frozenset(given[0]["connectors"]), True)]
    lines = report_lines(res)
    said = [line for line in lines[1:] if "withdrawn" in line]
    assert len(said) == 1 and said[0].startswith("  1 derived join withdrawn") and \
        f"t = {given[1]['t']:.3f} s" in said[0], lines
    assert segments_document(res, dst)["withdrawn_snaps"] == res.withdrawn
    from builders import online_labels
    online, _ = online_labels(dst, model)                   # the online form says the same
    assert online.snaps == res.snaps and online.withdrawn == res.withdrawn
    assert not runs["given"].withdrawn and "withdrawn" not in " ".join(report_lines(runs["given"])[1:])
