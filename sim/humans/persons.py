"""The eight simulated people and the noise of their tracked hands."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Person", "PERSONS", "get_person", "tracking_noise"]


@dataclass(frozen=True)
class Person:
    """How one simulated person moves (the script is the same for everyone)."""
    id: int
    speed: float          # >1: faster than the reference person
    handedness: str       # "right" or "left": the dominant hand brings and revolves parts
    tremor: float         # m, amplitude of physiological tremor (8-11 Hz)
    hesitation: float     # probability of a stop mid-reach
    regrasp: float        # probability of opening, adjusting and closing again after a grasp
    grip_delay: float     # s, mean delay of the grip button after the hand arrives
    jitter: float         # m, standard deviation of the tracking noise per frame


PERSONS: tuple[Person, ...] = (
    Person(1, 1.00, "right", 0.0003, 0.15, 0.10, 0.06, 0.0006),
    Person(2, 1.25, "right", 0.0002, 0.05, 0.05, 0.03, 0.0004),
    Person(3, 0.80, "left", 0.0005, 0.30, 0.20, 0.10, 0.0008),
    Person(4, 1.10, "right", 0.0004, 0.10, 0.30, 0.05, 0.0010),
    Person(5, 0.70, "right", 0.0006, 0.40, 0.15, 0.12, 0.0007),
    Person(6, 1.35, "left", 0.0002, 0.08, 0.05, 0.02, 0.0005),
    Person(7, 0.90, "right", 0.0008, 0.20, 0.30, 0.08, 0.0012),
    Person(8, 1.05, "left", 0.0003, 0.12, 0.10, 0.04, 0.0015),
)


def get_person(n: int | Person) -> Person:
    """Person 1..8."""
    if isinstance(n, Person):
        return n
    if not 1 <= int(n) <= len(PERSONS):
        raise ValueError(f"person must be 1..{len(PERSONS)}, got {n}")
    return PERSONS[int(n) - 1]


def tracking_noise(person: Person, t: np.ndarray, rng: np.random.Generator, style=None):
    """Tremor and tracking noise of both hands at times ``t``: positions (n, 2, 3) to add,
    rotations (n, 2, 4) to apply on the left.

    The tremor is the person's, at 8 to 11 Hz, unless ``style`` (:class:`~.styles.Style`)
    scales it and draws its frequencies from another range.
    """
    n = len(t)
    scale, (f_lo, f_hi) = (1.0, (8.0, 11.0)) if style is None else (style.tremor_scale, style.tremor_hz)
    pos = np.zeros((n, 2, 3))
    rot = np.zeros((n, 2, 3))
    for h in range(2):
        for _ in range(2):
            f = rng.uniform(f_lo, f_hi)
            ph = rng.uniform(0, 2 * math.pi)
            d = rng.normal(0, 1, 3)
            d /= np.linalg.norm(d)
            pos[:, h] += scale * person.tremor * np.sin(2 * math.pi * f * t + ph)[:, None] * d
            rot[:, h] += scale * 0.002 * np.sin(2 * math.pi * f * t + ph)[:, None] * d[::-1]
        pos[:, h] += np.clip(rng.normal(0, person.jitter, (n, 3)), -3 * person.jitter, 3 * person.jitter)
        rot[:, h] += np.clip(rng.normal(0, 0.003, (n, 3)), -0.009, 0.009)
    ang = np.sqrt(np.sum(rot * rot, axis=-1))
    s = np.where(ang > 1e-12, np.sin(ang / 2) / np.maximum(ang, 1e-12), 0.5)
    q = np.concatenate([rot * s[..., None], np.cos(ang / 2)[..., None]], axis=-1)
    return pos, q
