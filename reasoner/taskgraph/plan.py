"""One demonstration becomes a plan: steps a robot can perform, their goals, and what each needs first.

The steps are the consolidated runs (:mod:`.consolidate`) that are not
idle. Parts form sub-assemblies, tracked through the snaps in time order:
at first each part is one, and a snap makes one of the two it joins.

Snaps
    each snap is an effect of the join step (a rules activity of role
    ``join``) of the sub-assemblies it joins: a join step whose held parts
    belong to the two sub-assemblies of the snap's parts, nearest the snap
    in time, taken by no earlier snap. Membership decides, not which part a
    hand holds: a hand holding node_1 of the sub-assembly {node_1, rod_1}
    joins rod_1.b to node_2.c2. A snap no join step takes is kept in
    ``G.graph["unattached_effects"]``, written with the graph and listed
    by :func:`plan_warnings`.
Dependencies
    an edge ``u -> v`` (``depends`` true, ``reasons``) only where ``v``
    needs ``u``'s effect: ``"hand:<h>"`` the same hand's previous step,
    ``"object:<id>"`` the previous step on a part of the same
    sub-assembly, ``"snap"`` the previous steps of the joined
    sub-assemblies. Parts a hand passes near (ObjectActedOn while it
    carries something else) make no edge. Independent branches stay
    unordered: every topological order is an order a robot may follow.
Goals
    ``G.nodes[n]["goal"]``, in the parts' own frames (see :mod:`.plan_json`
    for the fields): ``reach`` an object; ``take`` (the hand's pose in the
    object's frame at the grasp);
    ``move``/``place`` (the carried part's world pose at the end; ``place``
    when the hand lets go after it); ``align`` (the second held part in the
    first's frame at the end); ``join`` (the moved part in the frame of the
    part it joins, at the snap, and the connector pair); ``release``.
"""
from __future__ import annotations

from typing import Sequence

import networkx as nx

from ..records import Header, Segment
from ..rules import Rules
from .build import idle_activities, lanes, packaged_rules
from .consolidate import consolidate_segments
from .poses import FramePoses, Pose, relative_pose

__all__ = ["build_plan", "plan_warnings", "goal_frames"]


class _Assemblies:
    """Which sub-assembly each part belongs to, after the snaps so far."""

    def __init__(self, parts):
        self.of = {p: frozenset([p]) for p in parts}

    def get(self, part) -> frozenset:
        return self.of.setdefault(part, frozenset([part]))

    def join(self, a, b) -> frozenset:
        merged = self.get(a) | self.get(b)
        for p in merged:
            self.of[p] = merged
        return merged


def _owner(header: Header | None, connector: str) -> str:
    if header is not None:
        for o in header.objects:
            for c in o.connectors:
                if f"{o.id}.{c.id}" == connector:
                    return o.id
    return connector.rsplit(".", 1)[0]


def _needs(s: Segment) -> list[str]:
    """The parts a step needs: held ones, or the one a free hand reaches for."""
    if s.channel == "both":
        return [o for o in dict.fromkeys(s.objects) if o]
    if s.object_in_hand:
        return [s.object_in_hand]
    return [s.object_acted_on] if s.object_acted_on and s.activity == "Reach" else []


