"""Facts: the writer's N-Triples and Turtle parse to the same triples, and back to the inputs."""
import os

import numpy as np
import pytest
from rdflib import Graph, Literal, URIRef
from rdflib.namespace import RDF

from vrdemo.reasoner.knowledge.facts import FactsError, activity_iri, resource_iri, write_facts
from vrdemo.reasoner.knowledge.facts_reader import read_facts
from vrdemo.reasoner.knowledge.namespace import DATA, DUL, SOMA, VR
from vrdemo.reasoner.records import Attributes, Connector, Header, ObjectSpec, Segment

# the IRI, not rdflib's XSD namespace at module level: pytest 9.2 looks up names on every
# module global while collecting, and the namespace warns of each name it does not define
XSD_DOUBLE = URIRef("http://www.w3.org/2001/XMLSchema#double")

HEADER = Header(rate_hz=10.0, hands=("left", "right"), task='pin "rod"\ninto node',
                objects=(ObjectSpec("rod_1", "rod", connectors=(Connector("a", (0, 0, 0), (0, 0, 1), (0, 1, 0)),)),
                         ObjectSpec("node 1", "node")))   # a space: percent-encoded in IRIs


def chunk(t, moving, in_hand, acted_on, closed, speed, both_valid, close, collide, connect, distance):
    n = len(t)
    return Attributes(line=np.arange(n) + 2 + int(t[0] * 10), t=np.array(t, float),
                      moving=np.array(moving, bool), in_hand=np.array(in_hand, np.int32),
                      acted_on=np.array(acted_on, np.int32), closed=np.array(closed, bool),
                      speed=np.array(speed, float), angular=np.array(speed, float) * 2,
                      both_valid=np.array(both_valid, bool), both_moving=np.array(moving, bool).any(axis=1),
                      close=np.array(close, bool), collide=np.array(collide, bool),
                      connect=np.array(connect, bool), distance=np.array(distance, float))


CHUNKS = [
    chunk([0.0, 0.1, 0.2], [[0, 1], [1, 1], [0, 0]], [[-1, -1], [-1, -1], [1, 0]], [[-1, 0], [1, 0], [-1, -1]],
          [[0, 0], [0, 0], [1, 1]], [[0.0, 0.5], [1e-7, 0.25], [0.0, 0.0]],
          [0, 0, 1], [0, 0, 0], [0, 0, 0], [0, 0, 0], [np.nan, np.nan, 0.3]),
    chunk([0.3, 0.4], [[1, 0], [1, 1]], [[1, 0], [1, 0]], [[-1, -1], [-1, -1]], [[1, 1], [1, 1]],
          [[0.125, 0.0], [2.5, 3.0]], [1, 1], [1, 1], [0, 1], [0, 1], [0.05, 0.0]),
]
LABELS = [
    {"left": [None, "Reach", "Take"], "right": ["Reach", "Reach", "Take"], "both": [None, None, "Idle"]},
    {"left": ["PutSomethingSomewhere"] * 2, "right": ["Take", "Take"], "both": ["Approach", "PinInHole"]},
]
SEGMENTS = [Segment("right", "Reach", 0, 1, 0.0, 0.1, object_acted_on="rod_1"),
            Segment("left", "Take", 2, 2, 0.2, 0.2, object_in_hand="node 1"),
            Segment("both", "PinInHole", 4, 4, 0.4, 0.4, objects=("node 1", "rod_1"))]


def write(tmp_path, ext):
    p = tmp_path / f"facts.{ext}"
    n = write_facts(p, HEADER, iter(CHUNKS), iter(LABELS), SEGMENTS, rec_id="rec1")
    return p, n


def test_nt_and_ttl_parse_to_the_same_triples(tmp_path):
    nt, n_nt = write(tmp_path, "nt")
    ttl, n_ttl = write(tmp_path, "ttl")
    g_nt = set(Graph().parse(nt, format="nt"))
    g_ttl = set(Graph().parse(ttl, format="turtle"))
    assert g_nt == g_ttl
    assert n_nt == n_ttl == len(g_nt)       # the count returned is the number of distinct triples
    assert "@prefix vr:" in ttl.read_text() and " ;\n" in ttl.read_text()


