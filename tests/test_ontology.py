"""The core ontology, the generated activity definitions and the owlready2 adapter."""
from __future__ import annotations

import socket
import subprocess
import sys
from pathlib import Path

import pytest
from builders import have_java
from rdflib import Graph, Literal, URIRef
from rdflib.collection import Collection
from rdflib.compare import isomorphic
from rdflib.namespace import OWL, RDF, RDFS

from vrdemo.reasoner.knowledge import ontology_gen as gen
from vrdemo.reasoner.knowledge.namespace import (BASE, DUL, ONTOLOGY_IRI, SOMA,
                                       VERSION_IRI, VR)
from vrdemo.reasoner.knowledge import owl
from vrdemo.reasoner.rules import load_rules

ONTO = gen.ontology_dir()
EXTRA = Path(__file__).parent / "data" / "ontology"
HAVE_JAVA = have_java()
java = pytest.mark.skipif(not HAVE_JAVA, reason="needs a Java runtime")

CORE_CLASSES = [VR.Frame, VR.Hand, VR.HandFrame, VR.PhysicalObject, VR.Connector,
                VR.Recording, VR.AttributeValue, VR.Activity, VR.OneHandActivity,
                VR.TwoHandActivity, VR.Idle, VR.Reach, VR.Take, VR.Release,
                VR.PutSomethingSomewhere, VR.TwoHandIdle, VR.Approach, VR.Revolve,
                VR.PinInHole, VR.Segment, VR.TaskGraph, VR.TaskStep, VR.Effect, VR.Snap,
                VR.Resting, VR.MovingValue, VR.ConnectFlagValue]
ATTR_PROPS = [VR.moving, VR.objectInHand, VR.objectActedOn, VR.handState,
              VR.objectDistance, VR.collideFlag, VR.connectFlag]


@pytest.fixture(scope="module")
def core():
    return gen.core_graph()


def test_core_turtle_has_ontology_header_and_classes(core):
    onto = URIRef(ONTOLOGY_IRI)
    assert (onto, RDF.type, OWL.Ontology) in core
    assert (onto, OWL.versionIRI, URIRef(VERSION_IRI)) in core
    for c in CORE_CLASSES:
        assert (c, RDF.type, OWL.Class) in core, c
    for p in ATTR_PROPS:
        assert (p, RDF.type, OWL.FunctionalProperty) in core, p
        assert (p, RDFS.subPropertyOf, VR.hasAttributeValue) in core
    assert (VR.TwoHandIdle, RDFS.subClassOf, VR.TwoHandActivity) in core
    assert (VR.Reach, RDFS.subClassOf, VR.OneHandActivity) in core
    assert (VR.dependsOn, RDF.type, OWL.TransitiveProperty) in core
    assert (VR.next, RDF.type, OWL.TransitiveProperty) not in core
    assert (VR.next, RDFS.subPropertyOf, VR.precedes) in core


def test_the_granular_activities_of_table_2_are_approach_revolve_and_pin_in_hole(core):
    granular = set(core.subjects(RDFS.subClassOf, VR.GranularActivity))
    assert granular == {VR.Approach, VR.Revolve, VR.PinInHole}
    assert (VR.GranularActivity, RDFS.subClassOf, VR.Activity) in core
    assert all((c, RDFS.subClassOf, VR.TwoHandActivity) in core for c in granular)
    assert "Move, Something, Something, Close" in str(core.value(VR.GranularActivity, RDFS.comment))


def test_core_uses_only_declared_namespace_terms(core):
    """Every core-namespace IRI in the Turtle is a term of the closed ``VR`` namespace."""
    terms = {str(t) for t in core.all_nodes() if isinstance(t, URIRef) and str(t).startswith(BASE)}
    # not vacuous: the core names every class, property and value it declares
    assert {str(c) for c in CORE_CLASSES + ATTR_PROPS} <= terms
    assert {str(VR[v]) for v in VR._extras} <= terms
    for t in terms:
        getattr(VR, t[len(BASE):])  # raises AttributeError for an undeclared term


def test_value_classes_closed_and_values_different(core):
    different = set()
    for node in core.subjects(RDF.type, OWL.AllDifferent):
        different |= set(Collection(core, core.value(node, OWL.distinctMembers)))
    for att in load_rules().attributes:
        cls = VR[f"{att.name}Value"]
        (eq,) = core.objects(cls, OWL.equivalentClass)
        members = set(Collection(core, core.value(eq, OWL.oneOf)))
        assert members == {gen.value_iri(att.name, v) for v in att.values}
        assert members <= different


SOMA_IRI = URIRef("http://www.ease-crc.org/ont/SOMA.owl")
DUL_IRI = URIRef("http://www.ontologydesignpatterns.org/ont/dul/DUL.owl")


