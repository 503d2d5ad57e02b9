"""The batch form of the attribute stage: whole chunks of a recording, one kernel call per stage.

``vrdemo reason`` uses it. Each chunk is handed out once the frames after
it have completed its speed windows; the kernels run each rule's one-frame
step frame after frame over the chunk (:mod:`.kernels`), and the two-hand
attributes are the streaming form's :meth:`~.pairs.PairStage.fill` run over
the chunk's frames grouped by the pair held (sub-assemblies change only at
snap events and releases, :mod:`.joins`, so the chunk is walked in the runs
between them).
"""
from __future__ import annotations

from collections import deque

import numpy as np

from ..records import Attributes, Chunk, Header
from . import kernels, speeds
from .engine import AttributeEngine
from .frames import empty_attributes
from .joins import releases

__all__ = ["compute_attributes", "HandTimeline", "batch_chunk"]


class HandTimeline:
    """Prefix sums of recent hand poses, for centred speed windows across chunks.

    Sums run from the first frame of the recording, one frame after the
    other, in ``speeds.prefix_push``: the streaming form adds its frames with
    the same kernel, so both get the same bits. Quaternions are sign-aligned
    with the previous frame first (q and -q are one rotation).
    """

    def __init__(self, H):
        self.t = np.zeros(0)
        self.T = (np.zeros(0), np.zeros(0))
        self.P = (np.zeros((0, H, 3)), np.zeros((0, H, 3)))
        self.Q = (np.zeros((0, H, 4)), np.zeros((0, H, 4)))
        # carried from one chunk to the next (updated in place by the kernel)
        self.carry_t = np.zeros(1)
        self.carry_p = np.zeros((H, 3))
        self.carry_q = np.zeros((H, 4))
        self.last_raw = np.zeros((H, 4))      # quaternion of the last frame, as recorded
        self.sign = np.ones(H)
        self.has_last = False

    def extend(self, t, p, q):
        """Add a chunk's frames: times (n,), hand positions (n, H, 3) and quaternions (n, H, 4)."""
        n, H = len(t), p.shape[1]
        times, T0, T1 = np.empty(n), np.empty(n), np.empty(n)
        P0, P1 = np.empty((n, H, 3)), np.empty((n, H, 3))
        Q0, Q1 = np.empty((n, H, 4)), np.empty((n, H, 4))
        speeds.prefix_run(np.ascontiguousarray(t, np.float64), np.ascontiguousarray(p, np.float64),
                           np.ascontiguousarray(q, np.float64), times, T0, T1, P0, P1, Q0, Q1,
                           self.carry_t, self.carry_p, self.carry_q, self.last_raw, self.sign, self.has_last)
        self.has_last = True
        self.t = np.concatenate([self.t, times])
        self.T = (np.concatenate([self.T[0], T0]), np.concatenate([self.T[1], T1]))
        self.P = (np.concatenate([self.P[0], P0]), np.concatenate([self.P[1], P1]))
        self.Q = (np.concatenate([self.Q[0], Q0]), np.concatenate([self.Q[1], Q1]))

    def trim_before(self, t_min):
        """Forget the frames before time ``t_min`` (no window needs them any more)."""
        cut = int(np.searchsorted(self.t, t_min, "left"))
        if cut > 0:
            self.t = self.t[cut:]
            self.T = tuple(a[cut:] for a in self.T)
            self.P = tuple(a[cut:] for a in self.P)
            self.Q = tuple(a[cut:] for a in self.Q)


def compute_attributes(header: Header, chunks, thresholds,
                       engine: AttributeEngine | None = None):
    """Attributes of every frame of ``chunks`` (an iterable of :class:`Chunk`).

    Yields one :class:`Attributes` per input chunk, each once the following
    frames have completed its speed windows. Pass ``engine`` to read the snaps
    (``engine.snaps``, given or derived) afterwards.
    """
    engine = engine or AttributeEngine(header, thresholds)
    half_w = engine.th.speed_window / 2.0
    tl = HandTimeline(len(header.hands))
    pending: deque[Chunk] = deque()
    for chunk in chunks:
        if len(chunk) == 0:
            continue
        tl.extend(chunk.t, chunk.hand_pos, chunk.hand_quat)
        pending.append(chunk)
        while pending and tl.t[-1] > pending[0].t[-1] + half_w:
            c = pending.popleft()
            yield batch_chunk(engine, tl, c, half_w)
            tl.trim_before((pending[0].t[0] if pending else c.t[-1]) - half_w)
    while pending:
        yield batch_chunk(engine, tl, pending.popleft(), half_w)


