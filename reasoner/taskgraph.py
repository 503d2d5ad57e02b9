"""Segments become a task graph: the steps a robot executes, their order and effects.

A step is one segment worth executing: every activity but Idle (one-hand
``Idle`` and two-hand ``Idle``). Consecutive segments that differ only by
noise are kept as they are; smoothing belongs to the segmenter.

The graph is a :class:`networkx.DiGraph` whose edges always point from the
earlier step to the later one (a topological order is an execution order).
Edge attributes say why the edge is there:

``next`` (bool)
    the later step comes right after the earlier one, in the order of all
    steps by start time or on one hand (``next_on``: list of "all" and hand
    names);
``depends`` (bool)
    the later step depends on the earlier one (``reasons``: ``"hand:<h>"``
    the previous step on the same hand, ``"object:<id>"`` the previous step
    on the same object, ``"snap"`` a snap's parts' preceding steps).

In RDF (:func:`task_graph_to_rdf`) an edge ``u -> v`` becomes ``u vr:next v``
and ``v vr:dependsOn u``.
"""
from __future__ import annotations

import json
import os
import re
from collections import defaultdict
from typing import Sequence

import networkx as nx

from .facts import activity_iri, resource_iri
from .namespace import DATA, VR
from .records import Header, Segment

__all__ = ["IDLE_ACTIVITIES", "build_task_graph", "merge_task_graphs", "task_graph_to_rdf",
           "task_graph_to_dot", "write_task_graph", "rdf_to_turtle", "transitive_reduction", "TaskGraphError"]

#: Activities that are not steps.
IDLE_ACTIVITIES = frozenset({"Idle", "TwoHandIdle"})


class TaskGraphError(ValueError):
    """A task graph cannot be built or written (unknown format, bad snap)."""


def _step_objects(seg: Segment) -> tuple[str, ...]:
    objs = [o for o in (seg.object_in_hand, seg.object_acted_on, *seg.objects) if o]
    return tuple(dict.fromkeys(objs))


def _connector_owner(header: Header) -> dict[str, str]:
    return {f"{o.id}.{c.id}": o.id for o in header.objects for c in o.connectors}


