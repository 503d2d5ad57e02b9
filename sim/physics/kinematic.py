"""A kinematic world (no physics, no PyBullet) that plays a demonstration.

A closing grip takes the nearest object within the grasp radius (its whole
sub-assembly follows the hand rigidly); an opening grip lets go, and
``scene.snap.plan_snaps`` decides whether the released part snaps onto the part in
the other hand. A part let go without a snap drops straight onto the table, or
onto a part under it.
Contacts are box overlaps within the contact tolerance between parts of
different sub-assemblies; ``connectable`` lists matching connector pairs of the
two held sub-assemblies meeting equations 1 and 2.
"""
from __future__ import annotations

import numpy as np

from ..humans import Demo
from ..humans.aim import Aiming
from ..poses import box_corners, compose, obb_overlap, relative
from ..scene.snap import plan_snaps
from .state import WorldState, connectable_of, frame_dict, grasp_target, observed_truth

__all__ = ["play_kinematic", "contacts_of"]


def _drop(state: WorldState, o):
    """A sub-assembly let go without a snap falls straight down onto the table, or onto
    the highest top of another part (its box's corners' top) under it: one whose
    footprint (the boxes' corners' x-y extents) overlaps the falling parts' and
    whose top is no higher than their bottom (a block set down on a block rests on it)."""
    members = state.members(o)
    corners = [box_corners(*state.pose[m], state.spec[m].half) for m in members]
    low = min(float(np.min(c[:, 2])) for c in corners)
    lo_xy = np.min([c[:, :2].min(axis=0) for c in corners], axis=0)
    hi_xy = np.max([c[:, :2].max(axis=0) for c in corners], axis=0)
    floor = state.scene.table.top
    for p in state.pose:
        if p in members:
            continue
        c = box_corners(*state.pose[p], state.spec[p].half)
        top = float(np.max(c[:, 2]))
        if floor < top <= low + 1e-6 and np.all(c[:, :2].min(axis=0) < hi_xy) \
                and np.all(c[:, :2].max(axis=0) > lo_xy):
            floor = top
    dz = floor - low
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


def play_kinematic(demo: Demo):
    """Frames (spec v1 dicts, z-up) of the demonstration in the kinematic world."""
    state = WorldState(demo.scene, demo.thresholds)
    hands = demo.hands
    state.held = {h: None for h in hands}
    state.offset = {h: {} for h in hands}
    prev = np.zeros(len(hands), np.int8)
    cache: dict = {}
    frames = []
    aiming = Aiming(demo.aims, hands)

    def seen(aim):                       # the mate, and the part in the hand's frame, as they are
        if aim.part not in state.offset[aim.hand]:
            return aim.mate_pose, aim.part_offset
        return state.pose[aim.mate], state.offset[aim.hand][aim.part]

    for k in range(len(demo.t)):
        g = demo.grip[k]
        hp, hq = aiming.hand_poses(demo.t[k], demo.hand_pos[k], demo.hand_quat[k], seen)
        moved: set = set()
        for i, h in enumerate(hands):                       # held parts follow their hands
            for o, (op, oq) in state.offset[h].items():
                state.pose[o] = compose(hp[i], hq[i], op, oq)
                moved.add(o)
        events = []
        opening = [h for i, h in enumerate(hands) if prev[i] == 1 and g[i] == 0]
        if opening:
            for s in plan_snaps(state.pose, state.conns, state.held_state(opening), state.thr,
                                  state.connectable):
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
        contacts = contacts_of(state, moved if k else set(state.pose), cache)
        connectable = connectable_of(state, hands)
        frames.append(frame_dict(demo.t[k], hands, hp, hq, g, objects, dict(state.held), contacts,
                                 connectable, events,
                                 observed_truth(state, hands, demo.truth[k], contacts, connectable)))
    return frames
