"""What both worlds keep and decide alike: poses, sub-assemblies, what each hand holds.

The kinematic and the PyBullet world share these: the object a closing grip
takes, the connectable pairs of the two held sub-assemblies, and the frame
dict (recording format v1, z-up) they write.
"""
from __future__ import annotations

import math

import numpy as np

from ...reasoner.geometry import box_distance
from ..humans.truth import two_hand_truth
from ..scene.snap import HeldState, connectable_pairs

__all__ = ["WorldState", "grasp_target", "connectable_of", "observed_truth", "frame_dict"]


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
        self.connectable: frozenset = frozenset()   # connector pairs connectable in the last frame

    def members(self, o):
        """The parts of ``o``'s sub-assembly."""
        r = self.root[o]
        return [k for k, v in self.root.items() if v == r]

    def held_roots(self, except_hand=None):
        """The sub-assemblies the hands (but ``except_hand``) hold."""
        return {self.root[o] for h, o in self.held.items() if o is not None and h != except_hand}

    def merge(self, moving_obj, fixed_obj):
        """``moving_obj``'s sub-assembly joins ``fixed_obj``'s."""
        new = self.root[fixed_obj]
        for m in self.members(moving_obj):
            self.root[m] = new

    def held_state(self, opening=()):
        """What the snap decision needs: who holds what, which hands open."""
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


def connectable_of(state: WorldState, hands):
    """Matching connector pairs (sorted ``[a, b]`` refs) of the two held sub-assemblies
    meeting the snap conditions, with the hysteresis of
    :func:`~..scene.snap.connectable_pairs` from the frame before (kept in
    ``state.connectable``); ``[]`` unless both hands hold different sub-assemblies."""
    held = [state.held.get(h) for h in hands]
    if len(held) != 2 or None in held or state.root[held[0]] == state.root[held[1]]:
        state.connectable = frozenset()
        return []
    pairs = connectable_pairs(state.pose, state.conns, state.members(held[0]),
                              state.members(held[1]), state.thr, state.connectable)
    out = sorted(sorted([a, b]) for _, a, b in pairs)
    state.connectable = frozenset(tuple(p) for p in out)
    return out


def observed_truth(state: WorldState, hands, truth: dict | None, contacts, connectable) -> dict | None:
    """The script's truth of a frame with its two-hand label decided by the world's state.

    Where both hands hold parts of different sub-assemblies, the two-hand
    label is :func:`~..humans.truth.two_hand_truth` of the script's, of
    whether ``contacts`` (the world's touching pairs this frame) link the two
    sub-assemblies and of whether ``connectable`` (the world's pairs, as
    :func:`connectable_of` gives them) is not empty.
    """
    if truth is None:
        return None
    held = [state.held.get(h) for h in hands]
    if len(held) != 2 or None in held or state.root[held[0]] == state.root[held[1]]:
        return truth
    ra, rb = state.root[held[0]], state.root[held[1]]
    touching = any({state.root[a], state.root[b]} == {ra, rb} for a, b in contacts)
    both = two_hand_truth(truth.get("both"), touching, bool(connectable))
    return truth if both == truth.get("both") else {**truth, "both": both}


def frame_dict(t, hands, hpos, hquat, grip, objects, held, contacts, connectable, events, truth):
    """One frame of a recording (format v1, z-up) as a dict; ``events`` and ``truth`` only when given."""
    f = {"t": float(t),
         "hands": {h: {"pos": hpos[i], "quat": hquat[i], "grip": int(grip[i])} for i, h in enumerate(hands)},
         "objects": objects,
         "held": held, "contacts": contacts, "connectable": connectable}
    if events:
        f["events"] = events
    if truth is not None:
        f["truth"] = truth
    return f