def build_task_graph(segments: Sequence[Segment], snaps: Sequence[dict] = (), header: Header | None = None,
                     rec_id: str = "demo") -> nx.DiGraph:
    """Build the task graph of one demonstration.

    Parameters
    ----------
    segments : list of Segment
        All segments of the recording, any channel, any order. Their
        position in this list is the segment number of the facts
        (``<rec>/segment/<k>``), kept as the node attribute ``segment``.
    snaps : list of dict
        ``{"t": float, "frame": int, "connectors": ["rod_1.a", "node_1.c0"]}``:
        each snap is attached as an effect to the PinInHole step it ends.
    header : Header, optional
        Hands (lanes) and connector owners; without it hands are taken from
        the segments and a connector ``"rod_1.a"`` belongs to ``"rod_1"``.
    rec_id : str
        Names the demonstration (``G.graph["rec_id"]``).

    Returns
    -------
    networkx.DiGraph
        Nodes ``"s<index>"`` with attributes ``activity``, ``channel``,
        ``hands``, ``object`` (in hand), ``target`` (acted on), ``objects``,
        ``t_start``, ``t_end``, ``start``, ``end``, ``index``, ``segment``,
        ``effects``, ``demonstrations`` (1). Snaps no PinInHole step ends are
        in ``G.graph["unattached_effects"]``.

    Examples
    --------
    >>> segs = [Segment("right", "Reach", 0, 9, 0.0, 0.1, object_acted_on="rod"),
    ...         Segment("right", "Take", 10, 19, 0.1, 0.2, object_in_hand="rod"),
    ...         Segment("left", "Idle", 0, 19, 0.0, 0.2)]
    >>> G = build_task_graph(segs, [])
    >>> [G.nodes[n]["activity"] for n in G]
    ['Reach', 'Take']
    >>> sorted(G.edges["s0", "s1"]["reasons"])
    ['hand:right', 'object:rod']
    """
    hands = list(header.hands) if header is not None else []
    for s in segments:
        if s.channel != "both" and s.channel not in hands:
            hands.append(s.channel)
    lane_rank = {h: i for i, h in enumerate(hands)}
    lane_rank["both"] = len(hands)
    owner = _connector_owner(header) if header is not None else {}

    chosen = [(k, s) for k, s in enumerate(segments) if s.activity not in IDLE_ACTIVITIES]
    chosen.sort(key=lambda ks: (ks[1].t_start, ks[1].start, lane_rank.get(ks[1].channel, 0), ks[0]))
    G = nx.DiGraph(rec_id=rec_id, hands=list(hands), demonstrations=1, unattached_effects=[])
    if header is not None:
        G.graph["object_types"] = {o.id: o.type for o in header.objects}
    for index, (k, s) in enumerate(chosen):
        G.add_node(f"s{index}", activity=s.activity, channel=s.channel,
                   hands=list(hands) if s.channel == "both" else [s.channel],
                   object=s.object_in_hand, target=s.object_acted_on, objects=list(_step_objects(s)),
                   t_start=float(s.t_start), t_end=float(s.t_end), start=int(s.start), end=int(s.end),
                   index=index, segment=k, effects=[], demonstrations=1)
    nodes = list(G.nodes)

    def link(u, v, **flags):
        if u == v:
            return
        if not G.has_edge(u, v):
            G.add_edge(u, v, next=False, next_on=[], depends=False, reasons=[])
        e = G.edges[u, v]
        if "next_on" in flags:
            e["next"] = True
            if flags["next_on"] not in e["next_on"]:
                e["next_on"].append(flags["next_on"])
        if "reason" in flags:
            e["depends"] = True
            if flags["reason"] not in e["reasons"]:
                e["reasons"].append(flags["reason"])

    # order: all steps by start time, and on each hand
    for u, v in zip(nodes, nodes[1:]):
        link(u, v, next_on="all")
    last_hand: dict[str, str] = {}
    last_obj: dict[str, str] = {}
    for n in nodes:
        d = G.nodes[n]
        for h in d["hands"]:
            if h in last_hand:
                link(last_hand[h], n, next_on=h, reason=f"hand:{h}")
            last_hand[h] = n
        for o in d["objects"]:
            if o in last_obj:
                link(last_obj[o], n, reason=f"object:{o}")
            last_obj[o] = n

    # snaps: effects of the PinInHole steps they end
    for snap in snaps:
        conns = list(snap.get("connectors", ()))
        parts = [owner.get(c, c.rsplit(".", 1)[0]) for c in conns]
        effect = {"type": "snap", "connectors": conns, "t": snap.get("t"), "frame": snap.get("frame")}
        step = _pin_for_snap(G, nodes, snap, parts)
        if step is None:
            G.graph["unattached_effects"].append(effect)
            continue
        G.nodes[step]["effects"].append(effect)
        pos = nodes.index(step)
        for part in dict.fromkeys(parts):
            for m in reversed(nodes[:pos]):
                if part in G.nodes[m]["objects"]:
                    link(m, step, reason="snap")
                    break
    return G


def _pin_for_snap(G, nodes, snap, parts) -> str | None:
    """The PinInHole step a snap ends: its objects hold the snap's parts, and
    it ends nearest to the snap (frames when given, otherwise time)."""
    frame, t = snap.get("frame"), snap.get("t")
    best, best_gap = None, None
    for n in nodes:
        d = G.nodes[n]
        if d["activity"] != "PinInHole" or not set(parts) <= set(d["objects"]):
            continue
        if frame is not None:
            if frame < d["start"]:
                continue
            gap = abs(frame - d["end"])
        elif t is not None:
            if t < d["t_start"]:
                continue
            gap = abs(t - d["t_end"])
        else:
            gap = 0
        if best_gap is None or gap < best_gap:
            best, best_gap = n, gap
    return best


# --------------------------------------------------------------------------- merge

def _role(d) -> str:
    return "both" if d["channel"] == "both" else "hand"


def step_key(d) -> tuple:
    """Channel-agnostic identity of a step: (activity, role, sorted objects).

    >>> step_key({"activity": "Take", "channel": "left", "objects": ["rod"]})
    ('Take', 'hand', ('rod',))
    """
    return (d["activity"], _role(d), tuple(sorted(d["objects"])))