def build_plan(segments: Sequence[Segment], snaps: Sequence[dict] = (), header: Header | None = None,
               poses: dict[int, FramePoses] | None = None, rec_id: str = "demo",
               rules: Rules | None = None) -> nx.DiGraph:
    """The plan of one demonstration.

    Parameters
    ----------
    segments : sequence of Segment
        The recording's segments, every channel.
    snaps : sequence of dict
        ``{"t", "frame", "connectors": [a, b], "derived"}`` in any order
        (``derived``: from the connector mechanism, not a snap event).
    header : Header, optional
        Hands, the frame rate and the connectors' owners.
    poses : dict, optional
        ``frame -> FramePoses`` for the frames :func:`goal_frames` names;
        without them goals name their parts but carry no poses.
    rec_id : str
    rules : Rules, optional
        Vocabulary and ``min_duration`` (the packaged rules by default).

    Returns
    -------
    networkx.DiGraph
        Nodes ``"s<i>"`` as :func:`~.build.build_task_graph` makes them
        (``activity``, ``channel``, ``hands``, ``object``, ``target``,
        ``objects``, times, frames, ``index``, ``effects``,
        ``demonstrations``) and ``role``, ``needs``, ``goal``; only
        dependency edges. ``G.graph["plan"]`` is true.
    """
    rules = packaged_rules() if rules is None else rules
    idle, join = idle_activities(rules), rules.with_role("join")
    runs = consolidate_segments(segments, rules, idle, header.rate_hz if header is not None else None)
    hands, rank = lanes(runs, header)
    steps = sorted((s for s in runs if s.activity not in idle),
                   key=lambda s: (s.t_start, s.start, rank.get(s.channel, 0)))
    parts = [o.id for o in header.objects] if header is not None else []
    G = nx.DiGraph(rec_id=rec_id, hands=list(hands), demonstrations=1, unattached_effects=[], plan=True)
    if header is not None:
        G.graph["object_types"] = {o.id: o.type for o in header.objects}
    for i, s in enumerate(steps):
        objects = list(dict.fromkeys(o for o in (s.object_in_hand, s.object_acted_on, *s.objects) if o))
        G.add_node(f"s{i}", activity=s.activity, channel=s.channel,
                   hands=list(hands) if s.channel == "both" else [s.channel],
                   object=s.object_in_hand, target=s.object_acted_on, objects=objects, needs=_needs(s),
                   t_start=float(s.t_start), t_end=float(s.t_end), start=int(s.start), end=int(s.end),
                   index=i, effects=[], demonstrations=1, role="join" if s.activity in join else "action",
                   goal=None)
    nodes = list(G.nodes)
    asm = _Assemblies(parts)
    snap_at = _attach_snaps(G, nodes, sorted(snaps, key=lambda e: (e.get("frame") or 0, e.get("t") or 0)),
                            header, asm)
    _link(G, nodes, snap_at, parts)
    _goals(G, nodes, poses or {}, snap_at, parts)
    return G


def _attach_snaps(G, nodes, snaps, header, asm: _Assemblies) -> dict:
    """Snaps become effects of join steps; returns ``step -> snap effect`` (and fills the assemblies)."""
    taken: dict[str, dict] = {}
    for snap in snaps:
        conns = list(snap.get("connectors", ()))
        owners = [_owner(header, c) for c in conns]
        groups = [asm.get(p) for p in owners]
        effect = {"type": "snap", "connectors": conns, "t": snap.get("t"), "frame": snap.get("frame"),
                  "parts": owners, "assemblies": [sorted(g) for g in groups],
                  "derived": bool(snap.get("derived"))}
        best, gap = None, None
        frame = snap.get("frame")
        for n in nodes:
            d = G.nodes[n]
            if d["role"] != "join" or n in taken:
                continue
            held = {asm.get(o) for o in d["needs"]}
            if not all(g in held for g in groups):
                continue
            if frame is not None:
                if frame < d["start"]:
                    continue
                g = abs(frame - (d["end"] + 1))
            else:
                g = abs((snap.get("t") or 0.0) - d["t_end"])
            if gap is None or g < gap:
                best, gap = n, g
        if len(owners) == 2:
            asm.join(*owners)
        if best is None:
            G.graph["unattached_effects"].append(effect)
            continue
        G.nodes[best]["effects"].append(effect)
        taken[best] = effect
    return taken


def _link(G, nodes, snap_at: dict, parts) -> None:
    """Dependency edges: the same hand's previous step, the previous step on the same sub-assembly."""
    asm = _Assemblies(parts)
    last_hand: dict[str, str] = {}
    last_part: dict[str, str] = {}
    joins = sorted(((e["frame"] if e.get("frame") is not None else G.nodes[n]["end"]), n, e)
                   for n, e in snap_at.items())
    k = 0

    def link(u, v, reason):
        if u == v:
            return
        if not G.has_edge(u, v):
            G.add_edge(u, v, next=False, next_on=[], depends=True, reasons=[])
        e = G.edges[u, v]
        if reason not in e["reasons"]:
            e["reasons"].append(reason)
        if reason.startswith("hand:"):
            e["next"] = True
            e["next_on"].append(reason[5:])

    for n in nodes:
        d = G.nodes[n]
        while k < len(joins) and joins[k][0] <= d["start"]:
            _, _, e = joins[k]
            if len(e["parts"]) == 2:
                asm.join(*e["parts"])
            k += 1
        for h in d["hands"]:
            if h in last_hand:
                link(last_hand[h], n, f"hand:{h}")
            last_hand[h] = n
        needed = list(d["needs"])
        if n in snap_at:
            needed += [p for p in snap_at[n]["parts"] if p not in needed]
        for o in needed:
            prev = [last_part[p] for p in asm.get(o) if p in last_part]
            if prev:
                u = max(prev, key=lambda m: G.nodes[m]["index"])
                link(u, n, "snap" if o not in d["needs"] else f"object:{o}")
        for o in needed:
            for p in asm.get(o):
                last_part[p] = n


