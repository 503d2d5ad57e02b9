"""Segments become a task graph of one step per segment: the log of a demonstration.

A step is one segment worth executing: every activity but the idle ones (the
rules' activities of role ``idle``: one-hand ``Idle`` and two-hand ``Idle``).
Consecutive segments that differ only by noise are kept as they are. The
plan a robot performs (:mod:`.plan`, what the command line writes) joins
fragments, lets two-hand steps absorb one-hand ones and orders steps only by
need; this graph keeps every segment and orders every step after the one
before it.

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

In RDF (:func:`~vrdemo.reasoner.taskgraph.rdf.task_graph_to_rdf`) an edge
``u -> v`` becomes ``u vr:next v`` and ``v vr:dependsOn u``.
"""
from __future__ import annotations

from typing import Sequence

import networkx as nx

from ..errors import VrdemoError
from ..knowledge.facts import activity_iri
from ..records import Header, Segment
from ..rules import Rules, packaged_rules

__all__ = ["build_task_graph", "idle_activities", "packaged_rules", "lanes", "TaskGraphError"]


class TaskGraphError(VrdemoError, ValueError):
    """A task graph cannot be built or written (unknown format, bad snap)."""


def idle_activities(rules: Rules | None = None) -> frozenset[str]:
    """Names of the activities that are no step: the rules' role ``idle``.

    A two-hand idle activity is also known by its ontology class name (facts
    read back name two-hand ``Idle`` ``TwoHandIdle``): a segment labelled so
    is no step either.

    >>> sorted(idle_activities())
    ['Idle', 'TwoHandIdle']
    """
    rules = packaged_rules() if rules is None else rules
    names = set(rules.with_role("idle"))
    for a in rules.activities:
        if a.role == "idle" and a.scope == "both":
            names.add(activity_iri(a.name, "both").rsplit("#", 1)[-1])
    return frozenset(names)


def _step_objects(seg: Segment) -> tuple[str, ...]:
    objs = [o for o in (seg.object_in_hand, seg.object_acted_on, *seg.objects) if o]
    return tuple(dict.fromkeys(objs))


def _connector_owner(header: Header) -> dict[str, str]:
    return {f"{o.id}.{c.id}": o.id for o in header.objects for c in o.connectors}


def lanes(segments: Sequence[Segment], header: Header | None) -> tuple[list[str], dict[str, int]]:
    """The hands (the header's, then any other channel the segments name) and each lane's rank ("both" last)."""
    hands = list(header.hands) if header is not None else []
    for s in segments:
        if s.channel != "both" and s.channel not in hands:
            hands.append(s.channel)
    rank = {h: i for i, h in enumerate(hands)}
    rank["both"] = len(hands)
    return hands, rank


def build_task_graph(segments: Sequence[Segment], snaps: Sequence[dict] = (), header: Header | None = None,
                     rec_id: str = "demo", rules: Rules | None = None) -> nx.DiGraph:
    """Build the task graph of one demonstration.

    Parameters
    ----------
    segments : list of Segment
        All segments of the recording, any channel, any order. Their
        position in this list is the segment number of the facts
        (``<rec>/segment/<k>``), kept as the node attribute ``segment``.
    snaps : list of dict
        ``{"t": float, "frame": int, "connectors": ["rod_1.a", "node_1.c0"]}``:
        each snap is attached as an effect to the join step (PinInHole) it ends.
    header : Header, optional
        Hands (lanes) and connector owners; without it hands are taken from
        the segments and a connector ``"rod_1.a"`` belongs to ``"rod_1"``.
    rec_id : str
        Names the demonstration (``G.graph["rec_id"]``).
    rules : Rules, optional
        The vocabulary: which activities are idle (no step) and which join
        (take snaps); the packaged rules by default.

    Returns
    -------
    networkx.DiGraph
        Nodes ``"s<index>"`` with attributes ``activity``, ``channel``,
        ``hands``, ``object`` (in hand), ``target`` (acted on), ``objects``,
        ``t_start``, ``t_end``, ``start``, ``end``, ``index``, ``segment``,
        ``effects``, ``demonstrations`` (1). Snaps no join step ends are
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
    rules = packaged_rules() if rules is None else rules
    idle, join = idle_activities(rules), rules.with_role("join")
    hands, lane_rank = lanes(segments, header)
    owner = _connector_owner(header) if header is not None else {}

    chosen = [(k, s) for k, s in enumerate(segments) if s.activity not in idle]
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

    # snaps: effects of the join steps they end
    for snap in snaps:
        conns = list(snap.get("connectors", ()))
        parts = [owner.get(c, c.rsplit(".", 1)[0]) for c in conns]
        effect = {"type": "snap", "connectors": conns, "t": snap.get("t"), "frame": snap.get("frame"),
                  "derived": bool(snap.get("derived"))}
        step = _join_for_snap(G, nodes, snap, parts, join)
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


def _join_for_snap(G, nodes, snap, parts, join) -> str | None:
    """The join step (an activity of ``join``) a snap ends: its objects hold the
    snap's parts, and it ends nearest to the snap (frames when given, otherwise time)."""
    frame, t = snap.get("frame"), snap.get("t")
    best, best_gap = None, None
    for n in nodes:
        d = G.nodes[n]
        if d["activity"] not in join or not set(parts) <= set(d["objects"]):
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