def merge_task_graphs(graphs: Sequence[nx.DiGraph], rec_id: str = "merged") -> nx.DiGraph:
    """Merge the task graphs of several demonstrations of one task.

    Steps are matched by :func:`step_key`: the k-th step with a key in one
    demonstration is the k-th step with that key in another. An edge of any
    demonstration is kept when every demonstration that has both steps
    orders them the same way (by step index); the others are dropped.

    Each merged step records ``demonstrations`` (how many demonstrations
    had it) and ``sources`` (``[demo number, node]`` pairs); each edge
    ``demonstrations`` (how many had that edge) and ``agreed`` (how many had
    both steps, all in this order). ``channel`` is kept when all agree, else
    ``"any"``; times are means over the demonstrations.

    Examples
    --------
    >>> a = [Segment("left", "Take", 0, 1, 0.0, 1.0, object_in_hand="x"),
    ...      Segment("right", "Take", 2, 3, 2.0, 3.0, object_in_hand="y")]
    >>> b = [Segment("left", "Take", 0, 1, 0.0, 1.0, object_in_hand="y"),
    ...      Segment("right", "Take", 2, 3, 2.0, 3.0, object_in_hand="x")]
    >>> M = merge_task_graphs([build_task_graph(a), build_task_graph(b)])
    >>> M.number_of_nodes(), M.number_of_edges()
    (2, 0)
    """
    if not graphs:
        raise TaskGraphError("no task graphs to merge")
    mapping: list[dict[str, tuple]] = []     # per demo: node -> merged key
    members: dict[tuple, list] = defaultdict(list)
    for gi, G in enumerate(graphs):
        seen: dict[tuple, int] = defaultdict(int)
        m = {}
        for n in sorted(G, key=lambda n: G.nodes[n]["index"]):
            key = step_key(G.nodes[n])
            mk = (key, seen[key])
            seen[key] += 1
            m[n] = mk
            members[mk].append((gi, n))
        mapping.append(m)
    rank = {gi: {mk: G.nodes[n]["index"] for n, mk in mapping[gi].items()} for gi, G in enumerate(graphs)}

    def mean(vals):
        vals = [v for v in vals if v is not None]
        return sum(vals) / len(vals) if vals else None

    # order the merged steps by their mean relative position
    def position(mk):
        return mean([rank[gi][mk] / max(1, graphs[gi].number_of_nodes() - 1) for gi, _ in members[mk]])
    order = sorted(members, key=lambda mk: (position(mk), mk[0][0], mk[1]))
    name = {mk: f"s{i}" for i, mk in enumerate(order)}
    all_hands = list(dict.fromkeys(h for G in graphs for h in G.graph.get("hands", [])))
    M = nx.DiGraph(rec_id=rec_id, hands=all_hands, demonstrations=len(graphs), unattached_effects=[],
                   object_types={k: v for G in graphs for k, v in G.graph.get("object_types", {}).items()})
    for i, mk in enumerate(order):
        ds = [graphs[gi].nodes[n] for gi, n in members[mk]]
        first = ds[0]
        channels = {d["channel"] for d in ds}
        effects, seen_eff = [], set()
        for d in ds:
            for e in d.get("effects", []):
                sig = (e.get("type"), tuple(sorted(e.get("connectors", []))))
                if sig not in seen_eff:
                    seen_eff.add(sig)
                    effects.append(dict(e))
        M.add_node(name[mk], activity=first["activity"], role=_role(first),
                   channel=first["channel"] if len(channels) == 1 else "any",
                   hands=list(dict.fromkeys(h for d in ds for h in d.get("hands", []))),
                   object=first.get("object"), target=first.get("target"), objects=list(first["objects"]),
                   t_start=mean(d.get("t_start") for d in ds), t_end=mean(d.get("t_end") for d in ds),
                   index=i, effects=effects, demonstrations=len(ds),
                   sources=[[gi, n] for gi, n in members[mk]])
    # edges: candidates from every demonstration, kept when all agree
    candidates: dict[tuple, list] = defaultdict(list)
    for gi, G in enumerate(graphs):
        for u, v, e in G.edges(data=True):
            candidates[(mapping[gi][u], mapping[gi][v])].append(e)
    for (mu, mv), es in candidates.items():
        having = [gi for gi in range(len(graphs)) if mu in rank[gi] and mv in rank[gi]]
        if not all(rank[gi][mu] < rank[gi][mv] for gi in having):
            continue
        M.add_edge(name[mu], name[mv], next=any(e.get("next") for e in es),
                   next_on=sorted({s for e in es for s in e.get("next_on", [])}),
                   depends=any(e.get("depends") for e in es),
                   reasons=sorted({r for e in es for r in e.get("reasons", [])}),
                   demonstrations=len(es), agreed=len(having))
    return M