def test_facts_terms(tmp_path):
    g = Graph().parse(write(tmp_path, "nt")[0], format="nt")
    f2 = URIRef(DATA + "rec1/frame/2")
    hf = URIRef(DATA + "rec1/frame/2/right")
    node = URIRef(resource_iri("rec1", "object", "node 1"))
    assert str(node).endswith("/object/node%201")
    assert (f2, RDF.type, VR.Frame) in g and (hf, RDF.type, VR.HandFrame) in g
    assert (f2, RDF.type, VR.TwoHandIdle) in g                  # Idle on "both", typed with its class
    assert not list(g.triples((f2, VR.activity, None)))          # not the punned property
    assert (f2, VR.objectDistance, VR.ObjectDistance_far) in g
    assert (URIRef(DATA + "rec1/frame/0"), VR.objectDistance, None) not in g   # not both_valid
    assert (hf, VR.ofFrame, f2) in g and (f2, VR.handFrame, hf) in g
    assert (hf, VR.objectInHand, VR.ObjectInHand_Something) in g
    assert (hf, VR.holds, URIRef(resource_iri("rec1", "object", "rod_1"))) in g
    assert (hf, RDF.type, VR.Take) in g and not list(g.triples((hf, VR.activity, None)))
    assert (URIRef(DATA + "rec1/frame/2/left"), VR.holds, node) in g
    assert (URIRef(DATA + "rec1/frame/1/left"), VR.speed, Literal("1e-07", datatype=XSD_DOUBLE)) in g
    assert (f2, VR.time, Literal(0.2, datatype=XSD_DOUBLE)) in g
    seg = URIRef(DATA + "rec1/segment/2")
    assert (seg, VR.activity, VR.PinInHole) in g                # segments keep it, for queries
    # a segment is an action that executes a task individual of its SOMA task class
    assert (seg, RDF.type, VR.Segment) in g and (seg, RDF.type, SOMA.PhysicalAction) in g
    task = g.value(seg, DUL.executesTask)
    assert task == URIRef(DATA + "rec1/segment/2/task") and set(g.objects(task, RDF.type)) == {SOMA.Assembling}
    assert set(g.objects(g.value(URIRef(DATA + "rec1/segment/0"), DUL.executesTask), RDF.type)) == {SOMA.Reaching}
    assert set(g.objects(seg, VR.involves)) == {node, URIRef(resource_iri("rec1", "object", "rod_1"))}
    assert (seg, VR.startFrame, Literal(4)) in g
    rec = URIRef(DATA + "rec1")
    assert str(g.value(rec, VR.label)) == 'pin "rod"\ninto node'      # escaped and parsed back


@pytest.mark.parametrize("ext", ["nt", "ttl"])
def test_read_facts_gives_back_the_values(tmp_path, ext):
    frames, values = read_facts(write(tmp_path, ext)[0])
    assert [f["index"] for f in frames] == [0, 1, 2, 3, 4]
    ts = np.concatenate([c.t for c in CHUNKS])
    assert [f["t"] for f in frames] == ts.tolist()
    assert [f["line"] for f in frames] == np.concatenate([c.line for c in CHUNKS]).tolist()
    assert [f["activity"] for f in frames] == [None, None, "TwoHandIdle", "Approach", "PinInHole"]
    assert frames[3]["close"] and not frames[3]["collide"] and frames[4]["connect"]
    assert frames[3]["distance"] == 0.05 and "close" not in frames[0]
    objs = [o.id for o in HEADER.objects]
    k = 0
    for c, lab in zip(CHUNKS, LABELS):
        for j in range(len(c)):
            for h, hand in enumerate(HEADER.hands):
                v = values[(k, hand)]
                assert v["moving"] == bool(c.moving[j, h])
                assert v["closed"] == bool(c.closed[j, h])
                assert v["in_hand"] == (objs[c.in_hand[j, h]] if c.in_hand[j, h] >= 0 else None)
                assert v["acted_on"] == (objs[c.acted_on[j, h]] if c.acted_on[j, h] >= 0 else None)
                assert v["speed"] == c.speed[j, h] and v["angular"] == c.angular[j, h]
                assert v["activity"] == lab[hand][j]
            k += 1


def test_failure_leaves_no_partial_file(tmp_path):
    def broken():
        yield CHUNKS[0]
        raise RuntimeError("reader failed")
    p = tmp_path / "facts.nt"
    with pytest.raises(RuntimeError):
        write_facts(p, HEADER, broken(), iter(LABELS), [], rec_id="rec1")
    assert list(tmp_path.iterdir()) == []
    p.write_text("old")
    with pytest.raises(FactsError, match="labels"):
        write_facts(p, HEADER, iter(CHUNKS), [LABELS[0], {"left": [None]}], [], rec_id="rec1")
    assert p.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["facts.nt"]


def test_format_from_extension(tmp_path):
    with pytest.raises(FactsError, match="extension"):
        write_facts(tmp_path / "facts.json", HEADER, iter(CHUNKS), iter(LABELS))
    p = tmp_path / "facts.out"
    write_facts(p, HEADER, iter(CHUNKS), None, fmt="ttl")
    assert len(Graph().parse(p, format="turtle")) > 0


def test_activity_iri():
    assert activity_iri("Idle", "both") == str(VR.TwoHandIdle)
    assert activity_iri("Idle", "left") == str(VR.Idle)
    assert activity_iri("PinInHole", "both") == str(VR.PinInHole)
    assert activity_iri("Stack", "left").endswith("#Stack")     # a user's activity


def test_idle_segment_is_a_rest_not_an_action(tmp_path):
    p = tmp_path / "f.nt"
    write_facts(p, HEADER, iter(CHUNKS), iter(LABELS), [Segment("both", "Idle", 2, 2, 0.2, 0.2)], rec_id="rec1")
    g = Graph().parse(p, format="nt")
    seg = URIRef(DATA + "rec1/segment/0")
    assert set(g.objects(seg, RDF.type)) == {VR.Segment, VR.Resting}
    assert (seg, DUL.executesTask, None) not in g
