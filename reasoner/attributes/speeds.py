"""Compiled hand speeds: prefix sums of hand poses and centred windows over them.

A frame's speed is measured over ``speed_window`` seconds centred on it:
the distance between the mean poses of the window's two halves over the
time between their mean times, from prefix sums of time, positions and
sign-aligned quaternions. The batch form adds a chunk's frames to its sums
with ``prefix_run`` and measures with ``window_speeds``; the streaming form
adds one frame with ``ring_push`` and measures one with ``stream_frame``;
all add frames with ``prefix_push``, one after the other, so both get the
same bits (numba, no fast-math; see :mod:`.kernels`).
"""
from __future__ import annotations

from .. import _numba_cache  # noqa: F401  (first: numba's cache folder, see there)

import math

from numba import njit

from .kernels import hand_object

__all__ = ["window_speeds", "prefix_push", "prefix_run", "ring_push", "stream_window", "stream_frame"]


@njit(cache=True, error_model="numpy")
def window_speeds(times, T0, T1, P0, P1, Q0, Q1, lo, k, hi, quarter, speed, angular, vel):
    """Smoothed linear and angular speed of each hand (see the batch form's ``HandTimeline``).

    ``T0``/``T1`` (N,), ``P0``/``P1`` (N, H, 3), ``Q0``/``Q1`` (N, H, 4): prefix
    sums before/after each frame of time, hand positions and sign-aligned
    quaternions, ``times`` (N,) the frames' times. For each output frame f,
    ``lo[f]``, ``k[f]``, ``hi[f]`` index the window's first frame, the frame
    itself and the last frame. The speed is the distance between the mean poses of the
    halves ``[lo, k]`` and ``[k, hi]`` over the time between their mean times;
    0 where the recording cuts a half to under ``quarter`` seconds.
    """
    F = k.shape[0]
    H = P0.shape[1]
    for f in range(F):
        a, m, b = lo[f], k[f], hi[f]
        n1 = float(m - a + 1)
        n2 = float(b - m + 1)
        dt = (T1[b] - T0[m]) / n2 - (T1[m] - T0[a]) / n1
        t = times[m]
        ok = dt > 0.0 and t - times[a] >= quarter and times[b] - t >= quarter
        inv = 1.0 / dt if ok else 0.0
        for h in range(H):
            dx = (P1[b, h, 0] - P0[m, h, 0]) / n2 - (P1[m, h, 0] - P0[a, h, 0]) / n1
            dy = (P1[b, h, 1] - P0[m, h, 1]) / n2 - (P1[m, h, 1] - P0[a, h, 1]) / n1
            dz = (P1[b, h, 2] - P0[m, h, 2]) / n2 - (P1[m, h, 2] - P0[a, h, 2]) / n1
            vel[f, h, 0] = dx * inv
            vel[f, h, 1] = dy * inv
            vel[f, h, 2] = dz * inv
            speed[f, h] = math.sqrt(dx * dx + dy * dy + dz * dz) * inv
            q1x = (Q1[m, h, 0] - Q0[a, h, 0]) / n1
            q1y = (Q1[m, h, 1] - Q0[a, h, 1]) / n1
            q1z = (Q1[m, h, 2] - Q0[a, h, 2]) / n1
            q1w = (Q1[m, h, 3] - Q0[a, h, 3]) / n1
            q2x = (Q1[b, h, 0] - Q0[m, h, 0]) / n2
            q2y = (Q1[b, h, 1] - Q0[m, h, 1]) / n2
            q2z = (Q1[b, h, 2] - Q0[m, h, 2]) / n2
            q2w = (Q1[b, h, 3] - Q0[m, h, 3]) / n2
            m1 = math.sqrt(q1x * q1x + q1y * q1y + q1z * q1z + q1w * q1w)
            m2 = math.sqrt(q2x * q2x + q2y * q2y + q2z * q2z + q2w * q2w)
            q1x, q1y, q1z, q1w = q1x / m1, q1y / m1, q1z / m1, q1w / m1
            q2x, q2y, q2z, q2w = q2x / m2, q2y / m2, q2z / m2, q2w / m2
            s = -1.0 if q1x * q2x + q1y * q2y + q1z * q2z + q1w * q2w < 0.0 else 1.0
            cx, cy, cz, cw = q2x * s - q1x, q2y * s - q1y, q2z * s - q1z, q2w * s - q1w
            angular[f, h] = 2.0 * math.sqrt(cx * cx + cy * cy + cz * cz + cw * cw) * inv



