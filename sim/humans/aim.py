"""A person works a part onto its mate where the mate *is*, not where the script believed.

The script (:mod:`.script`) plans every movement on its belief of where the
parts are. In the PyBullet world that belief drifts from the world by up to
5 mm: parts settle on the table, a grip closes on a trembling hand, and a
long sub-assembly held at one end turns the hand's tremor into millimetres
at its far end. A person who brought a part to where the mate was believed to
be would turn a pin up to 4 mm inside a solid node, or 4 mm off the node's
face. People look: before the part leaves the ready pose they see where the
mate and the part in their hand are, and aim the rest of the join there.
Where the hand does not hold the part (a grasp that missed), the world sees
nothing to correct: ``seen`` gives the belief back.

An :class:`Aim` says when hand ``hand`` does so for one join. The worlds
(:mod:`..physics`) run an :class:`Aiming`: while the part is held still at
the ready pose (``t_watch`` to ``t_look``) the person watches, and sees the
mate and the part in its hand as their mean poses over that time (the
tremor of the hand that holds the mate averages out); then, between
``t_look`` and ``t_aimed`` (the carry from the ready pose), the hand's pose
moves smoothly from the planned one to the corrected one, keeps the
correction until the grip opens, and lets it go over the retreat. The
correction (:func:`correction`) is the world transform that takes the
believed mate to the seen one, and the hand-frame transform that takes the
seen part-in-hand to the believed one. The hand keeps its planned tremor.
The truth does not change: it is the script's phases, at the same times.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...reasoner.geometry import mean_pose
from ..poses import compose, inverse, minjerk, slerp

__all__ = ["Aim", "correction", "aim_weight", "aimed_pose", "Aiming"]

Pose = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Aim:
    """Hand ``hand`` works ``part`` onto ``mate`` (the other hand holds ``mate``'s sub-assembly)."""
    hand: str
    part: str
    mate: str
    mate_pose: Pose      # where the script believed the mate to be, world frame
    part_offset: Pose    # where the script believed the part to be in the hand's frame
    t_watch: float       # the part is held still at the ready pose: the person watches
    t_look: float        # the carry from the ready pose begins: the correction is fixed
    t_aimed: float       # the correction is wholly applied
    t_release: float     # the grip opens
    t_done: float        # the retreat ends: the correction is let go

    def __post_init__(self):
        if not (self.t_watch <= self.t_look <= self.t_aimed <= self.t_release <= self.t_done):
            raise ValueError(f"aim of {self.hand} at {self.part}: times out of order")


def correction(aim: Aim, mate_seen: Pose, part_in_hand_seen: Pose) -> tuple[Pose, Pose]:
    """``(world, hand)``: the planned hand pose ``H`` becomes ``world * H * hand``.

    ``world`` takes the believed mate onto the seen one; ``hand`` takes the
    part where it sits in the hand onto where the script believed it sits, so
    the part ends up where the script meant it, relative to the seen mate.
    """
    world = compose(*mate_seen, *inverse(*aim.mate_pose))
    hand = compose(*aim.part_offset, *inverse(*part_in_hand_seen))
    return world, hand


def aim_weight(aim: Aim, t: float) -> float:
    """How much of the correction the hand applies at time ``t`` (0..1, minimum jerk ramps)."""
    if t <= aim.t_look or t >= aim.t_done:
        return 0.0
    if t < aim.t_aimed:
        return float(minjerk((t - aim.t_look) / (aim.t_aimed - aim.t_look)))
    if t <= aim.t_release:
        return 1.0
    return float(minjerk((aim.t_done - t) / (aim.t_done - aim.t_release)))


def aimed_pose(hp, hq, corr: tuple[Pose, Pose], w: float) -> Pose:
    """The planned hand pose ``(hp, hq)`` with the fraction ``w`` of correction ``corr`` applied."""
    hp = np.asarray(hp, float)
    hq = np.asarray(hq, float)
    if w <= 0.0:
        return hp, hq
    (wp, wq), (rp, rq) = corr
    fp, fq = compose(wp, wq, *compose(hp, hq, rp, rq))
    if w >= 1.0:
        return fp, fq
    return hp + w * (fp - hp), slerp(hq, fq, w)


class Aiming:
    """A world's running state of a demonstration's aims: what is watched, what is corrected.

    ``hand_poses(t, hp, hq, seen)`` returns the poses the hands take at time
    ``t``: ``hp, hq`` are the planned (noisy) ones, (n_hands, 3) and (n_hands, 4);
    ``seen(aim)`` gives ``(mate pose, part pose in the hand's frame)`` as the
    world has them, and is asked on every frame the person watches.
    """

    def __init__(self, aims, hands):
        self.hands = tuple(hands)
        self.todo = {h: sorted((a for a in aims if a.hand == h), key=lambda a: a.t_look)
                     for h in self.hands}
        self.watched: dict[str, list] = {h: [] for h in self.hands}
        self.active: dict[str, tuple[Aim, tuple]] = {}

    def hand_poses(self, t: float, hp, hq, seen):
        """The hands' poses at ``t`` (new arrays when one is corrected, else the inputs)."""
        out_p, out_q = hp, hq
        for i, h in enumerate(self.hands):
            cur = self.active.get(h)
            if cur is not None and t >= cur[0].t_done:
                del self.active[h]
                cur = None
            todo = self.todo[h]
            if cur is None and todo:
                aim = todo[0]
                if aim.t_watch <= t <= aim.t_look:
                    self.watched[h].append(seen(aim))
                elif t > aim.t_look:
                    todo.pop(0)
                    looks = self.watched[h] or [seen(aim)]
                    self.watched[h] = []
                    cur = self.active[h] = (aim, correction(aim, _mean_pose([m for m, _ in looks]),
                                                            _mean_pose([o for _, o in looks])))
            if cur is None:
                continue
            w = aim_weight(cur[0], t)
            if w <= 0.0:
                continue
            p, q = aimed_pose(hp[i], hq[i], cur[1], w)
            if out_p is hp:
                out_p, out_q = np.array(hp, float), np.array(hq, float)
            out_p[i], out_q[i] = p, q
        return out_p, out_q


def _mean_pose(poses) -> Pose:
    """The mean of the poses seen (:func:`~vrdemo.reasoner.geometry.mean_pose`)."""
    return mean_pose([p for p, _ in poses], [q for _, q in poses])
