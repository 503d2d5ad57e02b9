"""Per-frame attributes (paper section 3.3, tables 1 and 3), batch and streaming.

Per hand: Moving, ObjectInHand, ObjectActedOn, HandState. For two hands
holding parts: ObjectDistance, Collide-flag, Connect-flag.

Moving uses smoothed linear *and* angular speed: both are measured over a
window of ``speed_window`` seconds centred on the frame (so a frame's
attributes are known ``speed_window / 2`` seconds after it was recorded) and
switch with hysteresis (``speed_on``/``speed_off``, ``angular_on``/
``angular_off``), so tracking jitter does not flicker it and a hand that
turns a part in place still counts as moving.

Two forms give identical results (a test checks it):

- :func:`compute_attributes` works on whole :class:`~.records.Chunk` s of a
  recording (the form ``vrdemo reason`` uses), one kernel call per chunk for
  each stage; the two-hand bookkeeping walks the runs between snap events;
- :class:`StreamingAttributes` takes one frame at a time and returns the
  attributes of every frame whose window has become complete.

Both run the same compiled rules (:mod:`.kernels`: prefix sums, speeds,
distances to boxes, ObjectInHand, ObjectActedOn, Moving's hysteresis,
connectors, box overlap), the batch form frame after frame over a chunk and
the streaming form one frame at a time, so their numbers are the same bits.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from . import kernels
from .records import Attributes, Chunk, Header

__all__ = ["compute_attributes", "StreamingAttributes", "FrameInput", "FrameAttributes",
           "AttributeEngine", "stack_frames"]


@dataclass
class FrameInput:
    """One frame for the streaming form (already validated, z-up, full object poses)."""
    t: float
    hand_pos: np.ndarray           # (H, 3)
    hand_quat: np.ndarray          # (H, 4)
    grip: tuple                    # H ints
    obj_pos: np.ndarray            # (O, 3)
    obj_quat: np.ndarray           # (O, 4)
    held: tuple | None = None
    contacts: frozenset | None = None
    connectable: frozenset | None = None
    events: tuple = ()
    line: int = 0


# --------------------------------------------------------------------------
# geometry of chunks and two-hand pairs

def _axes(obj_quat):
    """Object axes (n, O, 3, 3); a pose unchanged since the frame before reuses its axes."""
    n, O = obj_quat.shape[:2]
    out = np.empty((n, O, 3, 3))
    kernels.object_axes_rows(np.ascontiguousarray(obj_quat), out)
    return out


def _pair_kernel(obj_pos, axes, ma, mb, ha, hb, geo, th, need_connect, need_collide):
    """Two-hand geometry for frames whose held assemblies are ``ma`` and ``mb``.

    Returns distance (n,), connect (n,) or None, collide (n,) or None.
    """
    n = obj_pos.shape[0]
    conns = geo.pair_connectors(ma, mb)
    connect = None
    if conns is not None:
        distance = np.empty(n)
        flags = np.empty(n, np.bool_)
        kernels.pair_geometry(obj_pos, axes, conns[0], conns[1], conns[2], th["epsilon_d"],
                              th["epsilon_cos"], distance, flags)
        if need_connect:
            connect = flags
    else:
        d = obj_pos[:, ha] - obj_pos[:, hb]
        distance = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])
        if need_connect:
            connect = np.zeros(n, bool)
    collide = None
    if need_collide:            # the streaming form's test (assemblies_touch), frame after frame
        collide = np.empty(n, np.bool_)
        kernels.assemblies_touch_run(np.ascontiguousarray(obj_pos), np.ascontiguousarray(axes),
                                     np.array(ma, np.int64), np.array(mb, np.int64), geo.half,
                                     th["contact_margin"], collide)
    return distance, connect, collide


# --------------------------------------------------------------------------

class _Geometry:
    """Per-recording constants: box half extents and connectors by object."""

    def __init__(self, header: Header):
        O = len(header.objects)
        self.half = np.zeros((O, 3))
        self.conn = []
        self.conn_index = {}
        for i, o in enumerate(header.objects):
            if o.size is not None:
                self.half[i] = np.asarray(o.size, float) / 2.0
            cs = o.connectors
            self.conn.append((np.array([c.pos for c in cs], float).reshape(-1, 3),
                              np.array([c.forward for c in cs], float).reshape(-1, 3),
                              np.array([c.up for c in cs], float).reshape(-1, 3)))
            for j, c in enumerate(cs):
                self.conn_index[f"{o.id}.{c.id}"] = (i, j)
        # each object's connectors as pair_geometry takes them: owner, (pos, forward, up)
        self._own = [np.full(len(cp), i, np.int64) for i, (cp, _, _) in enumerate(self.conn)]
        self._local = [np.stack([cp, cf, cu], axis=1) for cp, cf, cu in self.conn]
        self._pairs: dict = {}

    def pair_connectors(self, ma, mb):
        """Connectors of two sub-assemblies for :func:`kernels.pair_geometry` (cached), or None."""
        key = (ma, mb)
        hit = self._pairs.get(key, False)
        if hit is False:         # a new pair (the first two-hand frame of it): keep it quick
            na = sum(len(self._own[o]) for o in ma)
            nb = sum(len(self._own[o]) for o in mb)
            hit = None
            if na and nb:
                members = ma + mb
                hit = (np.concatenate([self._own[o] for o in members]),
                       np.concatenate([self._local[o] for o in members]),
                       np.repeat(np.array([0, 1], np.int64), [na, nb]))
            self._pairs[key] = hit
        return hit


_NO_KEY = object()


class _Assemblies:
    """Union-find of objects joined by snap events (sub-assemblies move as one)."""

    def __init__(self, n: int):
        self.parent = list(range(n))
        self._members: dict[int, tuple[int, ...]] = {}

    def find(self, i: int) -> int:
        p = self.parent
        while p[i] != i:
            p[i] = p[p[i]]
            i = p[i]
        return i

    def join(self, a: int, b: int):
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[max(ra, rb)] = min(ra, rb)
            self._members.clear()

    def members(self, i: int) -> tuple[int, ...]:
        if self.parent[i] == i and self.parent.count(i) == 1:
            return (i,)              # nothing is joined to i (always so before the first snap)
        r = self.find(i)
        m = self._members.get(r)
        if m is None:
            m = self._members[r] = tuple(j for j in range(len(self.parent)) if self.find(j) == r)
        return m

    def reset(self):
        self.parent = list(range(len(self.parent)))
        self._members.clear()


class AttributeEngine:
    """State carried from frame to frame, shared by the batch and streaming forms.

    Holds the held objects derived from grips (when a recording has no
    ``held``; arrays the kernels update in place), the sub-assemblies joined
    by snaps, the snap events seen so far (``snaps``: dicts with ``t``,
    ``frame`` and ``connectors``), and for the batch form the hysteresis state
    of Moving and the object each hand acts on (the streaming form keeps
    those two in its own arrays, next to its other per-frame state).
    """

    def __init__(self, header: Header, thresholds: dict):
        self.th = dict(thresholds)
        self.geo = _Geometry(header)
        H = len(header.hands)
        self.H = H
        # updated in place by the kernels: held derived from grips, and for the
        # batch form Moving's hysteresis state and the object each hand acts on
        self.moving = np.zeros(H, np.bool_)
        self.acted = np.full(H, -1, np.int64)
        self.derived_held = np.full(H, -1, np.int64)
        self.prev_grip = np.zeros(H, np.int64)
        self.asm = _Assemblies(len(header.objects))
        self.snaps: list[dict] = []
        self.frame_index = 0
        self._pair_keys: dict = {}        # held pair -> pair_key, until the assemblies change
        self._joined: dict = {}           # (members A, members B, pair set) -> any pair joins A and B

    def apply_events(self, t, frame, events):
        for ev in events:
            kind = ev.get("type")
            if kind == "snap":
                cs = ev.get("connectors") or []
                idx = [self.geo.conn_index.get(c) for c in cs]
                if len(idx) == 2 and None not in idx:
                    self.asm.join(idx[0][0], idx[1][0])
                    self._pair_keys.clear()
                self.snaps.append({"t": float(t), "frame": int(frame), "connectors": list(cs)})
            elif kind == "reset":
                self.asm.reset()
                self._pair_keys.clear()

    def pair_key(self, held):
        """(members A, members B, held A, held B) when both hands hold different assemblies."""
        if self.H == 2 and held[0] >= 0 and held[1] >= 0:
            hk = (held[0], held[1])
            key = self._pair_keys.get(hk, _NO_KEY)
            if key is _NO_KEY:
                key = None
                a, b = self.asm.find(held[0]), self.asm.find(held[1])
                if a != b:
                    key = (self.asm.members(held[0]), self.asm.members(held[1]), held[0], held[1])
                self._pair_keys[hk] = key
            return key
        return None

    def joins(self, ma, mb, pairs, connectors: bool) -> bool:
        """Whether a given ``contacts`` (object pairs) or ``connectable`` set (connector
        pairs, ``connectors=True``) links assembly A to assembly B. Frames repeat the
        same few sets, so each answer is remembered."""
        k = (ma, mb, pairs, connectors)
        try:
            v = self._joined.get(k)
        except TypeError:                 # a set that cannot be hashed: answer, do not remember
            return _links(ma, mb, pairs, connectors)
        if v is None:
            v = _links(ma, mb, pairs, connectors)
            if len(self._joined) > 4096:
                self._joined.clear()
            self._joined[k] = v
        return v


def _links(ma, mb, pairs, connectors: bool) -> bool:
    sa, sb = set(ma), set(mb)
    if connectors:                        # ((object, connector), (object, connector)) pairs
        pairs = [(p[0][0], p[1][0]) for p in pairs]
    return any((a in sa and b in sb) or (a in sb and b in sa) for a, b in pairs)


def _alloc(n, H):
    return Attributes(
        line=np.zeros(n, np.int64), t=np.zeros(n), moving=np.zeros((n, H), bool),
        in_hand=np.full((n, H), -1, np.int32), acted_on=np.full((n, H), -1, np.int32),
        closed=np.zeros((n, H), bool), speed=np.zeros((n, H)), angular=np.zeros((n, H)),
        both_valid=np.zeros(n, bool), both_moving=np.zeros(n, bool), close=np.zeros(n, bool),
        collide=np.zeros(n, bool), connect=np.zeros(n, bool), distance=np.full(n, np.nan))


def _fill_pairs(engine, out, rows, keys, obj_pos, axes, contacts, connectable):
    """Two-hand attributes for the frames ``rows`` (indices into out and the pose arrays)."""
    th, geo = engine.th, engine.geo
    groups: dict = {}
    for r, key in zip(rows, keys):
        groups.setdefault(key, []).append(r)
    for (ma, mb, ha, hb), idx in groups.items():
        idx = np.asarray(idx)
        need_connect = any(connectable[i] is None for i in idx)
        need_collide = any(contacts[i] is None for i in idx)
        distance, conn, coll = _pair_kernel(obj_pos[idx], axes[idx], ma, mb, ha, hb,
                                            geo, th, need_connect, need_collide)
        out.both_valid[idx] = True
        out.distance[idx] = distance
        out.close[idx] = distance < th["alpha"]
        for k, i in enumerate(idx.tolist()):
            cn = connectable[i]
            out.connect[i] = conn[k] if cn is None else engine.joins(ma, mb, cn, True)
            ct = contacts[i]
            out.collide[i] = coll[k] if ct is None else engine.joins(ma, mb, ct, False)


# --------------------------------------------------------------------------
# batch form

class _HandTimeline:
    """Prefix sums of recent hand poses, for centred speed windows across chunks.

    Sums run from the first frame of the recording, one frame after the
    other, in ``kernels.prefix_push``: the streaming form adds its frames with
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
        n, H = len(t), p.shape[1]
        times, T0, T1 = np.empty(n), np.empty(n), np.empty(n)
        P0, P1 = np.empty((n, H, 3)), np.empty((n, H, 3))
        Q0, Q1 = np.empty((n, H, 4)), np.empty((n, H, 4))
        kernels.prefix_run(np.ascontiguousarray(t, np.float64), np.ascontiguousarray(p, np.float64),
                           np.ascontiguousarray(q, np.float64), times, T0, T1, P0, P1, Q0, Q1,
                           self.carry_t, self.carry_p, self.carry_q, self.last_raw, self.sign, self.has_last)
        self.has_last = True
        self.t = np.concatenate([self.t, times])
        self.T = (np.concatenate([self.T[0], T0]), np.concatenate([self.T[1], T1]))
        self.P = (np.concatenate([self.P[0], P0]), np.concatenate([self.P[1], P1]))
        self.Q = (np.concatenate([self.Q[0], Q0]), np.concatenate([self.Q[1], Q1]))

    def trim_before(self, t_min):
        cut = int(np.searchsorted(self.t, t_min, "left"))
        if cut > 0:
            self.t = self.t[cut:]
            self.T = tuple(a[cut:] for a in self.T)
            self.P = tuple(a[cut:] for a in self.P)
            self.Q = tuple(a[cut:] for a in self.Q)


