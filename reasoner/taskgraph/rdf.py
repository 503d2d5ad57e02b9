"""A task graph as RDF in the ontology's terms: N-Triples or Turtle text, or an rdflib Graph."""
from __future__ import annotations

from collections import defaultdict

import networkx as nx
from rdflib import RDFS

from ..knowledge.facts import PREFIXES, Syntax, activity_iri, resource_iri, subject_block
from ..knowledge.namespace import DATA, VR
from ..knowledge.rdf_sources import register_rdf_writer
from .build import TaskGraphError
from .rdf_goals import goal_blocks

__all__ = ["task_graph_rdf_text", "task_graph_to_rdf"]


def _rdf_blocks(G: nx.DiGraph, rec: str, syn: Syntax):
    """The task graph's triples as ``(subject, [(predicate, object), ...])``, one block per subject.

    Steps come in index order, each with all its own triples; the objects,
    connectors and effects they mention follow. A store loaded in this order
    keeps a subject's triples together, and answers the shipped queries about
    twice as fast as one loaded in hash order (``sparql.load_store``).
    """
    V = syn.vr
    a = syn.rdf_type()
    P = {name: V(VR[name]) for name in (
        "step", "activity", "label", "index", "channel", "demonstrations", "hand", "holds", "actsOn",
        "involves", "startTime", "endTime", "duration", "startFrame", "endFrame", "segment", "effect",
        "time", "joins", "next", "dependsOn", "objectType", "hasConnector", "goal", "role",
        "unattachedEffect", "derived")}
    label = syn.vr(RDFS.label)
    T_STEP, T_EFFECT, T_SNAP, T_OBJ, T_CONN = (V(VR[c]) for c in ("TaskStep", "Effect", "Snap",
                                                                   "PhysicalObject", "Connector"))
    types = G.graph.get("object_types", {})
    tg = syn.iri(resource_iri(rec, "taskgraph"))
    objects: dict[str, list] = {}          # object id -> its pairs, in first-mention order
    connectors: dict[str, list] = {}
    later: list = []                       # effect blocks

    def obj(oid):
        o = syn.iri(resource_iri(rec, "object", oid))
        if oid not in objects:
            pairs = [(a, T_OBJ), (label, syn.string(oid))]
            if oid in types:
                pairs.append((P["objectType"], syn.string(types[oid])))
            objects[oid] = pairs
        return o

    nodes = sorted(G.nodes(data=True), key=lambda nd: nd[1]["index"])
    iri = {n: syn.iri(resource_iri(rec, "step", str(d["index"]))) for n, d in nodes}
    out_next: dict = defaultdict(list)
    out_dep: dict = defaultdict(list)
    for u, v, e in G.edges(data=True):
        if e.get("next"):
            out_next[u].append(iri[v])
        if e.get("depends"):
            out_dep[v].append(iri[u])
    def connector(c):
        ci = syn.iri(resource_iri(rec, "connector", c))
        connectors.setdefault(c, [(a, T_CONN), (label, syn.string(c))])
        return ci

    def effect_pairs(e):
        ep = [(a, T_EFFECT)]
        if e.get("type") == "snap":
            ep += [(a, T_SNAP), (P["derived"], syn.boolean(bool(e.get("derived"))))]
        if e.get("t") is not None:
            ep.append((P["time"], syn.double(float(e["t"]))))
        return ep + [(P["joins"], connector(c)) for c in e.get("connectors", [])]

    unattached = []
    for j, e in enumerate(G.graph.get("unattached_effects", [])):
        ef = syn.iri(resource_iri(rec, "taskgraph", "unattached", str(j)))
        unattached.append((P["unattachedEffect"], ef))
        later.append((ef, effect_pairs(e)))
    yield tg, ([(a, V(VR.TaskGraph)), (P["demonstrations"], syn.integer(int(G.graph.get("demonstrations", 1))))]
               + [(P["step"], iri[n]) for n, _ in nodes] + unattached)
    for n, d in nodes:
        s = iri[n]
        pairs = [(a, T_STEP), (P["activity"], V(activity_iri(d["activity"], d.get("channel", "left")))),
                 (P["label"], syn.string(d["activity"])), (P["index"], syn.integer(int(d["index"]))),
                 (P["channel"], syn.string(d.get("channel", "any"))),
                 (P["demonstrations"], syn.integer(int(d.get("demonstrations", 1))))]
        pairs += [(P["hand"], syn.iri(resource_iri(rec, "hand", h))) for h in d.get("hands", [])]
        if d.get("object"):
            pairs.append((P["holds"], obj(d["object"])))
        if d.get("target"):
            pairs.append((P["actsOn"], obj(d["target"])))
        pairs += [(P["involves"], obj(o)) for o in d.get("objects", [])]
        t0, t1 = d.get("t_start"), d.get("t_end")
        if t0 is not None:
            pairs.append((P["startTime"], syn.double(float(t0))))
        if t1 is not None:
            pairs.append((P["endTime"], syn.double(float(t1))))
        if t0 is not None and t1 is not None:
            pairs.append((P["duration"], syn.double(float(t1) - float(t0))))
        if d.get("start") is not None:
            pairs += [(P["startFrame"], syn.integer(int(d["start"]))), (P["endFrame"], syn.integer(int(d["end"])))]
        if d.get("segment") is not None:
            pairs.append((P["segment"], syn.iri(resource_iri(rec, "segment", str(d["segment"])))))
        for j, e in enumerate(d.get("effects", [])):
            ef = syn.iri(resource_iri(rec, "step", str(d["index"]), "effect", str(j)))
            pairs.append((P["effect"], ef))
            later.append((ef, effect_pairs(e)))
            for c in e.get("connectors", []):
                owner = c.rsplit(".", 1)[0]
                if owner in d.get("objects", []):
                    obj(owner)
                    if (P["hasConnector"], connector(c)) not in objects[owner]:
                        objects[owner].append((P["hasConnector"], connector(c)))
        if d.get("role") in ("action", "join"):
            pairs.append((P["role"], syn.string(d["role"])))
        if d.get("goal"):
            gi = syn.iri(resource_iri(rec, "step", str(d["index"]), "goal"))
            pairs.append((P["goal"], gi))
            gp, blocks = goal_blocks(syn, gi, d["goal"], obj, connector)
            later.append((gi, gp))
            later.extend(blocks)
        pairs += [(P["next"], o) for o in out_next.get(n, ())]
        pairs += [(P["dependsOn"], o) for o in out_dep.get(n, ())]
        yield s, pairs
    yield from later
    for oid, pairs in objects.items():
        yield syn.iri(resource_iri(rec, "object", oid)), pairs
    for c, pairs in connectors.items():
        yield syn.iri(resource_iri(rec, "connector", c)), pairs


