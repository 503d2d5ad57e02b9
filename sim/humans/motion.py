"""A hand's timeline: segments of minimum-jerk motion, sampled at frame times."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..poses import minjerk, slerp

__all__ = ["Segment", "lerp_motion", "chain_motion", "blend_motion", "blend_duration", "sample_segments", "labels_at",
           "frame_times"]


@dataclass
class Segment:
    """One stretch of a hand's timeline, ``[t0, t1)``, with the activity the script means.

    ``fn`` maps progress to poses: shaped progress ``u`` (the time fraction
    through ``shape``, a position profile: minimum jerk unless the person's
    style draws another, :mod:`.styles`), or the time fraction itself when
    ``shaped`` is False (a motion that shapes its own profile,
    :func:`blend_motion`).
    """
    t0: float
    t1: float
    label: str
    fn: Callable      # (n,) -> (pos (n,3), quat (n,4))
    shaped: bool = True
    shape: Callable = minjerk

    def at(self, tau):
        """Poses at time fractions ``tau`` (n,) of the segment."""
        tau = np.asarray(tau, float)
        return self.fn(self.shape(tau) if self.shaped else np.clip(tau, 0.0, 1.0))


def lerp_motion(p0, q0, p1, q1) -> Callable:
    """The straight path from pose 0 to pose 1 (slerp for the rotation), as a ``Segment.fn``."""
    p0, q0, p1, q1 = (np.asarray(a, float) for a in (p0, q0, p1, q1))

    def fn(u):
        """Poses at min-jerk shaped progress ``u`` (n,)."""
        return p0 + (p1 - p0) * u[:, None], slerp(q0, q1, u)
    return fn


def chain_motion(pieces) -> tuple[Callable, list[float]]:
    """Paths one after the other as one movement: a ``Segment.fn`` and where each piece ends.

    ``pieces`` are ``(fn, weight)``: each ``fn`` a path of its own progress
    (0 to 1), each taking ``weight`` of the whole progress. The movement's one
    profile runs over all of them, so the hand does not stop between pieces.
    Returns the fn and the progress (0 to 1) at the end of each piece.
    """
    total = float(sum(w for _, w in pieces))
    ends = list(np.cumsum([w / total for _, w in pieces]))
    ends[-1] = 1.0
    starts = [0.0] + ends[:-1]

    def fn(u):
        """Poses at shaped progress ``u`` (n,) of the whole chain."""
        u = np.clip(np.asarray(u, float), 0.0, 1.0)
        k = np.minimum(np.searchsorted(ends, u, side="left"), len(pieces) - 1)
        pos, quat = np.zeros((len(u), 3)), np.zeros((len(u), 4))
        for i in np.unique(k):
            sel = k == i
            local = (u[sel] - starts[i]) / max(ends[i] - starts[i], 1e-12)
            pos[sel], quat[sel] = pieces[i][0](local)
        return pos, quat
    return fn, ends


def blend_motion(p0, q0, pv, p1, q1, d1: float, t2: float, d2: float, shape: Callable = minjerk) -> Callable:
    """Two minimum-jerk movements, 0 -> ``pv`` (``d1`` s) and ``pv`` -> 1 (``d2`` s, from ``t2`` s
    on), added up, as a ``Segment.fn`` of the time fraction (``shaped`` False) over
    :func:`blend_duration` seconds (both movements have ended by then).

    A person who lifts a part and carries it away does not stop at the top of
    the lift: the second movement begins while the first is still under way
    (with ``t2 < d1``), and the path cuts the corner at ``pv``. Superposed
    minimum-jerk submovements are the usual model of such blended reaches
    (Flash and Henis, J. Cogn. Neurosci. 3(3), 1991). The rotation is the
    second movement's. ``shape`` is both movements' position profile.
    """
    p0, q0, pv, p1, q1 = (np.asarray(a, float) for a in (p0, q0, pv, p1, q1))
    total = blend_duration(d1, t2, d2)

    def fn(tau):
        """Poses at time fractions ``tau`` (n,) of the blend."""
        t = np.asarray(tau, float) * total
        s1 = shape(t / d1)
        s2 = shape((t - t2) / d2)
        return p0 + (pv - p0) * s1[:, None] + (p1 - pv) * s2[:, None], slerp(q0, q1, s2)
    return fn


def blend_duration(d1: float, t2: float, d2: float) -> float:
    """Seconds of :func:`blend_motion`: until the later of its two movements ends."""
    return max(d1, t2 + d2)


def _index(segs, ts) -> np.ndarray:
    starts = np.array([s.t0 for s in segs])
    return np.clip(np.searchsorted(starts, ts, side="right") - 1, 0, len(segs) - 1)


def sample_segments(segs, ts):
    """Hand positions (n, 3) and rotations (n, 4) of a timeline at times ``ts``."""
    ts = np.asarray(ts, float)
    pos = np.zeros((len(ts), 3))
    quat = np.zeros((len(ts), 4))
    quat[:, 3] = 1
    idx = _index(segs, ts)
    for i in np.unique(idx):
        s = segs[i]
        sel = idx == i
        p, q = s.at((ts[sel] - s.t0) / max(s.t1 - s.t0, 1e-9))
        pos[sel], quat[sel] = p, q
    return pos, quat


def labels_at(segs, ts) -> list:
    """The label of the segment each time of ``ts`` falls in."""
    return [segs[i].label for i in _index(segs, ts)]


def frame_times(duration: float, rate_hz: float, rng: np.random.Generator) -> np.ndarray:
    """Uneven frame times: nominal rate with jitter and an occasional dropped frame."""
    dt0 = 1.0 / rate_hz
    n = int(duration * rate_hz * 1.1) + 10
    dt = dt0 * np.clip(1.0 + rng.normal(0, 0.06, n), 0.5, 1.6)
    dt = dt + dt0 * (rng.random(n) < 0.004)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    return t[t <= duration]
