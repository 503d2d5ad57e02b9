"""The streaming form of the attribute stage: one frame in, the frames it completed out.

A frame's attributes are known once a frame more than ``speed_window / 2``
seconds later has arrived. The prefix sums of hand poses live in a ring;
each frame's geometry and state are one call each of the kernels the batch
form runs over chunks (:mod:`.speeds`, :mod:`.kernels`), and its two-hand attributes are
:meth:`~.pairs.PairStage.fill` on one frame, so both forms give the same bits.
"""
from __future__ import annotations

from collections import deque

import numpy as np

from ..records import Header
from ..rule_defs import HandThresholds
from . import kernels, speeds
from .engine import AttributeEngine
from .frames import FrameAttributes, FrameInput
from .joins import releases
from .pairs import PairFrames

__all__ = ["StreamingAttributes"]


class StreamingAttributes:
    """One frame in, the attributes of the frames that became complete out.

    A frame's attributes are known once a frame more than ``speed_window / 2``
    seconds later has arrived (or at :meth:`flush`), and are identical to
    what :func:`compute_attributes` gives for the same recording (each a
    :class:`FrameAttributes`; :func:`stack_frames` turns a list of them into
    :class:`~.records.Attributes`).
    """

    _CAP = 1024

    def __init__(self, header: Header, thresholds):
        _warm_up()                     # no compilation pause on the first live frame
        self.engine = AttributeEngine(header, thresholds)
        self.half_w = self.engine.th.speed_window / 2.0
        self.half_e = self.engine.th.onset_window / 2.0     # the short window of a movement's edges
        H, O = len(header.hands), len(header.objects)
        self._alloc_ring(self._CAP, H)
        self._n = 0                     # frames held in the ring arrays
        self._lo = 0                    # ring index of the current window's first frame
        self._hi = 0
        self._lo_e = 0                  # ... and of the short window's
        self._hi_e = 0
        self._carry_t = np.zeros(1)
        # per hand: carried position sums (0:3), quaternion sums (3:7), last raw quaternion (7:11), sign (11)
        self._carry = np.zeros((H, 12))
        self._carry[:, 11] = 1.0
        self._has_last = False
        self.pending: deque = deque()   # (frame, ring index) not yet emitted
        self._pose_key = None
        self._pose_raw = None
        self._axes = None
        self._SA, self._vel = np.empty((2, 1, H)), np.empty((1, H, 3))      # speed, angular speed
        self._SA0 = self._SA[:, 0]          # the frame's speed and angular speed, (2, H): a view made once
        self._SE, self._vel_e = np.empty((2, 1, H)), np.empty((1, H, 3))    # the same over the short window
        self._SE0 = self._SE[:, 0]
        self._DA = np.empty((3, 1, H, O))                                    # distance, approach, heading
        self._idx = np.empty(3, np.int64)
        # per-frame state, updated in place by kernels.frame_state
        self._HA = np.full((2, H), -1, np.int64)   # ObjectInHand, ObjectActedOn (the latter carried)
        self._held, self._acted = self._HA[0], self._HA[1]
        self._moving = np.zeros(H, np.bool_)
        self._held_in = np.full(H, -1, np.int64)
        self._grip = np.zeros(H, np.int64)         # holds the grip of engine.before (no grip yet: open)
        self._closed = (False,) * H                # HandState of that grip
        self._given = None                         # the held last copied into _held_in (None: not yet)
        th = self.engine.th
        self._th = th.hand()                        # the per-hand kernels' thresholds, by name
        self._pf = PairFrames.empty(1)

    def _pair(self, fa, key, f, A):
        """Two-hand attributes of one frame: :meth:`.pairs.PairStage.fill` on it."""
        r = self._pf
        self.engine.pairs.fill(key, (self.engine.frame_index,), f.obj_pos[None], A, self._vel, [f.contacts],
                               [f.connectable], r)
        fa.both_valid, fa.distance = True, float(r.distance[0])
        fa.close, fa.collide, fa.connect = bool(r.close[0]), bool(r.collide[0]), bool(r.connect[0])
        fa.collide_given, fa.connect_given = bool(r.collide_given[0]), bool(r.connect_given[0])

    def _alloc_ring(self, cap, H):
        # the ring of prefix sums, packed so that a frame's kernels take few arguments:
        # R = times, T0, T1 (3, cap); RP = P0, P1 (2, cap, H, 3); RQ = Q0, Q1 (2, cap, H, 4)
        self._R = np.empty((3, cap))
        self._RP = np.empty((2, cap, H, 3))
        self._RQ = np.empty((2, cap, H, 4))

    def _make_room(self):
        """Drop frames no window needs any more; grow when the window itself fills the ring."""
        keep = min([self._lo] + [i for _, i in self.pending])
        n = self._n
        arrays = [self._R, self._RP, self._RQ]
        if keep == 0:
            self._alloc_ring(2 * self._R.shape[1], self._RP.shape[2])
            for new, o in zip([self._R, self._RP, self._RQ], arrays):
                new[:, :n] = o[:, :n]
            return
        for arr in arrays:
            arr[:, :n - keep] = arr[:, keep:n]
        self._n -= keep
        self._lo -= keep
        self._hi -= keep
        self._lo_e -= keep
        self._hi_e -= keep
        self.pending = deque((f, i - keep) for f, i in self.pending)

    def push(self, frame: FrameInput) -> list[FrameAttributes]:
        """Add one frame; returns the attributes of the frames whose windows it completed (oldest first)."""
        if self._n == self._R.shape[1]:
            self._make_room()
        i = self._n
        speeds.ring_push(i, frame.t, frame.hand_pos, frame.hand_quat, self._R, self._RP, self._RQ,
                          self._carry_t, self._carry, self._has_last)
        self._has_last = True
        self._n += 1
        self.pending.append((frame, i))
        out = []
        while self.pending and frame.t > self.pending[0][0].t + self.half_w:
            out.append(self._emit(*self.pending.popleft()))
        return out

    def flush(self) -> list[FrameAttributes]:
        """The attributes of the frames still waiting (at the end of the recording)."""
        out = []
        while self.pending:
            out.append(self._emit(*self.pending.popleft()))
        return out

    def _emit(self, f: FrameInput, m: int) -> FrameAttributes:
        e = self.engine
        t = f.t
        q = f.obj_quat
        if q is not self._pose_key:
            raw = q.tobytes()              # unchanged poses (most frames): reuse the axes
            if raw != self._pose_raw:
                self._axes = kernels.object_axes(q)[None]
                self._pose_raw = raw
            self._pose_key = q
        A = self._axes
        self._lo, self._hi = speeds.stream_frame(
            self._R, self._RP, self._RQ, self._n, self._lo, self._hi, m, self.half_w,
            f.hand_pos[None], f.obj_pos[None], A, e.geo.half, self._SA, self._vel, self._DA, self._idx)
        speed, angular = self._SA0.tolist()
        self._lo_e, self._hi_e = speeds.stream_window(
            self._R, self._RP, self._RQ, self._n, self._lo_e, self._hi_e, m, self.half_e, self._SE, self._vel_e,
            self._idx)
        edge_speed, edge_angular = self._SE0.tolist()
        # Grips and given holds change at a grasp or a release only: most frames copy
        # neither into the kernels' arrays, and keep the frame before's HandState tuple.
        given = f.held is not None
        if given and f.held != self._given:
            self._held_in[:] = f.held
            self._given = f.held
        pg, ph, bpos, bquat, bconn = e.before
        regrip = pg != f.grip
        if regrip:
            self._grip[:] = f.grip
            self._closed = tuple(map(bool, f.grip))
        kernels.frame_state(self._grip, self._held_in, given, self._DA, self._SA, e.derived_held,
                            e.prev_grip, self._held, self._acted, self._moving, self._th)
        held, acted = self._HA.tolist()
        moving = tuple(self._moving.tolist())
        fa = FrameAttributes(f.line, t, moving, tuple(held), tuple(acted), self._closed,
                             tuple(speed), tuple(angular), False, any(moving), held_given=given,
                             edge_speed=tuple(edge_speed), edge_angular=tuple(edge_angular))
        pk = e.pairs.key(held)
        if pk is not None:
            self._pair(fa, pk, f, A)
        released = releases(pg, ph, f.grip) if regrip else ()
        if released or f.events:
            e.frame_done(t, e.frame_index, f.events, released, bpos, bquat, bconn)
        # the frame's own arrays, as the pending frames keep theirs (a caller hands in new ones)
        e.before = (f.grip, held, f.obj_pos, q, f.connectable)
        e.frame_index += 1
        return fa


