"""The connector mechanism of the paper (section 3.2) as pure functions.

A pair of matching connectors (pin into hole) on parts of two different
(sub-)assemblies is *connectable* when their collision cubes (CCC, a cube of
``ccc_size`` at each connector) touch and equations 1 and 2 hold
(``reasoner.geometry.connector_test``). When a hand lets go of a part in that
state, the part (with its whole sub-assembly) moves along its connector's
own z until the orientation cubes (CCO, at the connector frames) coincide,
and the two sub-assemblies become one rigid body.

``plan_snaps`` decides; the worlds (``physics.kinematic``, ``physics.bullet``) apply.
No PyBullet here.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from ...reasoner.geometry import connector_test, connector_world
from ...reasoner.records import Connector
from ..poses import compose, frame_quat, inverse, obb_overlap, quat_matrix
from .spec import MATCHES

__all__ = ["Snap", "HeldState", "connectable_pairs", "plan_snaps", "mated_pose"]

Pose = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Snap:
    """A snap that happens: the moving sub-assembly's transform onto the fixed connector."""
    moving: str            # "object.connector" on the released sub-assembly
    fixed: str             # "object.connector" on the other hand's sub-assembly
    delta_pos: np.ndarray  # world transform to apply to every part of the moving sub-assembly
    delta_quat: np.ndarray
    distance: float        # connector centres before the snap, m

    @property
    def moving_object(self) -> str:
        """The object of the moving connector."""
        return self.moving.split(".")[0]

    @property
    def fixed_object(self) -> str:
        """The object of the fixed connector."""
        return self.fixed.split(".")[0]


@dataclass(frozen=True)
class HeldState:
    """What the hands hold in a frame, which of them open, and the sub-assemblies."""
    held: Mapping[str, str | None]          # hand -> object it holds (None: nothing)
    opening: tuple[str, ...] = ()           # hands whose grip opens in this frame
    assembly: Mapping[str, str] = field(default_factory=dict)   # object -> root of its sub-assembly

    def root(self, obj: str) -> str:
        """The root of ``obj``'s sub-assembly."""
        return self.assembly.get(obj, obj)

    def members(self, obj: str) -> list[str]:
        """The objects of ``obj``'s sub-assembly (``[obj]`` when none is known)."""
        r = self.root(obj)
        out = [o for o, root in self.assembly.items() if root == r]
        return out if out else [obj]


def connectable_pairs(poses: Mapping[str, Pose], connectors: Mapping[str, tuple[Connector, ...]],
                      group_a, group_b, thresholds: Mapping[str, float], keep=frozenset()):
    """Matching connector pairs between two groups of objects meeting the snap conditions.

    A pair becomes connectable when its collision cubes touch and equations 1
    and 2 hold (``epsilon_d``, ``epsilon_cos``); a pair in ``keep`` (refs
    ``"a.ca"`` and ``"b.cb"``, either order: the pairs connectable in the frame
    before) stays connectable while it is within ``epsilon_d_keep`` and
    ``epsilon_cos_keep`` (hysteresis, as the reasoner derives the flag).
    Returns ``[(distance, "a.ca", "b.cb"), ...]`` sorted by distance.
    """
    eps_d = float(thresholds["epsilon_d"])
    eps_cos = float(thresholds["epsilon_cos"])
    eps_d_keep = max(eps_d, float(thresholds.get("epsilon_d_keep", eps_d)))
    eps_cos_keep = max(eps_cos, float(thresholds.get("epsilon_cos_keep", eps_cos)))
    half = np.full(3, float(thresholds.get("ccc_size", 0.02)) / 2)
    world_b = []
    for b in group_b:
        if connectors.get(b):
            Rb = quat_matrix(poses[b][1])
            for cb in connectors[b]:
                world_b.append((b, cb, poses[b][0] + Rb @ np.asarray(cb.pos, float), Rb))
    out = []
    if not world_b:
        return out
    for a in group_a:
        if not connectors.get(a):
            continue
        Ra = quat_matrix(poses[a][1])
        for ca in connectors[a]:
            pa = poses[a][0] + Ra @ np.asarray(ca.pos, float)
            for b, cb, pb, Rb in world_b:
                if (ca.kind, cb.kind) not in MATCHES:
                    continue
                d = pa - pb
                dist = float(np.sqrt(d @ d))
                ra, rb = f"{a}.{ca.id}", f"{b}.{cb.id}"
                kept = bool(keep) and ((ra, rb) in keep or (rb, ra) in keep)
                if dist >= (eps_d_keep if kept else eps_d):
                    continue
                wa = _conn_world(poses[a], ca)
                wb = _conn_world(poses[b], cb)
                if kept:
                    if not connector_test(wa[0], wb[0], wa[1], wb[1], wa[2], wb[2],
                                          epsilon_d=eps_d_keep, epsilon_cos=eps_cos_keep):
                        continue
                elif not (connector_test(wa[0], wb[0], wa[1], wb[1], wa[2], wb[2],
                                         epsilon_d=eps_d, epsilon_cos=eps_cos)
                          and obb_overlap(wa[0], _frame(poses[a], ca), half,
                                          wb[0], _frame(poses[b], cb), half)):   # the CCCs touch
                    continue
                out.append((dist, ra, rb))
    out.sort()
    return out