def batch_chunk(engine: AttributeEngine, tl: HandTimeline, c: Chunk, half_w: float) -> Attributes:
    """The attributes of chunk ``c``, whose speed windows ``tl`` holds (up to ``half_w`` past it)."""
    n, H, th = len(c), engine.H, engine.th
    t = c.t
    lo = np.searchsorted(tl.t, t - half_w, "left")
    k = np.searchsorted(tl.t, t, "left")
    hi = np.searchsorted(tl.t, t + half_w, "right") - 1
    speed, angular, vel = np.empty((n, H)), np.empty((n, H)), np.empty((n, H, 3))
    speeds.window_speeds(tl.t, tl.T[0], tl.T[1], tl.P[0], tl.P[1], tl.Q[0], tl.Q[1], lo, k, hi,
                          half_w * 0.5, speed, angular, vel)
    # the same speeds over the short onset window, which place a movement's edges
    half_e = 0.5 * th.onset_window
    lo_e = np.searchsorted(tl.t, t - half_e, "left")
    hi_e = np.searchsorted(tl.t, t + half_e, "right") - 1
    edge, edge_ang, edge_vel = np.empty((n, H)), np.empty((n, H)), np.empty((n, H, 3))
    speeds.window_speeds(tl.t, tl.T[0], tl.T[1], tl.P[0], tl.P[1], tl.Q[0], tl.Q[1], lo_e, k, hi_e,
                          half_e * 0.5, edge, edge_ang, edge_vel)
    A = np.empty((n, c.obj_quat.shape[1], 3, 3))     # object axes; still objects reuse them
    kernels.object_axes_rows(np.ascontiguousarray(c.obj_quat), A)
    O = len(engine.geo.half)
    dist, approach, heads = np.empty((n, H, O)), np.empty((n, H, O)), np.empty((n, H, O))
    kernels.hand_object(c.hand_pos, vel, c.obj_pos, A, engine.geo.half, dist, approach, heads)
    out = empty_attributes(n, H)
    out.line[:] = c.line
    out.t[:] = t
    out.speed[:] = speed
    out.angular[:] = angular
    out.edge_speed[:] = edge
    out.edge_angular[:] = edge_ang
    out.closed[:] = c.grip.astype(bool)
    # ObjectInHand: given by the recording, or derived from the grip where a frame has no held
    given = np.array([h is not None for h in c.held], np.bool_)
    if given.all():
        held_in = np.asarray(c.held, np.int64).reshape(n, H)
    else:
        held_in = np.array([h if h is not None else (-1,) * H for h in c.held], np.int64).reshape(n, H)
    held = np.empty((n, H), np.int64)
    kernels.held_run(c.grip.astype(np.int64), held_in, given, dist, engine.derived_held,
                     engine.prev_grip, th.grasp_radius, held)
    out.in_hand[:] = held
    out.held_given[:] = given
    kernels.moving_run(speed, angular, engine.moving, th.speed_on, th.speed_off, th.angular_on,
                       th.angular_off, out.moving)
    acted_out = np.empty((n, H), np.int64)
    kernels.acted_on_run(dist, approach, heads, held, engine.acted, th.acted_on_radius,
                         th.approach_speed, th.approach_heading, th.acted_on_hold, th.recede_speed,
                         acted_out)
    out.acted_on[:] = acted_out
    out.both_moving[:] = out.moving.any(axis=1)
    # releases (:func:`.joins.releases`) happen where a grip opens; the first frame's "before"
    # is the previous chunk's last
    grip = c.grip.astype(np.int64)
    prev_grip = np.concatenate([np.array(engine.before[0], np.int64).reshape(1, H), grip[:-1]])
    prev_held = np.concatenate([np.array(engine.before[1], np.int64).reshape(1, H), held[:-1]])
    released = {k: rel for k in np.flatnonzero((prev_grip > grip).any(axis=1)).tolist()
                if (rel := releases(prev_grip[k].tolist(), prev_held[k].tolist(), grip[k].tolist()))}
    # two hands: sub-assemblies change only at snap events and releases, so walk runs between them
    keys, rows = [], []
    change = sorted(set(released) | {k for k in range(n) if c.events[k]})
    bounds = [0] + [k + 1 for k in change] + [n]
    held_l = held.tolist()
    for s, e in zip(bounds[:-1], bounds[1:]):
        if s > 0:
            _frame_done(engine, c, s - 1, released.get(s - 1, []))
        if H == 2 and e > s:
            both = (held[s:e, 0] >= 0) & (held[s:e, 1] >= 0)
            for k in (np.flatnonzero(both) + s).tolist():
                key = engine.pairs.key(held_l[k])
                if key is not None:
                    keys.append(key)
                    rows.append(k)
    if rows:
        engine.pairs.fill_rows(out, rows, keys, engine.frame_index, c.obj_pos, A, vel, c.contacts, c.connectable)
    engine.before = (tuple(c.grip[-1].tolist()), tuple(held_l[-1]), c.obj_pos[-1].copy(),
                     c.obj_quat[-1].copy(), c.connectable[-1])
    engine.frame_index += n
    return out


def _frame_done(engine: AttributeEngine, c: Chunk, k: int, rel):
    """:meth:`.engine.AttributeEngine.frame_done` for frame ``k`` of chunk ``c``, which releases ``rel``."""
    if k > 0:
        pos, quat, conn = c.obj_pos[k - 1], c.obj_quat[k - 1], c.connectable[k - 1]
    else:
        pos, quat, conn = engine.before[2:]
    engine.frame_done(c.t[k], engine.frame_index + k, c.events[k], rel, pos, quat, conn)