def transitive_reduction(G: nx.DiGraph) -> nx.DiGraph:
    """Transitive reduction of a DAG with reachability bitsets (linear-ish).

    Walks the topological order backwards; each node's descendants are a
    Python integer. An edge ``u -> v`` is kept when no other successor of
    ``u`` reaches ``v``. Node and edge attributes are copied.

    >>> transitive_reduction(nx.DiGraph([(0, 1), (1, 2), (0, 2)])).edges
    OutEdgeView([(0, 1), (1, 2)])
    """
    order = list(nx.topological_sort(G))
    pos = {n: i for i, n in enumerate(order)}
    reach = {}
    R = nx.DiGraph()
    R.graph.update(G.graph)
    R.add_nodes_from(G.nodes(data=True))
    for u in reversed(order):
        covered = 0
        bits = 0
        for v in sorted(G.successors(u), key=pos.__getitem__):
            if not (covered >> pos[v]) & 1:
                R.add_edge(u, v, **G.edges[u, v])
                covered |= reach[v]
            bits |= reach[v]
        reach[u] = bits | (1 << pos[u])
    return R


# --------------------------------------------------------------------------- exports

def task_graph_to_rdf(G: nx.DiGraph, rec_id: str | None = None):
    """The task graph as an rdflib Graph in the ontology's terms.

    A ``vr:TaskGraph`` with ``vr:step`` to each ``vr:TaskStep``; steps carry
    ``vr:activity`` (class), ``vr:label`` (name), ``vr:index``,
    ``vr:channel``, ``vr:hand``, ``vr:holds``, ``vr:actsOn``,
    ``vr:involves``, times, ``vr:segment``, ``vr:demonstrations``,
    ``vr:effect`` (a ``vr:Snap`` that ``vr:joins`` two connectors); edges
    become ``vr:next`` and ``vr:dependsOn``.

    >>> g = task_graph_to_rdf(build_task_graph([Segment("left", "Take", 0, 1, 0.0, 1.0, "rod")]))
    >>> len(list(g.subjects(predicate=VR.activity, object=VR.Take)))
    1
    """
    from rdflib import Graph, Literal, URIRef
    from rdflib.namespace import RDF, RDFS, XSD

    rec = rec_id or G.graph.get("rec_id", "demo")
    g = Graph()
    g.bind("vr", str(VR._NS))
    g.bind("data", str(DATA))
    tg = URIRef(resource_iri(rec, "taskgraph"))
    g.add((tg, RDF.type, VR.TaskGraph))
    g.add((tg, VR.demonstrations, Literal(int(G.graph.get("demonstrations", 1)))))
    types = G.graph.get("object_types", {})

    def obj(oid):
        o = URIRef(resource_iri(rec, "object", oid))
        g.add((o, RDF.type, VR.PhysicalObject))
        g.add((o, RDFS.label, Literal(oid)))
        if oid in types:
            g.add((o, VR.objectType, Literal(types[oid])))
        return o

    def dbl(x):
        return Literal(float(x), datatype=XSD.double)

    iri = {n: URIRef(resource_iri(rec, "step", str(d["index"]))) for n, d in G.nodes(data=True)}
    for n, d in G.nodes(data=True):
        s = iri[n]
        g.add((tg, VR.step, s))
        g.add((s, RDF.type, VR.TaskStep))
        g.add((s, VR.activity, URIRef(activity_iri(d["activity"], d.get("channel", "left")))))
        g.add((s, VR.label, Literal(d["activity"])))
        g.add((s, VR.index, Literal(int(d["index"]))))
        g.add((s, VR.channel, Literal(d.get("channel", "any"))))
        g.add((s, VR.demonstrations, Literal(int(d.get("demonstrations", 1)))))
        for h in d.get("hands", []):
            g.add((s, VR.hand, URIRef(resource_iri(rec, "hand", h))))
        if d.get("object"):
            g.add((s, VR.holds, obj(d["object"])))
        if d.get("target"):
            g.add((s, VR.actsOn, obj(d["target"])))
        for o in d.get("objects", []):
            g.add((s, VR.involves, obj(o)))
        if d.get("t_start") is not None:
            g.add((s, VR.startTime, dbl(d["t_start"])))
        if d.get("t_end") is not None:
            g.add((s, VR.endTime, dbl(d["t_end"])))
        if d.get("t_start") is not None and d.get("t_end") is not None:
            g.add((s, VR.duration, dbl(d["t_end"] - d["t_start"])))
        if d.get("start") is not None:
            g.add((s, VR.startFrame, Literal(int(d["start"]))))
            g.add((s, VR.endFrame, Literal(int(d["end"]))))
        if d.get("segment") is not None:
            g.add((s, VR.segment, URIRef(resource_iri(rec, "segment", str(d["segment"])))))
        for j, e in enumerate(d.get("effects", [])):
            ef = URIRef(resource_iri(rec, "step", str(d["index"]), "effect", str(j)))
            g.add((s, VR.effect, ef))
            g.add((ef, RDF.type, VR.Effect))
            if e.get("type") == "snap":
                g.add((ef, RDF.type, VR.Snap))
            if e.get("t") is not None:
                g.add((ef, VR.time, dbl(e["t"])))
            for c in e.get("connectors", []):
                ci = URIRef(resource_iri(rec, "connector", c))
                g.add((ef, VR.joins, ci))
                g.add((ci, RDF.type, VR.Connector))
                g.add((ci, RDFS.label, Literal(c)))
                owner = c.rsplit(".", 1)[0]
                if owner in d.get("objects", []):
                    g.add((obj(owner), VR.hasConnector, ci))
    for u, v, e in G.edges(data=True):
        if e.get("next"):
            g.add((iri[u], VR.next, iri[v]))
        if e.get("depends"):
            g.add((iri[v], VR.dependsOn, iri[u]))
    return g