def _conn_world(pose: Pose, c: Connector):
    return connector_world(pose[0], pose[1], np.asarray(c.pos, float), np.asarray(c.forward, float),
                           np.asarray(c.up, float))


def _frame(pose: Pose, c: Connector) -> np.ndarray:
    return compose(pose[0], pose[1], np.asarray(c.pos, float), frame_quat(c.forward, c.up))[1]


def mated_pose(fixed_pose: Pose, fixed_conn: Connector, moving_conn: Connector) -> Pose:
    """Pose of the moving part whose connector frame (CCO) coincides with the fixed one's."""
    fp, fq = compose(fixed_pose[0], fixed_pose[1], np.asarray(fixed_conn.pos, float),
                     frame_quat(fixed_conn.forward, fixed_conn.up))
    ip, iq = inverse(np.asarray(moving_conn.pos, float), frame_quat(moving_conn.forward, moving_conn.up))
    return compose(fp, fq, ip, iq)


def plan_snaps(poses: Mapping[str, Pose], connectors: Mapping[str, tuple[Connector, ...]],
               held_state: HeldState, thresholds: Mapping[str, float], keep=frozenset()) -> list[Snap]:
    """The snaps that happen in this frame.

    A hand that opens its grip on part X while the other hand holds part Y of
    another sub-assembly, with a connectable pair between the two
    sub-assemblies: X's sub-assembly snaps onto Y's (the nearest pair wins).
    ``keep``: the pairs connectable in the frame before (:func:`connectable_pairs`).
    """
    snaps: list[Snap] = []
    for hand in held_state.opening:
        x = held_state.held.get(hand)
        if x is None:
            continue
        for other, y in held_state.held.items():
            if other == hand or y is None or held_state.root(y) == held_state.root(x):
                continue
            pairs = connectable_pairs(poses, connectors, held_state.members(x),
                                      held_state.members(y), thresholds, keep)
            if not pairs:
                continue
            dist, mref, fref = pairs[0]
            mo, mc = mref.split(".")
            fo, fc = fref.split(".")
            mconn = next(c for c in connectors[mo] if c.id == mc)
            fconn = next(c for c in connectors[fo] if c.id == fc)
            tp, tq = mated_pose(poses[fo], fconn, mconn)
            ip, iq = inverse(*poses[mo])
            dp, dq = compose(tp, tq, ip, iq)
            snaps.append(Snap(mref, fref, dp, dq, dist))
            break
    return snaps