def task_graph_rdf_text(G: nx.DiGraph, rec_id: str | None = None, fmt: str = "nt") -> str:
    """The task graph as N-Triples (``fmt="nt"``) or Turtle (``"ttl"``) text.

    Written directly, one subject after another: linear in the size of the
    graph (a 10,000-step graph of 200,000 triples takes well under a second,
    where building an rdflib Graph of it takes several).
    """
    if fmt not in ("nt", "ttl"):
        raise TaskGraphError(f"unknown RDF format {fmt!r} (use nt or ttl)")
    syn = Syntax(turtle=fmt == "ttl")
    rec = rec_id or G.graph.get("rec_id", "demo")
    body = "".join(subject_block(syn, s, pairs) for s, pairs in _rdf_blocks(G, rec, syn))
    return (PREFIXES + body) if syn.turtle else body


def task_graph_to_rdf(G: nx.DiGraph, rec_id: str | None = None):
    """The task graph as an rdflib Graph in the ontology's terms.

    A ``vr:TaskGraph`` with ``vr:step`` to each ``vr:TaskStep``; steps carry
    ``vr:activity`` (class), ``vr:label`` (name), ``vr:index``,
    ``vr:channel``, ``vr:hand``, ``vr:holds``, ``vr:actsOn``,
    ``vr:involves``, times, ``vr:segment``, ``vr:demonstrations``,
    ``vr:effect`` (a ``vr:Snap`` that ``vr:joins`` two connectors, ``vr:derived`` true when the
    recording logged no snap events and the join comes from the connector mechanism); edges
    become ``vr:next`` and ``vr:dependsOn``. The same triples as
    :func:`task_graph_rdf_text`, parsed.

    >>> from vrdemo.reasoner.records import Segment
    >>> from vrdemo.reasoner.taskgraph import build_task_graph
    >>> g = task_graph_to_rdf(build_task_graph([Segment("left", "Take", 0, 1, 0.0, 1.0, "rod")]))
    >>> len(list(g.subjects(predicate=VR.activity, object=VR.Take)))
    1
    """
    from rdflib import Graph

    g = Graph()
    g.bind("vr", str(VR._NS))
    g.bind("data", str(DATA))
    g.parse(data=task_graph_rdf_text(G, rec_id, "nt"), format="nt")
    return g


# a task graph handed to the knowledge layer's SPARQL is queried as these triples
register_rdf_writer(nx.DiGraph, lambda G: task_graph_rdf_text(G, fmt="nt"))