def compute_attributes(header: Header, chunks, thresholds: dict,
                       engine: AttributeEngine | None = None):
    """Attributes of every frame of ``chunks`` (an iterable of :class:`Chunk`).

    Yields one :class:`Attributes` per input chunk, each once the following
    frames have completed its speed windows. Pass ``engine`` to read the snap
    events seen (``engine.snaps``) afterwards.
    """
    engine = engine or AttributeEngine(header, thresholds)
    half_w = engine.th["speed_window"] / 2.0
    tl = _HandTimeline(len(header.hands))
    pending: deque[Chunk] = deque()
    for chunk in chunks:
        if len(chunk) == 0:
            continue
        tl.extend(chunk.t, chunk.hand_pos, chunk.hand_quat)
        pending.append(chunk)
        while pending and tl.t[-1] > pending[0].t[-1] + half_w:
            c = pending.popleft()
            yield _batch_chunk(engine, tl, c, half_w)
            tl.trim_before((pending[0].t[0] if pending else c.t[-1]) - half_w)
    while pending:
        yield _batch_chunk(engine, tl, pending.popleft(), half_w)


def _batch_chunk(engine: AttributeEngine, tl: _HandTimeline, c: Chunk, half_w: float):
    n, H, th = len(c), engine.H, engine.th
    t = c.t
    lo = np.searchsorted(tl.t, t - half_w, "left")
    k = np.searchsorted(tl.t, t, "left")
    hi = np.searchsorted(tl.t, t + half_w, "right") - 1
    speed, angular, vel = np.empty((n, H)), np.empty((n, H)), np.empty((n, H, 3))
    kernels.window_speeds(tl.t, tl.T[0], tl.T[1], tl.P[0], tl.P[1], tl.Q[0], tl.Q[1], lo, k, hi,
                          half_w * 0.5, speed, angular, vel)
    A = _axes(c.obj_quat)
    O = len(engine.geo.half)
    dist, approach = np.empty((n, H, O)), np.empty((n, H, O))
    kernels.hand_object(c.hand_pos, vel, c.obj_pos, A, engine.geo.half, dist, approach)
    out = _alloc(n, H)
    out.line[:] = c.line
    out.t[:] = t
    out.speed[:] = speed
    out.angular[:] = angular
    out.closed[:] = c.grip.astype(bool)
    # ObjectInHand: given by the recording, or derived from the grip where a frame has no held
    given = np.array([h is not None for h in c.held], np.bool_)
    if given.all():
        held_in = np.asarray(c.held, np.int64).reshape(n, H)
    else:
        held_in = np.array([h if h is not None else (-1,) * H for h in c.held], np.int64).reshape(n, H)
    held = np.empty((n, H), np.int64)
    kernels.held_run(c.grip.astype(np.int64), held_in, given, dist, engine.derived_held,
                     engine.prev_grip, th["grasp_radius"], held)
    out.in_hand[:] = held
    kernels.moving_run(speed, angular, engine.moving, th["speed_on"], th["speed_off"], th["angular_on"],
                       th["angular_off"], out.moving)
    acted_out = np.empty((n, H), np.int64)
    kernels.acted_on_run(dist, approach, held, engine.acted, th["acted_on_radius"],
                         th["approach_speed"], th["acted_on_hold"], th["recede_speed"], acted_out)
    out.acted_on[:] = acted_out
    out.both_moving[:] = out.moving.any(axis=1)
    # two hands: sub-assemblies change only at snap events, so walk runs between them
    keys, rows = [], []
    event_frames = [k for k in range(n) if c.events[k]]
    bounds = [0] + [k + 1 for k in event_frames] + [n]
    held_l = held.tolist()
    for s, e in zip(bounds[:-1], bounds[1:]):
        if s > 0 and c.events[s - 1]:
            engine.apply_events(t[s - 1], engine.frame_index + s - 1, c.events[s - 1])
        if H == 2 and e > s:
            both = (held[s:e, 0] >= 0) & (held[s:e, 1] >= 0)
            for k in (np.flatnonzero(both) + s).tolist():
                key = engine.pair_key(held_l[k])
                if key is not None:
                    keys.append(key)
                    rows.append(k)
    if rows:
        _fill_pairs(engine, out, rows, keys, c.obj_pos, A, c.contacts, c.connectable)
    engine.frame_index += n
    return out