@njit(cache=True, error_model="numpy")
def prefix_push(i, t, hp, hq, times, T0, T1, P0, P1, Q0, Q1, carry_t, carry_p, carry_q,
                last_raw, sign, has_last):
    """Append frame ``i`` to the prefix sums (both forms: ``ring_push``, ``prefix_run``).

    Quaternions are sign-aligned with the previous frame's as recorded (q and
    -q are one rotation), then summed, one frame after the other.
    """
    H = hp.shape[0]
    times[i] = t
    T0[i] = carry_t[0]
    carry_t[0] = carry_t[0] + t
    T1[i] = carry_t[0]
    for h in range(H):
        if has_last:
            d = (last_raw[h, 0] * hq[h, 0] + last_raw[h, 1] * hq[h, 1] + last_raw[h, 2] * hq[h, 2]
                 + last_raw[h, 3] * hq[h, 3])
            if d < 0.0:
                sign[h] = -sign[h]
        for j in range(3):
            P0[i, h, j] = carry_p[h, j]
            carry_p[h, j] = carry_p[h, j] + hp[h, j]
            P1[i, h, j] = carry_p[h, j]
        for j in range(4):
            Q0[i, h, j] = carry_q[h, j]
            carry_q[h, j] = carry_q[h, j] + hq[h, j] * sign[h]
            Q1[i, h, j] = carry_q[h, j]
            last_raw[h, j] = hq[h, j]



@njit(cache=True, error_model="numpy")
def prefix_run(t, hp, hq, times, T0, T1, P0, P1, Q0, Q1, carry_t, carry_p, carry_q, last_raw, sign, has_last):
    """``prefix_push`` frame after frame (the batch form): n frames into arrays of n."""
    for k in range(t.shape[0]):
        prefix_push(k, t[k], hp[k], hq[k], times, T0, T1, P0, P1, Q0, Q1, carry_t, carry_p, carry_q,
                    last_raw, sign, has_last or k > 0)



@njit(cache=True, error_model="numpy")
def ring_push(i, t, hp, hq, R, RP, RQ, carry_t, S, has_last):
    """``prefix_push`` on the streaming form's packed ring (fewer arguments to pass per frame).

    R (3, N): times, T0, T1; RP (2, N, H, 3): P0, P1; RQ (2, N, H, 4): Q0, Q1;
    S (H, 12): carried position sums, quaternion sums, last raw quaternion, sign.
    """
    prefix_push(i, t, hp, hq, R[0], R[1], R[2], RP[0], RP[1], RQ[0], RQ[1], carry_t,
                S[:, 0:3], S[:, 3:7], S[:, 7:11], S[:, 11], has_last)



@njit(cache=True, error_model="numpy")
def stream_window(R, RP, RQ, n, lo, hi, m, half_w, SA, vel, idx):
    """One frame's speeds over a window of ``half_w`` either side, in the streaming form's ring.

    ``lo``/``hi`` are the previous frame's window bounds (they only move
    forward); returns the new ones. Speed and angular speed go to SA (2, 1, H),
    the velocity to vel (1, H, 3); idx (3,) is scratch. The batch form's
    ``window_speeds`` does the arithmetic.
    """
    times = R[0]
    t = times[m]
    while times[lo] < t - half_w:
        lo += 1
    if hi < m:
        hi = m
    while hi + 1 < n and times[hi + 1] <= t + half_w:
        hi += 1
    idx[0], idx[1], idx[2] = lo, m, hi
    window_speeds(times, R[1], R[2], RP[0], RP[1], RQ[0], RQ[1], idx[0:1], idx[1:2], idx[2:3],
                  half_w * 0.5, SA[0], SA[1], vel)
    return lo, hi


@njit(cache=True, error_model="numpy")
def stream_frame(R, RP, RQ, n, lo, hi, m, half_w, hand_pos, obj_pos, axes, half, SA, vel, DA, idx):
    """One frame of the streaming form: find its window, then speeds and hand-object geometry.

    The ring as in ``ring_push``; ``lo``/``hi`` are the previous window's
    bounds (they only move forward); returns the new ones. Speed and angular
    speed go to SA (2, 1, H), distance, approach and heading to DA (3, 1, H, O); idx (3,)
    is scratch. Calls the same kernels as the batch form.
    """
    lo, hi = stream_window(R, RP, RQ, n, lo, hi, m, half_w, SA, vel, idx)
    hand_object(hand_pos, vel, obj_pos, axes, half, DA[0], DA[1], DA[2])
    return lo, hi
