"""Simulated people performing a scene's task (pure Python + numpy, no PyBullet).

A demonstration is planned as a timeline per hand: segments of minimum-jerk
motion (or holding still), grip button events, and the activity label the
script *means* in each segment. The ground truth of a frame is the label of
the segment its time falls in (and, for both hands, of the script's two-hand
phase); it never comes from the reasoner's rules.

The labels each phase of the script means, and where the script's phase
boundaries stand against an observer's, are set out in :mod:`.truth`. The
``thresholds`` a demonstration carries are the *world's* (what a grip takes,
which parts touch, which connectors snap); the plan and its truth never see
them.
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass, field, replace

import numpy as np

from ...reasoner.geometry import quat_multiply, quat_normalise
from ..poses import obb_overlap, yaw_quat
from ..scene import Scene
from ..thresholds import load_thresholds
from .motion import frame_times, sample_segments
from .persons import Person, get_person, tracking_noise
from .script import join_step, put_down_step, stack_step
from .styles import Style, get_style
from .timeline import HANDS, Plan
from .truth import truth_at

__all__ = ["Demo", "demonstrate"]


@dataclass
class Demo:
    """One planned demonstration sampled at its frame times, with the truth of each frame."""
    scene: Scene
    person: Person
    seed: int
    t: np.ndarray            # (n,)
    hand_pos: np.ndarray     # (n, 2, 3) with tremor and tracking noise
    hand_quat: np.ndarray    # (n, 2, 4)
    grip: np.ndarray         # (n, 2) int8
    truth: list              # n dicts {"left", "right", "both"}
    thresholds: dict         # the world's (grasp, contact, snap), not the truth's
    hands: tuple = HANDS
    plan: object = field(default=None, repr=False)
    style: Style = field(default_factory=lambda: get_style("reference"))

    @property
    def aims(self) -> list:
        """Where the person aims each join at what it sees (:mod:`.aim`); none without a plan."""
        return list(self.plan.aims) if self.plan is not None else []

    @property
    def duration(self) -> float:
        """Time of the last frame, s."""
        return float(self.t[-1]) if len(self.t) else 0.0


def laid_out(scene: Scene, style: Style, rng: np.random.Generator) -> Scene:
    """``scene`` with its parts where the style lays them (:meth:`.styles.Style.place`).

    Each part is moved on the table and turned about the vertical, a draw at
    a time, keeping 1 cm clear of the parts placed before it and on the
    table; a part no draw fits stays where the scene puts it.
    """
    if style.layout == (0.0, 0.0):
        return scene
    table = scene.table
    placed, parts = [], []
    for p in scene.parts:
        pos, quat = np.asarray(p.pos, float), np.asarray(p.quat, float)
        for _ in range(40):
            dx, dy, yaw = style.place(rng)
            cand = pos + np.array([dx, dy, 0.0])
            cq = quat_normalise(quat_multiply(yaw_quat(yaw), quat))
            inside = (abs(cand[0] - table.centre[0]) < table.size[0] / 2 - 0.05
                      and abs(cand[1] - table.centre[1]) < table.size[1] / 2 - 0.05)
            if inside and not any(obb_overlap(cand, cq, p.half, q_p, q_q, q_h, margin=0.01)
                                  for q_p, q_q, q_h in placed):
                pos, quat = cand, cq
                break
        placed.append((pos, quat, p.half))
        parts.append(replace(p, pos=tuple(float(x) for x in pos), quat=tuple(float(x) for x in quat)))
    return replace(scene, parts=tuple(parts))


def demonstrate(scene: Scene, person: int | Person, seed: int, *, rate_hz: float = 90.0,
                thresholds: dict | None = None, style: str | Style = "reference") -> Demo:
    """Plan and sample one demonstration of ``scene``'s task steps, in ``style`` (:mod:`.styles`).

    ``thresholds`` default to the rules' (:func:`~vrdemo.sim.thresholds.load_thresholds`)
    with the scene's ``ccc_size``; the ones given replace them.
    """
    person = get_person(person)
    style = get_style(style)
    thr = {**load_thresholds(), **(thresholds or {})}
    thr.setdefault("ccc_size", scene.ccc_size)
    scene = laid_out(scene, style, np.random.default_rng([int(seed), person.id, zlib.crc32(b"layout")]))
    rng = np.random.default_rng([int(seed), person.id, zlib.crc32(scene.name.encode())])
    plan = Plan(scene, person, rng, style)
    B = person.handedness
    A = plan.other(B)
    plan.hold(A, plan.dur(0.8), "Idle")
    plan.hold(B, plan.t[A], "Idle")
    for step in scene.steps:
        if step.kind == "join":
            join_step(plan, A, B, step.bring, step.onto)
        elif step.kind == "put_down":
            put_down_step(plan, A, step.at, step.yaw_deg)
            plan.sync({A: "Idle", B: "Idle"})
        elif step.kind == "stack":
            stack_step(plan, A, B, step.blocks, step.height)
        else:
            raise ValueError(f"scene {scene.name}: no script for a {step.kind!r} step")
    plan.hold(A, plan.dur(0.6), "Idle")
    plan.sync({A: "Idle", B: "Idle"})
    duration = plan.t[A]
    t = frame_times(duration, rate_hz, rng)
    n = len(t)
    hand_pos = np.zeros((n, 2, 3))
    hand_quat = np.zeros((n, 2, 4))
    grip = np.zeros((n, 2), np.int8)
    npos, nq = tracking_noise(person, t, rng, style)
    for i, h in enumerate(HANDS):
        p, q = sample_segments(plan.segs[h], t)
        hand_pos[:, i] = p + npos[:, i]
        hand_quat[:, i] = quat_normalise(quat_multiply(nq[:, i], q))
        ev = plan.grips[h]
        et = np.array([e[0] for e in ev])
        ev_i = np.searchsorted(et, t, side="right") - 1
        grip[:, i] = np.array([e[1] for e in ev], np.int8)[ev_i]
    truth = truth_at(plan, t, HANDS)
    return Demo(scene, person, int(seed), t, hand_pos, hand_quat, grip, truth, thr, HANDS, plan, style)
