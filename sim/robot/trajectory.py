"""Joint trajectories within the UR5's velocity and acceleration limits. Pure.

Two kinds, both sampled at the physics step ``dt``:

- ``joint_trajectory(q0, q1, dt)``: every joint follows the quintic
  (minimum-jerk) time scaling ``s(u) = 10u^3 - 15u^4 + 6u^5`` over one common
  duration, the shortest that keeps every joint within ``qd_max`` (peak
  ``15/8 |dq| / T``) and ``qdd_max`` (peak ``10 / sqrt(3) |dq| / T^2``).
- ``line_path(T0, T1, q0, tcp)`` then ``path_trajectory(path, dt)``: a straight
  line of the TCP (position linear, orientation slerp) as a dense sequence of
  IK solutions, each the nearest to the one before; a joint jump between two
  neighbours fails the line (``PathError``), never a silent flip. The path is
  timed with one quintic scaling of its arc parameter, bounded by the joint
  limits and a tool speed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .ik import pose_error, solve_ik, unreachable_reason
from .ur5 import QD_MAX, QDD_MAX, matrix_pose, pose_matrix
from ...reasoner.errors import VrdemoError

__all__ = ["Trajectory", "PathError", "joint_trajectory", "line_path", "path_trajectory",
           "interpolate_pose", "PEAK_V", "PEAK_A"]

PEAK_V = 15.0 / 8.0              # max of ds/du for the quintic
PEAK_A = 10.0 / math.sqrt(3.0)   # max of |d2s/du2|


class PathError(VrdemoError, ValueError):
    """A Cartesian path that the arm cannot follow (unreachable point or joint jump)."""


@dataclass(frozen=True)
class Trajectory:
    """Joint positions ``q`` (n, 6) at times ``t`` (n,), ``t[0] = 0``, one physics step apart."""
    t: np.ndarray
    q: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def velocities(self) -> np.ndarray:
        """Finite-difference joint velocities (n - 1, 6)."""
        return np.diff(self.q, axis=0) / np.diff(self.t)[:, None]


def _quintic(u):
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)


def _steps(duration: float, dt: float) -> np.ndarray:
    n = max(1, int(math.ceil(duration / dt - 1e-9)))
    return np.arange(n + 1) * dt


def joint_trajectory(q0, q1, dt: float, qd_max=QD_MAX, qdd_max=QDD_MAX,
                     min_duration: float = 0.0) -> Trajectory:
    """Synchronised quintic motion from ``q0`` to ``q1`` sampled every ``dt``.

    >>> import numpy as np
    >>> tr = joint_trajectory(np.zeros(6), np.full(6, 1.0), 1 / 240)
    >>> bool(np.all(np.abs(tr.velocities()) <= np.radians(180)))
    True
    """
    q0, q1 = np.asarray(q0, float).reshape(6), np.asarray(q1, float).reshape(6)
    dq = np.abs(q1 - q0)
    T = max(min_duration, float(np.max(PEAK_V * dq / qd_max)),
            float(np.max(np.sqrt(PEAK_A * dq / qdd_max))))
    T = max(1, math.ceil(T / dt - 1e-9)) * dt     # a whole number of steps, at least one
    t = _steps(T, dt)
    s = _quintic(t / T)
    return Trajectory(t, q0 + (q1 - q0) * s[:, None])


def interpolate_pose(T0, T1, u: float) -> np.ndarray:
    """The pose a fraction ``u`` along the straight line from ``T0`` to ``T1`` (slerp)."""
    p0, q0 = matrix_pose(T0)
    p1, q1 = matrix_pose(T1)
    if float(q0 @ q1) < 0:
        q1 = -q1
    d = min(1.0, float(q0 @ q1))
    th = math.acos(d)
    if th < 1e-9:
        q = q0
    else:
        q = (math.sin((1 - u) * th) * q0 + math.sin(u * th) * q1) / math.sin(th)
    return pose_matrix(p0 + (p1 - p0) * u, q)


def line_path(T0, T1, q0, tcp=None, step: float = 0.005, step_rot: float = math.radians(2.0),
              max_jump: float = 0.25, **ik_kw) -> np.ndarray:
    """IK solutions (n, 6) along the straight TCP line ``T0`` -> ``T1`` (DH base frame).

    Waypoints are at most ``step`` metres and ``step_rot`` radians apart; each
    is solved nearest its predecessor (the first nearest ``q0``). Raises
    ``PathError`` when a waypoint is unreachable or a joint moves more than
    ``max_jump`` radians between neighbours (a flip through a singularity).
    """
    dp, dr = pose_error(T0, T1)
    n = max(1, int(math.ceil(max(dp / step, dr / step_rot))))
    qs = []
    q_prev = np.asarray(q0, float)
    for k in range(n + 1):
        Tk = interpolate_pose(T0, T1, k / n)
        q = solve_ik(Tk, q_prev, tcp, **ik_kw)
        if q is None:
            raise PathError(f"line point {k}/{n} unreachable: {unreachable_reason(Tk, tcp)}")
        if k and float(np.max(np.abs(q - q_prev))) > max_jump:
            j = int(np.argmax(np.abs(q - q_prev)))
            raise PathError(f"line point {k}/{n}: joint {j + 1} jumps "
                            f"{math.degrees(abs(q[j] - q_prev[j])):.1f} deg (singularity on the line)")
        qs.append(q)
        q_prev = q
    return np.asarray(qs)


def path_trajectory(path, dt: float, qd_max=QD_MAX, qdd_max=QDD_MAX, length: float = 0.0,
                    tool_speed: float = 0.5, min_duration: float = 0.0) -> Trajectory:
    """Time a joint path (n, 6) with one quintic scaling of its arc parameter.

    The path is piecewise linear in the parameter ``s`` (waypoints equally
    spaced); the duration keeps ``|dq/ds| * ds/dt`` within ``qd_max`` on every
    segment, ``|dq/ds| * d2s/dt2`` within ``qdd_max``, and a tool moving
    ``length`` metres within ``tool_speed``.
    """
    path = np.asarray(path, float)
    m = len(path) - 1
    if m < 1:
        return Trajectory(np.zeros(1), path[:1].copy())
    slope = np.max(np.abs(np.diff(path, axis=0)), axis=0) * m          # max |dq/ds| per joint
    T = max(min_duration, float(np.max(PEAK_V * slope / qd_max)),
            float(np.max(np.sqrt(PEAK_A * slope / qdd_max))), PEAK_V * length / tool_speed)
    T = max(1, math.ceil(T / dt - 1e-9)) * dt     # a whole number of steps, at least one
    t = _steps(T, dt)
    x = _quintic(t / T) * m
    i = np.minimum(np.floor(x).astype(int), m - 1)
    f = (x - i)[:, None]
    return Trajectory(t, path[i] * (1 - f) + path[i + 1] * f)
