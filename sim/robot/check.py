"""Did the robot build what the person built? The end states compared (pure).

The demonstration's end state is what its recording shows at the end: which
connector pairs were joined (its snap events) and where each part lay. The
robot's is read from its world when it is done. :func:`compare` says whether
they agree: the same connector pairs joined, and every part of the assembly
within ``position_tolerance`` metres and ``angle_tolerance`` degrees of where
the person put it (defaults: 1 cm, 5 degrees).

>>> import numpy as np
>>> still = (0, 0, 0, 1)
>>> person = EndState({frozenset({"rod.a", "node.c0"})}, {"rod": ((0, 0, 0), still), "node": ((0.16, 0, 0), still)})
>>> robot = EndState({frozenset({"rod.a", "node.c0"})}, {"rod": ((0.004, 0, 0), still), "node": ((0.164, 0, 0), still)})
>>> compare(person, robot).ok
True
>>> compare(person, EndState(set(), robot.poses)).reasons
['not joined: node.c0 + rod.a']
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Mapping

import numpy as np

__all__ = ["EndState", "Verdict", "compare", "angle_deg"]

Pose = tuple  # ((x, y, z), (qx, qy, qz, qw))


@dataclass(frozen=True)
class EndState:
    """Connector pairs joined (each an unordered pair of ``object.connector``) and part poses."""
    joined: set
    poses: Mapping[str, Pose]

    @staticmethod
    def pairs(pairs: Iterable[Iterable[str]]) -> set:
        """Unordered pairs from ``[a, b]`` lists."""
        return {frozenset(p) for p in pairs}


@dataclass(frozen=True)
class Verdict:
    """The comparison: ``ok``, the reasons it is not, and each compared part's error (m, degrees)."""
    ok: bool
    reasons: list = field(default_factory=list)
    errors: dict = field(default_factory=dict)

    def to_text(self) -> str:
        lines = ["success: the robot's assembly matches the demonstration" if self.ok
                 else "failure: " + "; ".join(self.reasons)]
        for part, (d, a) in sorted(self.errors.items()):
            lines.append(f"  {part:<12} {d * 100:6.2f} cm  {a:6.2f} deg")
        return "\n".join(lines)


def angle_deg(q1, q2) -> float:
    """The angle between two orientations (quaternions xyzw), in degrees."""
    d = abs(float(np.dot(np.asarray(q1, float), np.asarray(q2, float))))
    return math.degrees(2 * math.acos(min(1.0, d)))


def compare(person: EndState, robot: EndState, parts: Iterable[str] | None = None, *,
            position_tolerance: float = 0.01, angle_tolerance: float = 5.0) -> Verdict:
    """Compare the robot's end state with the person's.

    ``parts`` are the parts whose poses must agree (default: every part of a
    joined pair of the person's). A part the robot's state does not have
    counts as a failure.
    """
    reasons = []
    for pair in sorted(person.joined - robot.joined, key=sorted):
        reasons.append("not joined: " + " + ".join(sorted(pair)))
    for pair in sorted(robot.joined - person.joined, key=sorted):
        reasons.append("joined but not demonstrated: " + " + ".join(sorted(pair)))
    if parts is None:
        parts = sorted({c.split(".", 1)[0] for pair in person.joined for c in pair})
    parts = list(parts)
    if not parts:
        reasons.append("nothing to compare: the demonstration joined no parts")
    errors = {}
    for part in parts:
        if part not in robot.poses or part not in person.poses:
            reasons.append(f"{part}: no pose to compare")
            continue
        (p1, q1), (p2, q2) = person.poses[part], robot.poses[part]
        d = float(np.linalg.norm(np.asarray(p1, float) - np.asarray(p2, float)))
        a = angle_deg(q1, q2)
        errors[part] = (d, a)
        if d > position_tolerance or a > angle_tolerance:
            reasons.append(f"{part} is {d * 100:.1f} cm and {a:.1f} deg from where the person put it")
    return Verdict(not reasons, reasons, errors)