def _superclasses(g, cls):
    """Named superclasses of ``cls`` (itself included), through rdfs:subClassOf."""
    return {c for c in g.transitive_objects(cls, RDFS.subClassOf) if isinstance(c, URIRef)}


def _observed_task(g, cls):
    """The SOMA task (or state class) an activity class's frames observe, per its axiom."""
    for r in g.objects(cls, RDFS.subClassOf):
        if g.value(r, OWL.onProperty) == VR.observes:
            target = g.value(r, OWL.someValuesFrom)
            return g.value(target, OWL.someValuesFrom) if g.value(target, OWL.onProperty) == DUL.executesTask else target
    return None


def test_soma_alignment_is_by_observation_not_by_subclass(core):
    """Frames are information objects; what they observe executes a SOMA task (no category error)."""
    expected = {VR.Reach: SOMA.Reaching, VR.Take: SOMA.Grasping, VR.Release: SOMA.Releasing,
                VR.PutSomethingSomewhere: SOMA.Transporting, VR.Approach: SOMA.Positioning,
                VR.Revolve: SOMA.Orienting, VR.PinInHole: SOMA.Assembling,
                VR.Idle: VR.Resting, VR.TwoHandIdle: VR.Resting}
    for cls, task in expected.items():
        assert _observed_task(core, cls) == task, cls
        sup = _superclasses(core, cls)
        assert DUL.InformationObject in sup and DUL.Concept not in sup and DUL.Event not in sup, cls
        assert not any(str(c).startswith(str(SOMA)) for c in sup), f"{cls} is under a SOMA class"
    for task in set(expected.values()) - {VR.Resting}:
        assert DUL.Task in _superclasses(core, task), task
    assert SOMA.PhysicalState in _superclasses(core, VR.Resting)
    assert DUL.Event in _superclasses(core, VR.Segment) and DUL.Event in _superclasses(core, VR.Snap)
    assert DUL.Task in _superclasses(core, VR.TaskStep) and DUL.Workflow in _superclasses(core, VR.TaskGraph)
    assert DUL.PhysicalObject in _superclasses(core, VR.Hand)
    # the disjointness that catches category errors, and the domains that type what they link
    disjoint = [set(Collection(core, core.value(n, OWL.members)))
                for n in core.subjects(RDF.type, OWL.AllDisjointClasses)]
    assert any({DUL.Event, DUL.Object} <= d for d in disjoint)
    assert (DUL.Concept, OWL.disjointWith, DUL.InformationObject) in core
    assert (DUL.executesTask, RDFS.domain, DUL.Action) in core and (DUL.executesTask, RDFS.range, DUL.Task) in core
    # every SOMA/DUL term used is declared here, defined by its ontology, never fetched
    used = {t for t in core.all_nodes() if isinstance(t, URIRef)
            and (str(t).startswith(str(SOMA)) or str(t).startswith(str(DUL)))}
    assert {SOMA.Reaching, SOMA.LinkageState, DUL.executesTask, SOMA.directlyCauses} <= used
    for t in used:
        assert (t, RDF.type, None) in core, t
        assert core.value(t, RDFS.isDefinedBy) in (SOMA_IRI, DUL_IRI), t


def test_rdfxml_copy_equals_turtle(core):
    copy = Graph().parse(str(ONTO / gen.CORE_OWL), format="xml")
    assert isomorphic(copy, core), "run python -m vrdemo.reasoner.knowledge.ontology_gen"


def test_generated_activities_up_to_date():
    committed = Graph().parse(str(ONTO / gen.ACTIVITIES_OWL), format="xml")
    assert isomorphic(committed, gen.activities_graph(load_rules())), \
        "ontology/activities.owl is stale: run python -m vrdemo.reasoner.knowledge.ontology_gen"


def test_no_file_imports_anything():
    for name in (gen.CORE_TTL, gen.CORE_OWL, gen.ACTIVITIES_OWL):
        g = Graph().parse(str(ONTO / name), format="turtle" if name.endswith(".ttl") else "xml")
        assert not list(g.triples((None, OWL.imports, None))), name