_WARM = False


def _warm_up():
    """Compile (or load from the cache) every kernel the streaming form calls, not on a live frame.

    The kernels those call (``window_speeds``, ``held_step`` ...) are compiled
    with them; the batch form's kernels are compiled on its first chunk.
    """
    from .kernels import (assemblies_touch_run, frame_state, nearest_connectable, object_axes, pair_distance,
                          pair_geometry)
    from .speeds import ring_push, stream_frame, stream_window
    global _WARM
    if _WARM:
        return
    H, O = 1, 1
    q = np.array([[0.0, 0.0, 0.0, 1.0]])
    axes = object_axes(q)[None]
    z3 = np.zeros((1, H, 3))
    R, RP, RQ = np.zeros((3, 2)), np.zeros((2, 2, H, 3)), np.zeros((2, 2, H, 4))
    RQ[:, :, :, 3] = 1.0
    ring_push(0, 0.0, np.zeros((H, 3)), q.copy(), R, RP, RQ, np.zeros(1), np.ones((H, 12)), False)
    mi = np.full(H, -1, np.int64)
    frame_state(np.zeros(H, np.int64), mi.copy(), False, np.zeros((3, 1, H, O)), np.zeros((2, 1, H)),
                mi.copy(), np.zeros(H, np.int64), mi.copy(), mi.copy(), np.zeros(H, np.bool_),
                HandThresholds(*([0.0] * len(HandThresholds._fields))))
    pair_geometry(np.zeros((1, 2, 3)), object_axes(np.repeat(q, 2, 0))[None],
                  np.array([0, 1], np.int64), np.zeros((2, 3, 3)), np.array([0, 1], np.int64),
                  0.1, 0.1, 0.2, 0.2, 1.0, np.empty(1), np.empty((1, 3)), np.empty(1), np.empty(1, np.bool_),
                  np.empty(1, np.bool_))
    pair_distance(np.zeros((1, 2, 3)), 0, 1, np.empty(1), np.empty(1, np.bool_))
    nearest_connectable(np.zeros((2, 3)), object_axes(np.repeat(q, 2, 0)), np.array([0, 1], np.int64),
                        np.zeros((2, 3, 3)), np.array([True, False]), 0.1, 0.1, np.empty(2, np.int64))
    assemblies_touch_run(np.zeros((1, 2, 3)), object_axes(np.repeat(q, 2, 0))[None],
                         np.array([0], np.int64), np.array([1], np.int64), np.zeros((2, 3)), 0.0,
                         np.empty(1, np.bool_))
    stream_frame(R, RP, RQ, 1, 0, 0, 0, 0.1, z3, np.zeros((1, O, 3)), axes, np.zeros((O, 3)),
                 np.empty((2, 1, H)), np.empty((1, H, 3)), np.empty((3, 1, H, O)), np.empty(3, np.int64))
    stream_window(R, RP, RQ, 1, 0, 0, 0, 0.1, np.empty((2, 1, H)), np.empty((1, H, 3)), np.empty(3, np.int64))
    _WARM = True
