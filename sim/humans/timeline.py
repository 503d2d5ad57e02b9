"""The timeline a script writes: per hand, segments, grip events, the
two-hand phases, and the script's noise-free belief of where every part is.

A plan knows no threshold of the rules: the truth it carries is the script's.
"""
from __future__ import annotations

import math

import numpy as np

from ...reasoner.geometry import quat_multiply, quat_normalise, quat_rotate
from ..poses import angle_between, compose, minjerk, relative, slerp, yaw_quat
from ..scene import Scene
from .motion import Segment, blend_duration, blend_motion, chain_motion, lerp_motion
from .persons import Person
from .styles import STYLES, Style

__all__ = ["Plan", "HANDS", "GRASP_HEIGHT"]

HANDS = ("left", "right")
#: How far above the top of a part the scripted hand closes its grip (m, uniform in
#: this range): well inside the world's grasp radius, so the grip takes that part.
GRASP_HEIGHT = (0.015, 0.03)


class Plan:
    """The timeline builder; keeps a noise-free belief of where every part is."""

    def __init__(self, scene: Scene, person: Person, rng: np.random.Generator, style: Style | None = None):
        self.scene, self.person, self.rng = scene, person, rng
        self.style = style or STYLES["reference"]
        top = scene.table.top
        self.rest = {"left": (np.array([scene.person_x + 0.28, 0.22, top + 0.18]), yaw_quat(-0.2)),
                     "right": (np.array([scene.person_x + 0.28, -0.22, top + 0.18]), yaw_quat(0.2))}
        self.t = {h: 0.0 for h in HANDS}
        self.pose = {h: (self.rest[h][0].copy(), self.rest[h][1].copy()) for h in HANDS}
        self.segs: dict[str, list[Segment]] = {h: [] for h in HANDS}
        self.grips: dict[str, list[tuple[float, int]]] = {h: [(0.0, 0)] for h in HANDS}
        self.both: list[tuple[float, float, str]] = []    # (t0, t1, two-hand phase)
        self.aims: list = []                               # :class:`.aim.Aim` of each join
        self.towers: list[tuple[str, ...]] = []            # each stack step's blocks, base first
        self.obj = {p.id: (np.asarray(p.pos, float), np.asarray(p.quat, float)) for p in scene.parts}
        self.root = {p.id: p.id for p in scene.parts}
        self.held: dict[str, str | None] = {h: None for h in HANDS}
        self.offset: dict[str, dict] = {h: {} for h in HANDS}
        self.spec = {p.id: p for p in scene.parts}
        self.conns = {p.id: p.connectors for p in scene.parts}

    # ---- durations and randomness
    def dur(self, base: float) -> float:
        """``base`` seconds at this person's speed, +-15 %."""
        return base / self.person.speed * float(self.rng.uniform(0.85, 1.15))

    def move_time(self, p0, q0, p1, q1) -> float:
        """How long this person takes to move the hand from pose 0 to pose 1."""
        dist = float(np.linalg.norm(np.asarray(p1) - np.asarray(p0)))
        ang = angle_between(q0, q1)
        return self.dur(0.35 + 1.5 * dist + 0.35 * ang)

    # ---- timeline primitives
    def _follow(self, h):
        """Held parts follow the hand (belief)."""
        hp, hq = self.pose[h]
        for o, (op, oq) in self.offset[h].items():
            self.obj[o] = compose(hp, hq, op, oq)

    def add(self, h, fn, dur, label, end_pose, shaped=True, shape=None):
        """Append a segment of ``dur`` seconds to hand ``h``'s timeline, ending at ``end_pose``
        (``fn``, ``shaped`` and ``shape`` as :class:`~.motion.Segment` takes them; the shape
        drawn from the style when not given). Returns the segment."""
        t0 = self.t[h]
        if shaped and shape is None:
            shape = self.style.shape(self.rng)
        seg = Segment(t0, t0 + dur, label, fn, shaped, shape) if shaped else Segment(t0, t0 + dur, label, fn, False)
        self.segs[h].append(seg)
        self.t[h] = t0 + dur
        self.pose[h] = (np.asarray(end_pose[0], float), quat_normalise(np.asarray(end_pose[1], float)))
        self._follow(h)
        return seg

    def hold(self, h, dur, label):
        """Hand ``h`` holds still for ``dur`` seconds."""
        if dur <= 0:
            return
        p, q = self.pose[h]
        self.add(h, lerp_motion(p, q, p, q), dur, label, (p, q), shape=minjerk)    # still: no profile drawn

    def move(self, h, p, q, dur, label):
        """Hand ``h`` moves to pose ``(p, q)`` in ``dur`` seconds."""
        p0, q0 = self.pose[h]
        self.add(h, lerp_motion(p0, q0, p, q), dur, label, (p, q))

    def move_via(self, h, via, p, q, d1, d2, label):
        """Hand ``h`` moves to ``via`` (``d1`` s) and on to pose ``(p, q)`` (``d2`` s) in one
        movement: the second part sets off at 50 to 80 % of the first (drawn), without a stop."""
        p0, q0 = self.pose[h]
        t2 = d1 * float(self.rng.uniform(0.5, 0.8))
        self.add(h, blend_motion(p0, q0, via, p, q, d1, t2, d2, self.style.shape(self.rng)),
                 blend_duration(d1, t2, d2), label, (p, q), shaped=False)

    def chain(self, h, pieces, label, end_pose) -> list[float]:
        """Hand ``h`` makes ``pieces`` (``(fn, seconds)``, each ``fn`` a path of its own
        progress) as one movement with one speed profile, ending at ``end_pose``.
        Returns the time each piece ends."""
        fn, ends = chain_motion(pieces)
        dur = float(sum(d for _, d in pieces))
        seg = self.add(h, fn, dur, label, end_pose)
        grid = np.linspace(0.0, 1.0, 2001)
        prog = seg.shape(grid)                 # the time at which the shaped progress reaches each end
        return [seg.t0 + dur * float(np.interp(e, prog, grid)) for e in ends]

    def sync(self, labels: dict):
        """The hand that is behind waits for the other, labelled ``labels[hand]``."""
        tm = max(self.t.values())
        for h in HANDS:
            self.hold(h, tm - self.t[h], labels[h])

    def grip(self, h, v):
        """The grip of hand ``h`` closes (1) or opens (0) now."""
        self.grips[h].append((self.t[h], int(v)))

    def members(self, o):
        """The parts of ``o``'s sub-assembly (belief)."""
        r = self.root[o]
        return [k for k, v in self.root.items() if v == r]

    def close(self, h, o):
        """Hand ``h`` closes its grip on ``o``: its sub-assembly follows the hand."""
        self.grip(h, 1)
        self.held[h] = o
        hp, hq = self.pose[h]
        self.offset[h] = {m: relative(hp, hq, *self.obj[m]) for m in self.members(o)}

    def open(self, h):
        """Hand ``h`` opens its grip."""
        self.grip(h, 0)
        self.held[h] = None
        self.offset[h] = {}

    def other(self, h):
        """The other hand."""
        return "left" if h == "right" else "right"

    # ---- grasping
    def grasp_pose(self, o):
        """Where the hand closes on ``o``: above its top, along its long axis, GRASP_HEIGHT up."""
        p, q = self.obj[o]
        half = self.spec[o].half
        R = quat_rotate(np.broadcast_to(q, (3, 4)), np.eye(3))   # rows: local axes in world
        ez = float(np.sum(np.abs(R[:, 2]) * half))
        k = int(np.argmax(half))
        axis = R[k]
        off = axis * half[k] * float(self.rng.uniform(-0.3, 0.3))
        hp = p + off + np.array([0, 0, ez + float(self.rng.uniform(*GRASP_HEIGHT))])
        yaw = math.atan2(axis[1], axis[0]) if abs(axis[2]) < 0.9 else float(self.rng.uniform(-1, 1))
        if abs(yaw) > math.pi / 2:       # a hand does not twist backwards
            yaw -= math.copysign(math.pi, yaw)
        return hp, yaw_quat(yaw + float(self.rng.uniform(-0.15, 0.15)))

    def reach_and_take(self, h, o):
        """Reach (maybe hesitating), grip, hold (Take), maybe re-grasp."""
        tp, tq = self.grasp_pose(o)
        p0, q0 = self.pose[h]
        rng = self.rng
        if rng.random() < self.person.hesitation:
            f = float(rng.uniform(0.35, 0.7))
            mp = p0 + (tp - p0) * f + rng.normal(0, 0.01, 3)
            mq = slerp(q0, tq, f)
            self.move(h, mp, mq, self.move_time(p0, q0, mp, mq), "Reach")
            self.hold(h, float(rng.uniform(0.2, 0.6)), "Reach")
        self.move(h, tp, tq, self.move_time(*self.pose[h], tp, tq), "Reach")
        self.hold(h, max(0.0, rng.normal(self.person.grip_delay, 0.02)), "Reach")
        self.close(h, o)
        self.hold(h, self.dur(0.3), "Take")
        if rng.random() < self.person.regrasp:
            self.open(h)
            self.hold(h, self.dur(0.12), "Reach")
            ap = tp + np.array([*rng.normal(0, 0.012, 2), 0.0])
            aq = quat_multiply(yaw_quat(float(rng.normal(0, 0.2))), tq)
            self.move(h, ap, aq, self.dur(0.35), "Reach")
            self.hold(h, max(0.0, rng.normal(self.person.grip_delay, 0.02)), "Reach")
            self.close(h, o)
            self.hold(h, self.dur(0.3), "Take")

    def carry_to(self, h, delta_p, delta_q, pivot, label="PutSomethingSomewhere", lift=0.10):
        """Move the held assembly by the world rotation delta_q about ``pivot`` then to
        ``pivot + delta_p``; lifting it by ``lift`` first, in the same movement."""
        hp, hq = self.pose[h]
        up = hp + np.array([0, 0, lift])
        nq = quat_normalise(quat_multiply(delta_q, hq))
        np_ = delta_p + quat_rotate(delta_q, up - pivot)
        if lift > 0:
            self.move_via(h, up, np_, nq, self.dur(0.3 + 1.5 * lift), self.move_time(up, hq, np_, nq), label)
        else:
            self.move(h, np_, nq, self.move_time(hp, hq, np_, nq), label)