def goal_frames(G: nx.DiGraph) -> set[int]:
    """The frames whose poses the goals of ``G`` read (for :func:`~.poses.read_poses`)."""
    out = set()
    for _, d in G.nodes(data=True):
        out.update((d["start"], d["end"]))
        out.update(e["frame"] for e in d["effects"] if e.get("frame") is not None)
    return out


def _pose_in(poses, frame, ref_kind, ref, kind, name) -> dict | None:
    fp = poses.get(frame)
    if fp is None:
        return None
    try:
        rp = getattr(fp, ref_kind)[ref] if ref is not None else None
        p = getattr(fp, kind)[name]
    except KeyError:
        return None
    return (relative_pose(*rp, *p) if rp is not None else Pose.of(*p)).to_dict()


def _goals(G, nodes, poses, snap_at, parts) -> None:
    asm = _Assemblies(parts)
    held_before: dict[str, str | None] = {}
    by_hand: dict[str, list] = {}
    for n in nodes:
        d = G.nodes[n]
        if d["channel"] != "both":
            by_hand.setdefault(d["channel"], []).append(n)
    next_on_hand = {a: b for seq in by_hand.values() for a, b in zip(seq, seq[1:])}
    for n in nodes:
        d = G.nodes[n]
        act, ch, obj = d["activity"], d["channel"], d["object"]
        if n in snap_at:
            e = snap_at[n]
            sizes = [len(a) for a in e["assemblies"]]
            m = 0 if len(sizes) < 2 or sizes[0] <= sizes[1] else 1
            moved, ref = e["parts"][m], e["parts"][1 - m]
            d["goal"] = {"type": "join", "moved": moved, "reference": ref,
                         "connectors": [e["connectors"][m], e["connectors"][1 - m]],
                         "pose": _pose_in(poses, e.get("frame"), "objects", ref, "objects", moved)}
            if len(e["parts"]) == 2:
                asm.join(*e["parts"])
        elif ch == "both":
            objs = d["needs"]
            d["goal"] = {"type": "align", "objects": objs,
                         "pose": _pose_in(poses, d["end"], "objects", objs[0], "objects", objs[1])
                         if len(objs) == 2 else None}
        elif obj and act == "Take":        # a take of the part held already is a pause, left out before
            d["goal"] = {"type": "take", "object": obj,
                         "grasp": _pose_in(poses, d["start"], "objects", obj, "hands", ch)}
        elif obj:
            after = next_on_hand.get(n)
            lets_go = after is None or G.nodes[after]["object"] != obj
            d["goal"] = {"type": "place" if lets_go else "move", "object": obj,
                         "assembly": sorted(asm.get(obj)),
                         "pose": _pose_in(poses, d["end"], None, None, "objects", obj)}
            if held_before.get(ch) != obj:          # no Take was seen: the grasp is this step's start
                d["goal"]["grasp"] = _pose_in(poses, d["start"], "objects", obj, "hands", ch)
        elif act == "Reach" and d["target"]:
            d["goal"] = {"type": "reach", "object": d["target"]}
        else:
            d["goal"] = {"type": "release" if held_before.get(ch) else "move_hand"}
        if ch != "both":
            held_before[ch] = obj


def plan_warnings(G: nx.DiGraph) -> list[str]:
    """One line for each effect of ``G`` no step took (a snap with no join step of its sub-assemblies)."""
    out = []
    for e in G.graph.get("unattached_effects", []):
        when = f" at {e['t']:.3f} s" if e.get("t") is not None else ""
        out.append(f"warning: {G.graph.get('rec_id', '')}: snap {'+'.join(e.get('connectors', []))}{when} "
                   "is no join step's effect (kept in the graph as unattached)")
    return out