# --------------------------------------------------------------------------
# streaming form

class StreamingAttributes:
    """One frame in, the attributes of the frames that became complete out.

    A frame's attributes are known once a frame more than ``speed_window / 2``
    seconds later has arrived (or at :meth:`flush`), and are identical to
    what :func:`compute_attributes` gives for the same recording (each a
    :class:`FrameAttributes`; :func:`stack_frames` turns a list of them into
    :class:`~.records.Attributes`).
    """

    _CAP = 1024

    def __init__(self, header: Header, thresholds: dict):
        kernels.warm_up()              # no compilation pause on the first live frame
        self.engine = AttributeEngine(header, thresholds)
        self.half_w = self.engine.th["speed_window"] / 2.0
        H, O = len(header.hands), len(header.objects)
        self._alloc_ring(self._CAP, H)
        self._n = 0                     # frames held in the ring arrays
        self._lo = 0                    # ring index of the current window's first frame
        self._hi = 0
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
        self._DA = np.empty((2, 1, H, O))                                    # distance, approach
        self._idx = np.empty(3, np.int64)
        # per-frame state, updated in place by kernels.frame_state
        self._HA = np.full((2, H), -1, np.int64)   # ObjectInHand, ObjectActedOn (the latter carried)
        self._held, self._acted = self._HA[0], self._HA[1]
        self._moving = np.zeros(H, np.bool_)
        self._held_in = np.full(H, -1, np.int64)
        self._grip = np.zeros(H, np.int64)
        th = self.engine.th
        self._th = np.array([th[k] for k in ("speed_on", "speed_off", "angular_on", "angular_off",
                                             "acted_on_radius", "approach_speed", "acted_on_hold",
                                             "recede_speed", "grasp_radius")], np.float64)
        self._pd, self._pc = np.empty(1), np.empty(1, np.bool_)
        self._members: dict = {}         # pair key -> the two assemblies' object indices (arrays)

    def _pair(self, fa, key, f, A):
        """Two-hand attributes of one frame (what :func:`_fill_pairs` does for a chunk)."""
        e, th = self.engine, self.engine.th
        ma, mb, ha, hb = key
        conns = e.geo.pair_connectors(ma, mb)
        if conns is not None:
            kernels.pair_geometry(f.obj_pos[None], A, conns[0], conns[1], conns[2],
                                  th["epsilon_d"], th["epsilon_cos"], self._pd, self._pc)
            distance, connect = float(self._pd[0]), bool(self._pc[0])
        else:
            d = f.obj_pos[ha] - f.obj_pos[hb]
            distance = math.sqrt(float(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]))
            connect = False
        if f.connectable is not None:
            connect = e.joins(ma, mb, f.connectable, True)
        if f.contacts is not None:
            collide = e.joins(ma, mb, f.contacts, False)
        else:
            arr = self._members.get(key)
            if arr is None:
                arr = self._members[key] = (np.array(ma, np.int64), np.array(mb, np.int64))
            collide = kernels.assemblies_touch(f.obj_pos, A[0], arr[0], arr[1], e.geo.half,
                                               th["contact_margin"])
        fa.both_valid, fa.distance = True, distance
        fa.close, fa.collide, fa.connect = distance < th["alpha"], collide, connect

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
        self.pending = deque((f, i - keep) for f, i in self.pending)

    def push(self, frame: FrameInput) -> list["FrameAttributes"]:
        if self._n == self._R.shape[1]:
            self._make_room()
        i = self._n
        kernels.ring_push(i, frame.t, frame.hand_pos, frame.hand_quat, self._R, self._RP, self._RQ,
                          self._carry_t, self._carry, self._has_last)
        self._has_last = True
        self._n += 1
        self.pending.append((frame, i))
        out = []
        while self.pending and frame.t > self.pending[0][0].t + self.half_w:
            out.append(self._emit(*self.pending.popleft()))
        return out

    def flush(self) -> list["FrameAttributes"]:
        out = []
        while self.pending:
            out.append(self._emit(*self.pending.popleft()))
        return out

    def _emit(self, f: FrameInput, m: int) -> "FrameAttributes":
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
        self._lo, self._hi = kernels.stream_frame(
            self._R, self._RP, self._RQ, self._n, self._lo, self._hi, m, self.half_w,
            f.hand_pos[None], f.obj_pos[None], A, e.geo.half, self._SA, self._vel, self._DA, self._idx)
        speed, angular = self._SA[:, 0].tolist()
        given = f.held is not None
        if given:
            self._held_in[:] = f.held
        self._grip[:] = f.grip
        kernels.frame_state(self._grip, self._held_in, given, self._DA, self._SA, e.derived_held,
                            e.prev_grip, self._held, self._acted, self._moving, self._th)
        held, acted = self._HA.tolist()
        moving = tuple(self._moving.tolist())
        fa = FrameAttributes(f.line, t, moving, tuple(held), tuple(acted),
                             tuple(map(bool, f.grip)), tuple(speed), tuple(angular),
                             False, any(moving))
        pk = e.pair_key(held)
        if pk is not None:
            self._pair(fa, pk, f, A)
        if f.events:
            e.apply_events(t, e.frame_index, f.events)
        e.frame_index += 1
        return fa


@dataclass(slots=True)
class FrameAttributes:
    """The attributes of one frame, as the streaming form gives them (plain Python values)."""
    line: int
    t: float
    moving: tuple
    in_hand: tuple
    acted_on: tuple
    closed: tuple
    speed: tuple
    angular: tuple
    both_valid: bool = False
    both_moving: bool = False
    close: bool = False
    collide: bool = False
    connect: bool = False
    distance: float = math.nan


def stack_frames(frames: list[FrameAttributes]) -> Attributes:
    """One :class:`~.records.Attributes` of the given frames (to compare with the batch form)."""
    n = len(frames)
    H = len(frames[0].moving) if n else 0
    out = _alloc(n, H)
    for k, f in enumerate(frames):
        out.line[k], out.t[k] = f.line, f.t
        out.moving[k], out.in_hand[k], out.acted_on[k] = f.moving, f.in_hand, f.acted_on
        out.closed[k], out.speed[k], out.angular[k] = f.closed, f.speed, f.angular
        out.both_valid[k], out.both_moving[k], out.close[k] = f.both_valid, f.both_moving, f.close
        out.collide[k], out.connect[k], out.distance[k] = f.collide, f.connect, f.distance
    return out