def test_activity_definitions_from_rules():
    rules = load_rules()
    g = gen.activities_graph(rules)
    (eq,) = g.objects(VR.Reach, OWL.equivalentClass)
    members = list(Collection(g, g.value(eq, OWL.intersectionOf)))
    assert members[0] == VR.HandFrame
    got = {(g.value(m, OWL.onProperty), g.value(m, OWL.hasValue)) for m in members[1:]}
    assert got == {(VR.objectInHand, VR.ObjectInHand_Null),
                   (VR.objectActedOn, VR.ObjectActedOn_Something), (VR.handState, VR.HandState_Open)}
    (eq,) = g.objects(VR.TwoHandIdle, OWL.equivalentClass)
    assert list(Collection(g, g.value(eq, OWL.intersectionOf)))[0] == VR.Frame
    assert (VR.TwoHandIdle, VR.label, Literal("Idle")) in g
    assert len(list(g.subjects(RDF.type, URIRef("http://www.w3.org/2003/11/swrl#Imp")))) == 9
    labels = {str(o) for s in g.subjects(RDF.type, URIRef("http://www.w3.org/2003/11/swrl#Imp"))
              for o in g.objects(s, RDFS.label)}
    assert ("HandFrame(?f), objectInHand(?f, ObjectInHand_Null), "
            "objectActedOn(?f, ObjectActedOn_Something), handState(?f, HandState_Open) -> Reach(?f)"
            ) in labels