def rdf_to_turtle(g) -> str:
    """Turtle text of an rdflib Graph without blank nodes, one block per subject.

    rdflib's Turtle serializer takes seconds for a few ten thousand triples;
    this grouping writer is linear. ``vr:`` terms are prefixed names, other
    IRIs are written in full.
    """
    from rdflib import Literal, URIRef
    from rdflib.namespace import RDF

    base = str(VR._NS)

    def term(t):
        if isinstance(t, URIRef):
            s = str(t)
            if s.startswith(base) and re.fullmatch(r"[A-Za-z_][\w-]*", s[len(base):]):
                return "vr:" + s[len(base):]
            return f"<{s}>"
        if isinstance(t, Literal):
            return t.n3()
        return t.n3()

    by_subject = defaultdict(list)
    for s, p, o in g:
        by_subject[s].append((p, o))
    out = [f"@prefix vr: <{base}> .", f"@prefix data: <{DATA}> .", ""]
    for s in sorted(by_subject):
        pos = sorted(by_subject[s], key=lambda po: (po[0] != RDF.type, po[0], po[1]))
        body = " ;\n    ".join(("a" if p == RDF.type else term(p)) + " " + term(o) for p, o in pos)
        out.append(f"{term(s)} {body} .")
    return "\n".join(out) + "\n"


def _label(d) -> str:
    objs = ", ".join(d.get("objects", []))
    lab = f"{d['index']}: {d['activity']}"
    if d.get("channel") and d.get("channel") != "any":
        lab += f" ({d['channel']})"
    if objs:
        lab += f"\n{objs}"
    if d.get("effects"):
        lab += "\n" + "; ".join("snap " + "+".join(e.get("connectors", [])) for e in d["effects"])
    if d.get("demonstrations", 1) > 1 or "sources" in d:
        lab += f"\nx{d.get('demonstrations', 1)}"
    return lab


