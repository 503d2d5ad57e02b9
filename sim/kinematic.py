"""A kinematic world (no physics, no PyBullet) that plays a demonstration.

A closing grip takes the nearest object within the grasp radius (its whole
sub-assembly follows the hand rigidly); an opening grip lets go, and
``snap.plan_snaps`` decides whether the released part snaps onto the part in
the other hand. A part let go without a snap drops straight onto the table.
Contacts are box overlaps within the contact tolerance between parts of
different sub-assemblies; ``connectable`` lists matching connector pairs of the
two held sub-assemblies meeting equations 1 and 2.
"""
from __future__ import annotations

import math

import numpy as np

from ..reasoner.geometry import box_distance
from .demonstrator import Demo
from .poses import box_corners, compose, obb_overlap, relative
from .snap import HeldState, connectable_pairs, plan_snaps

__all__ = ["play_kinematic", "WorldState", "grasp_target", "frame_dict"]


class WorldState:
    """Poses, sub-assemblies and what each hand holds (shared by both worlds)."""

    def __init__(self, scene, thresholds):
        self.scene = scene
        self.thr = thresholds
        self.spec = {p.id: p for p in scene.parts}
        self.conns = {p.id: p.connectors for p in scene.parts}
        self.pose = {p.id: (np.asarray(p.pos, float), np.asarray(p.quat, float)) for p in scene.parts}
        self.root = {p.id: p.id for p in scene.parts}
        self.held: dict[str, str | None] = {}
        self.offset: dict[str, dict] = {}

    def members(self, o):
        r = self.root[o]
        return [k for k, v in self.root.items() if v == r]

    def held_roots(self, except_hand=None):
        return {self.root[o] for h, o in self.held.items() if o is not None and h != except_hand}

    def merge(self, moving_obj, fixed_obj):
        new = self.root[fixed_obj]
        for m in self.members(moving_obj):
            self.root[m] = new

    def held_state(self, opening=()):
        return HeldState(dict(self.held), tuple(opening), dict(self.root))


def grasp_target(state: WorldState, hand_pos, hand: str):
    """The object a closing grip takes: nearest box within the grasp radius, not in the
    other hand's sub-assembly."""
    busy = state.held_roots(except_hand=hand)
    best, bd = None, math.inf
    for oid, (p, q) in state.pose.items():
        if state.root[oid] in busy:
            continue
        d = float(box_distance(hand_pos, p, q, state.spec[oid].half))
        if d < bd:
            best, bd = oid, d
    return best if bd <= state.thr["grasp_radius"] else None


def _drop(state: WorldState, o):
    """A sub-assembly let go without a snap falls straight onto the table."""
    low = min(float(np.min(box_corners(*state.pose[m], state.spec[m].half)[:, 2]))
              for m in state.members(o))
    dz = state.scene.table.top - low
    if abs(dz) > 1e-9:
        for m in state.members(o):
            p, q = state.pose[m]
            state.pose[m] = (p + np.array([0, 0, dz]), q)
        return state.members(o)
    return []


def contacts_of(state: WorldState, moved: set, cache: dict):
    """Touching pairs of different sub-assemblies (boxes within the contact tolerance)."""
    m = state.thr["contact_margin"] / 2
    ids = list(state.pose)
    out = []
    for i in range(len(ids)):
        a = ids[i]
        for j in range(i + 1, len(ids)):
            b = ids[j]
            if state.root[a] == state.root[b]:
                continue
            key = (a, b)
            if a not in moved and b not in moved and key in cache:
                hit = cache[key]
            else:
                pa, qa = state.pose[a]
                pb, qb = state.pose[b]
                ha, hb = state.spec[a].half, state.spec[b].half
                d = pa - pb
                reach = float(np.sqrt(ha @ ha) + np.sqrt(hb @ hb)) + 2 * m
                hit = bool(d @ d < reach * reach) and obb_overlap(pa, qa, ha, pb, qb, hb, margin=m)
                cache[key] = hit
            if hit:
                out.append([a, b])
    return out


def connectable_of(state: WorldState, hands):
    held = [state.held.get(h) for h in hands]
    if len(held) != 2 or None in held or state.root[held[0]] == state.root[held[1]]:
        return []
    pairs = connectable_pairs(state.pose, state.conns, state.members(held[0]),
                              state.members(held[1]), state.thr)
    return sorted(sorted([a, b]) for _, a, b in pairs)


def frame_dict(t, hands, hpos, hquat, grip, objects, held, contacts, connectable, events, truth):
    f = {"t": float(t),
         "hands": {h: {"pos": hpos[i], "quat": hquat[i], "grip": int(grip[i])} for i, h in enumerate(hands)},
         "objects": objects,
         "held": held, "contacts": contacts, "connectable": connectable}
    if events:
        f["events"] = events
    if truth is not None:
        f["truth"] = truth
    return f


def play_kinematic(demo: Demo):
    """Frames (spec v1 dicts, z-up) of the demonstration in the kinematic world."""
    state = WorldState(demo.scene, demo.thresholds)
    hands = demo.hands
    state.held = {h: None for h in hands}
    state.offset = {h: {} for h in hands}
    prev = np.zeros(len(hands), np.int8)
    cache: dict = {}
    frames = []
    for k in range(len(demo.t)):
        hp, hq, g = demo.hand_pos[k], demo.hand_quat[k], demo.grip[k]
        moved: set = set()
        for i, h in enumerate(hands):                       # held parts follow their hands
            for o, (op, oq) in state.offset[h].items():
                state.pose[o] = compose(hp[i], hq[i], op, oq)
                moved.add(o)
        events = []
        opening = [h for i, h in enumerate(hands) if prev[i] == 1 and g[i] == 0]
        if opening:
            for s in plan_snaps(state.pose, state.conns, state.held_state(opening), state.thr):
                for m in state.members(s.moving_object):
                    state.pose[m] = compose(s.delta_pos, s.delta_quat, *state.pose[m])
                    moved.add(m)
                state.merge(s.moving_object, s.fixed_object)
                events.append({"type": "snap", "connectors": [s.moving, s.fixed]})
            for h in opening:
                o = state.held[h]
                state.held[h] = None
                state.offset[h] = {}
                if o is not None and state.root[o] not in state.held_roots():
                    moved.update(_drop(state, o))
            for i, h in enumerate(hands):                   # the holder now carries the snapped parts
                o = state.held[h]
                if o is not None:
                    state.offset[h] = {m: relative(hp[i], hq[i], *state.pose[m]) for m in state.members(o)}
        for i, h in enumerate(hands):
            if prev[i] == 0 and g[i] == 1:
                o = grasp_target(state, hp[i], h)
                state.held[h] = o
                state.offset[h] = ({m: relative(hp[i], hq[i], *state.pose[m]) for m in state.members(o)}
                                   if o is not None else {})
        prev = g.copy()
        objects = {o: {"pos": state.pose[o][0], "quat": state.pose[o][1]}
                   for o in (state.pose if k == 0 else sorted(moved))}
        frames.append(frame_dict(demo.t[k], hands, hp, hq, g, objects, dict(state.held),
                                 contacts_of(state, moved if k else set(state.pose), cache),
                                 connectable_of(state, hands), events, demo.truth[k]))
    return frames