def test_user_activities_get_classes(tmp_path):
    rules = load_rules([EXTRA])
    assert gen.class_name("hand", "Hold", rules) == "Hold"
    assert gen.class_name("both", "Take", rules) == "TwoHandTake"
    assert gen.class_name("both", "Idle", rules) == "TwoHandIdle"
    assert gen.class_name("hand", "Grasp", rules) == "Take"
    out = tmp_path / "mine.owl"
    proc = subprocess.run([sys.executable, "-m", "vrdemo.reasoner.knowledge.ontology_gen", "--rules",
                           str(EXTRA), "-o", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    g = Graph().parse(str(out), format="xml")
    for cls in ("Hold", "TwoHandTake", "TwoHandIdle", "Reach"):
        assert (URIRef(BASE + cls), OWL.equivalentClass, None) in g, cls
    assert isomorphic(g, gen.activities_graph(rules))


def test_cli_refuses_rules_without_output():
    proc = subprocess.run([sys.executable, "-m", "vrdemo.reasoner.knowledge.ontology_gen", "--rules",
                           str(EXTRA)], capture_output=True, text=True)
    assert proc.returncode == 2 and "--output" in proc.stderr


def test_serialisation_is_stable():
    rules = load_rules()
    assert gen.serialize_xml(gen.activities_graph(rules)) == (ONTO / gen.ACTIVITIES_OWL).read_bytes()


def test_tree_to_swrl_one_rule_per_path():
    from vrdemo.reasoner.tree import Path as TreePath

    class Fake:
        def paths(self):
            return [TreePath((("Moving", "==", "Move"), ("ObjectInHand", "==", "Null")), "Reach", 10, 0),
                    TreePath((("Moving", "==", "NotMove"),), "Idle", 5, 0)]

    rules = load_rules()
    assert gen.tree_to_swrl(Fake(), "hand", rules) == [
        "HandFrame(?f), moving(?f, Moving_Move), objectInHand(?f, ObjectInHand_Null) -> Reach(?f)",
        "HandFrame(?f), moving(?f, Moving_NotMove) -> Idle(?f)"]
    # users read the rules' name (one name per activity); a reasoner gets the class
    assert gen.tree_to_swrl(Fake(), "both", rules)[1] == "Frame(?f), moving(?f, Moving_NotMove) -> Idle(?f)"
    assert gen.tree_to_swrl(Fake(), "both", rules, class_names=True)[1] == \
        "Frame(?f), moving(?f, Moving_NotMove) -> TwoHandIdle(?f)"
    assert gen.tree_to_swrl(Fake(), "hand", rules, class_names=True) == gen.tree_to_swrl(Fake(), "hand", rules)

    class Numeric:
        def paths(self):
            return [TreePath((("Moving", "<=", 0.5),), "Reach", 1, 0)]

    with pytest.raises(ValueError, match="nominal"):
        gen.tree_to_swrl(Numeric(), "hand", rules)


def test_loading_never_opens_a_socket(monkeypatch):
    owl_mod = owl

    def refuse(*a, **k):
        raise AssertionError(f"network access while loading: {a!r}")

    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(socket.socket, "connect_ex", refuse)
    monkeypatch.setattr(socket, "create_connection", refuse)
    world = owl_mod.new_world()
    core = owl_mod.load_core(world)
    acts = owl_mod.load_activities(world)
    assert world[BASE + "Reach"] is not None and world[BASE + "TwoHandIdle"] is not None
    assert world[BASE + "Moving_Move"] is not None
    assert len(list(world.rules())) == 9
    assert core.imported_ontologies == [] and acts.imported_ontologies == []
    for name in (gen.CORE_TTL, gen.CORE_OWL, gen.ACTIVITIES_OWL):
        Graph().parse(str(ONTO / name), format="turtle" if name.endswith(".ttl") else "xml")
    owl_mod.load_activities(owl_mod.new_world(), gen.serialize_xml(gen.activities_graph(load_rules([EXTRA]))))


def test_java_missing_is_one_clear_error(monkeypatch):
    owl_mod = owl
    import owlready2
    from vrdemo.reasoner.knowledge.crosscheck import run_crosscheck

    monkeypatch.setattr(owlready2, "JAVA_EXE", "/nonexistent/java")
    with pytest.raises(owl_mod.ReasonerUnavailable) as e:
        run_crosscheck({}, load_rules())
    msg = str(e.value)
    assert "\n" not in msg and "Java not found" in msg and "default-jre-headless" in msg


@pytest.mark.java
@java
def test_hermit_classifies_hand_made_frames():
    world = owl.new_world()
    owl.load_core(world)
    owl.load_activities(world, gen.serialize_xml(gen.activities_graph(load_rules(), swrl=False)))
    hand = owl.add_individuals(world, "hand", [
        {"Moving": "Move", "ObjectInHand": "Null", "ObjectActedOn": "Something", "HandState": "Open"},
        {"Moving": "NotMove", "ObjectInHand": "Something", "ObjectActedOn": "Null", "HandState": "Close"},
        {"Moving": "Move", "ObjectInHand": "Something", "ObjectActedOn": "Something", "HandState": "Open"},
    ])
    both = owl.add_individuals(world, "both", [
        {"Moving": "Move", "ObjectDistance": "close", "CollideFlag": "True", "ConnectFlag": "True"},
        {"Moving": "NotMove", "ObjectDistance": "far", "CollideFlag": "False", "ConnectFlag": "False"},
    ])
    t = owl.run_hermit(world, 5)
    acts = ["Idle", "Reach", "Take", "Release", "PutSomethingSomewhere", "TwoHandIdle",
            "Approach", "Revolve", "PinInHole"]
    assert [owl.types_of(i, acts) for i in hand] == [("Reach",), ("Take",), ()]
    assert [owl.types_of(i, acts) for i in both] == [("PinInHole",), ("TwoHandIdle",)]
    assert owl.types_of(hand[0], ["OneHandActivity", "Activity"]) == ("Activity", "OneHandActivity")
    assert world[str(SOMA.Reaching)] not in hand[0].INDIRECT_is_a      # a frame is no task
    assert world[str(DUL.InformationObject)] in hand[0].INDIRECT_is_a
    assert t.seconds > 0                    # its speed is benchmarks/bench_crosscheck.py's


def test_tree_rules_ontology_round_trip(tmp_path, monkeypatch):
    """A trained tree's SWRL rules load into owlready2 and save as RDF/XML."""
    owl_mod = owl
    from vrdemo.reasoner import tree as c45
    from vrdemo.reasoner.rules import FEATURES
    rules = load_rules()
    atts = [c45.Attribute(a.name, "nominal", a.values) for a in rules.features("hand")]
    rows, y = [], []
    for combo, label in rules.samples("hand"):
        rows += [[combo[f] for f in FEATURES["hand"]]] * 10
        y += [label] * 10
    tree = c45.C45().fit(rows, y, atts)
    texts = gen.tree_to_swrl(tree, "hand", rules)
    assert len(texts) == len(tree.paths()) == 5
    world = owl_mod.new_world()
    owl_mod.load_core(world)
    onto = owl_mod.add_rules(world, texts)
    out = owl_mod.save_rdfxml(onto, tmp_path / "tree.owl")
    g = Graph().parse(str(out), format="xml")
    assert len(list(g.subjects(RDF.type, URIRef("http://www.w3.org/2003/11/swrl#Imp")))) == 5
    assert not list(g.triples((None, OWL.imports, None)))
    with pytest.raises(owl_mod.ReasonerError, match="Cannot find entity"):
        owl_mod.add_rules(world, ["HandFrame(?f) -> Nope(?f)"], iri="urn:test:bad")


@pytest.mark.java
@java
@pytest.mark.parametrize("wrong", ["task", "event"])
def test_hermit_catches_the_old_category_error(wrong):
    """A hand-frame that is also a SOMA task (Reach under SOMA:Reaching), or a segment, is inconsistent."""
    world = owl.new_world()
    owl.load_core(world)
    owl.load_activities(world, gen.serialize_xml(gen.activities_graph(load_rules(), swrl=False)))
    combo = {"Moving": "Move", "ObjectInHand": "Null", "ObjectActedOn": "Something", "HandState": "Open"}
    (frame,) = owl.add_individuals(world, "hand", [combo], classes=["Reach"])
    owl.run_hermit(world, 1)                                   # as the facts type it: consistent
    frame.is_a.append(world[str(SOMA.Reaching)] if wrong == "task" else world[str(VR.Segment)])
    with pytest.raises(owl.InconsistentOntology):
        owl.run_hermit(world, 1)