def _dot_str(s: str) -> str:
    return '"' + str(s).replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def task_graph_to_dot(G: nx.DiGraph) -> str:
    """DOT text of the task graph: solid edges dependsOn, dashed grey edges next only.

    >>> print(task_graph_to_dot(nx.DiGraph()).splitlines()[0])
    digraph taskgraph {
    """
    lines = ["digraph taskgraph {", "  rankdir=LR;", '  node [shape=box, fontname="Helvetica"];']
    for n, d in sorted(G.nodes(data=True), key=lambda nd: nd[1].get("index", 0)):
        lines.append(f"  {_dot_str(n)} [label={_dot_str(_label(d))}];")
    for u, v, e in G.edges(data=True):
        if e.get("depends"):
            attrs = f'label={_dot_str(",".join(e.get("reasons", [])))}'
            if e.get("next"):
                attrs += ", penwidth=2"
        else:
            attrs = 'style=dashed, color="grey50"'
        lines.append(f"  {_dot_str(u)} -> {_dot_str(v)} [{attrs}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _graphml_ready(G: nx.DiGraph) -> nx.DiGraph:
    def flat(attrs):
        out = {}
        for k, v in attrs.items():
            if v is None:
                continue
            out[k] = v if isinstance(v, (str, int, float, bool)) else json.dumps(v)
        return out
    H = nx.DiGraph()
    H.graph.update(flat(G.graph))
    H.add_nodes_from((n, flat(d)) for n, d in G.nodes(data=True))
    H.add_edges_from((u, v, flat(e)) for u, v, e in G.edges(data=True))
    return H


def _draw_png(G: nx.DiGraph, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    hands = list(G.graph.get("hands", [])) or sorted({d.get("channel") for _, d in G.nodes(data=True)})
    lanes = {}
    # first hand on top, the two-hand lane in the middle, the rest below
    order = hands[:1] + ["both", "any"] + hands[1:]
    for i, h in enumerate(order):
        lanes[h] = -i
    nodes = sorted(G.nodes, key=lambda n: G.nodes[n].get("index", 0))
    pos = {}
    for n in nodes:
        d = G.nodes[n]
        ch = d.get("channel")
        if ch == "any":
            ch = "any"
        pos[n] = (d.get("index", 0) * 3.0, lanes.get(ch, -len(order)) * 1.6)
    width = min(250.0, max(8.0, 2.0 * len(nodes)))
    height = max(3.0, 1.3 * len(order))
    fig, ax = plt.subplots(figsize=(width, height))
    dep = [(u, v) for u, v, e in G.edges(data=True) if e.get("depends")]
    nxt = [(u, v) for u, v, e in G.edges(data=True) if not e.get("depends")]
    nx.draw_networkx_edges(G, pos, edgelist=nxt, ax=ax, style="dashed", edge_color="0.6",
                           arrows=True, arrowsize=10, connectionstyle="arc3,rad=0.15", node_size=2500)
    # edges along a lane that skip steps are bent, so they do not run through the steps between
    skip = [(u, v) for u, v in dep if pos[u][1] == pos[v][1] and abs(pos[v][0] - pos[u][0]) > 3.5]
    straight = [e for e in dep if e not in set(skip)]
    nx.draw_networkx_edges(G, pos, edgelist=straight, ax=ax, edge_color="tab:blue", arrows=True,
                           arrowsize=14, node_size=2500)
    nx.draw_networkx_edges(G, pos, edgelist=skip, ax=ax, edge_color="tab:blue", arrows=True,
                           arrowsize=14, node_size=2500, connectionstyle="arc3,rad=-0.25")
    colours = {"Reach": "#cfe8ff", "Take": "#c9f2c9", "PutSomethingSomewhere": "#fff2b3",
               "Release": "#f2d4f7", "Approach": "#ffd9b3", "Revolve": "#ffe0e0", "PinInHole": "#ffb3b3"}
    for n in nodes:
        d = G.nodes[n]
        x, y = pos[n]
        ax.text(x, y, _label(d), ha="center", va="center", fontsize=8,
                bbox=dict(boxstyle="round,pad=0.4", fc=colours.get(d["activity"], "#eeeeee"), ec="0.3"))
    for h, y in lanes.items():
        if any(G.nodes[n].get("channel") == h for n in nodes):
            ax.text(-2.0, y * 1.6, h, ha="right", va="center", fontsize=10, fontweight="bold")
    if nodes:
        ax.set_xlim(-3.5, max(x for x, _ in pos.values()) + 2.0)
        ys = [y for _, y in pos.values()]
        ax.set_ylim(min(ys) - 1.0, max(ys) + 1.0)
    ax.set_title(f"task graph {G.graph.get('rec_id', '')}: blue = dependsOn, dashed = next (time runs left to right)",
                 fontsize=10)
    ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_task_graph(G: nx.DiGraph, path) -> None:
    """Write a task graph; the format follows the extension.

    ``.ttl`` (Turtle via :func:`task_graph_to_rdf`), ``.nt``, ``.graphml``
    (lists as JSON strings), ``.dot`` (:func:`task_graph_to_dot`) or
    ``.png`` (steps left to right by time, one lane per hand).
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext == ".ttl":
        with open(path, "w", encoding="utf-8") as f:
            f.write(rdf_to_turtle(task_graph_to_rdf(G)))
    elif ext == ".nt":
        task_graph_to_rdf(G).serialize(path, format="nt", encoding="utf-8")
    elif ext == ".graphml":
        nx.write_graphml(_graphml_ready(G), path)
    elif ext == ".dot":
        with open(path, "w", encoding="utf-8") as f:
            f.write(task_graph_to_dot(G))
    elif ext == ".png":
        _draw_png(G, path)
    else:
        raise TaskGraphError(f"{path}: unknown task graph format {ext!r} (use .ttl, .nt, .graphml, .dot or .png)")
