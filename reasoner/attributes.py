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

- :func:`compute_attributes` works on whole :class:`~.records.Chunk` s with
  numpy (the form ``vrdemo reason`` uses);
- :class:`StreamingAttributes` takes one frame at a time and returns the
  attributes of every frame whose window has become complete.

Both call the same array kernels (element-wise arithmetic only, so a batch
of one frame and a batch of a million round identically) and the same
per-frame state machine (hysteresis, held objects, acted-on object,
sub-assemblies joined by snaps).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from .geometry import quat_normalise, quat_rotate, rotation_chord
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
# array kernels (any leading shape)

def _window_speeds(T, P, Q, lo, k, hi, span_ok):
    """Smoothed linear and angular speed of each hand at frames ``k``.

    The window ``[lo, hi]`` around each frame is cut at the frame into two
    halves, ``[lo, k]`` and ``[k, hi]``; the speed is the distance between the
    halves' mean poses over the time between their mean times. Averaging
    every sample of the window keeps jitter and tremor down far better than
    a difference of two samples. ``T``, ``P``, ``Q`` are ``(pre, post)``
    prefix sums (see :class:`_HandTimeline`) of time, hand positions and
    sign-aligned hand quaternions, indexed by frame. Where the recording's
    start or end cuts a half window to less than half its length
    (``span_ok`` False) the speed is 0: a single sample is all noise.
    """
    n1 = (k - lo + 1).astype(np.float64)
    n2 = (hi - k + 1).astype(np.float64)
    t1 = (T[1][k] - T[0][lo]) / n1
    t2 = (T[1][hi] - T[0][k]) / n2
    dt = t2 - t1
    ok = (dt > 0.0) & span_ok
    inv = np.where(ok, 1.0 / np.where(ok, dt, 1.0), 0.0)[:, None]
    d = (P[1][hi] - P[0][k]) / n2[:, None, None] - (P[1][k] - P[0][lo]) / n1[:, None, None]
    vel = d * inv[..., None]
    speed = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2]) * inv
    q1 = (Q[1][k] - Q[0][lo]) / n1[:, None, None]
    q2 = (Q[1][hi] - Q[0][k]) / n2[:, None, None]
    angular = 2.0 * rotation_chord(quat_normalise(q1), quat_normalise(q2)) * inv
    return speed, angular, vel


def _object_axes(q):
    """Rows of each object's rotation matrix: its own x, y, z axes in world (..., 3, 3)."""
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[..., 0, 1] = 2.0 * (x * y + z * w)
    out[..., 0, 2] = 2.0 * (x * z - y * w)
    out[..., 1, 0] = 2.0 * (x * y - z * w)
    out[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[..., 1, 2] = 2.0 * (y * z + x * w)
    out[..., 2, 0] = 2.0 * (x * z + y * w)
    out[..., 2, 1] = 2.0 * (y * z - x * w)
    out[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return out


def _object_axes_changed(q):
    """:func:`_object_axes` of (n, O, 4) poses, computed only where a pose changed.

    Objects mostly lie still (and recordings carry their last pose forward),
    so most rows repeat the row before; the same function computes the rest,
    so the result is the same as computing every row.
    """
    n, O = q.shape[:2]
    if n < 2:
        return _object_axes(q)
    new = np.ones((n, O), bool)
    new[1:] = (q[1:] != q[:-1]).any(axis=-1)
    flat = new.reshape(-1)
    src = np.flatnonzero(flat)
    axes = _object_axes(q.reshape(-1, 4)[src])
    idx = np.where(new, np.arange(n)[:, None], 0)
    last = np.maximum.accumulate(idx, axis=0)              # frame of the latest change per object
    pos = np.cumsum(flat) - 1                              # row of each change in ``axes``
    return axes[pos[(last * O + np.arange(O)).reshape(-1)]].reshape(n, O, 3, 3)


def _object_frames(obj_pos, obj_quat):
    """Stacked object axes ``M`` (..., 3O, 3), offsets ``B = A_o c_o`` (..., 3O, 1), axes ``A``.

    A point ``p`` in object ``o``'s own frame is ``A_o p - A_o c_o``: one
    matrix product for every object at once. numpy's ``matmul`` gives the
    same bits for one frame and for a stack of frames (a test checks it).
    """
    A = _object_axes_changed(obj_quat) if obj_quat.ndim == 3 else _object_axes(obj_quat)
    B = np.matmul(A, obj_pos[..., None])                          # (..., O, 3, 1)
    lead = obj_pos.shape[:-2]
    O = obj_pos.shape[-2]
    return A.reshape(lead + (3 * O, 3)), B.reshape(lead + (3 * O, 1)), A


def _hand_object(hand_pos, vel, M, B, half):
    """Distance from each hand to each object's box, and how fast it shrinks.

    Shapes: hand_pos, vel (..., H, 3); ``M``, ``B`` from :func:`_object_frames`;
    half (O, 3). Returns dist, approach (..., O, H); approach > 0 means the
    hand moves towards the box.
    """
    O = half.shape[0]
    lead = hand_pos.shape[:-2]
    H = hand_pos.shape[-2]
    local = (np.matmul(M, np.swapaxes(hand_pos, -1, -2)) - B).reshape(lead + (O, 3, H))
    vloc = np.matmul(M, np.swapaxes(vel, -1, -2)).reshape(lead + (O, 3, H))
    h = half[:, :, None]
    e = local - np.minimum(np.maximum(local, -h), h)             # box surface -> hand
    e0, e1, e2 = e[..., 0, :], e[..., 1, :], e[..., 2, :]
    dist = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    dot = vloc[..., 0, :] * e0 + vloc[..., 1, :] * e1 + vloc[..., 2, :] * e2
    inside = dist <= 0.0
    approach = np.where(inside, 0.0, -dot / np.where(inside, 1.0, dist))
    return dist, approach


def _connectors_world(obj_pos, axes, members, geo):
    """World centres, forward and up axes of all connectors of ``members``: (n, C, 3) each.

    ``axes`` (n, O, 3, 3) are the objects' own axes in world (rows, see
    :func:`_object_axes`): a local vector ``v`` is ``v @ A`` in world. One
    stacked matmul per object, which rounds the same for one frame or many.
    """
    ps, fs, us = [], [], []
    for o in members:
        L = geo.conn_stack[o]                        # (3C, 3): positions, forwards, ups
        if L is None:
            continue
        C = len(L) // 3
        W = np.matmul(L, axes[:, o])                 # (n, 3C, 3)
        ps.append(obj_pos[:, o, None, :] + W[:, :C])
        fs.append(W[:, C:2 * C])
        us.append(W[:, 2 * C:])
    if not ps:
        return None
    if len(ps) == 1:
        return ps[0], fs[0], us[0]
    return np.concatenate(ps, 1), np.concatenate(fs, 1), np.concatenate(us, 1)


def _unit_dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _pair_kernel(obj_pos, obj_quat, axes, ma, mb, ha, hb, geo, th, need_connect, need_collide):
    """Two-hand geometry for frames whose held assemblies are ``ma`` and ``mb``.

    Returns distance (n,), connect (n,) or None, collide (n,) or None.
    """
    n = obj_pos.shape[0]
    ca = _connectors_world(obj_pos, axes, ma, geo)
    cb = _connectors_world(obj_pos, axes, mb, geo)
    connect = None
    if ca is not None and cb is not None:
        pa, fa, ua = ca[0][:, :, None, :], ca[1][:, :, None, :], ca[2][:, :, None, :]
        pb, fb, ub = cb[0][:, None, :, :], cb[1][:, None, :, :], cb[2][:, None, :, :]
        d = pa - pb
        dd = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])
        distance = dd.reshape(n, -1).min(axis=1)
        if need_connect:
            # connector axes are unit vectors in the header, so the cosine
            # distance of equation 2 is 1 - dot
            cosd = (1.0 - _unit_dot(fa, fb)) + (1.0 - _unit_dot(ua, ub))
            ok = (dd < th["epsilon_d"]) & (cosd < th["epsilon_cos"])
            connect = ok.reshape(n, -1).any(axis=1)
    else:
        d = obj_pos[:, ha] - obj_pos[:, hb]
        distance = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])
        if need_connect:
            connect = np.zeros(n, bool)
    collide = None
    if need_collide:
        collide = np.zeros(n, bool)
        for a in ma:
            for b in mb:
                collide |= _boxes_overlap(obj_pos[:, a], obj_quat[:, a], geo.half[a],
                                          obj_pos[:, b], obj_quat[:, b], geo.half[b],
                                          th["contact_margin"])
    return distance, connect, collide


_EYE = np.eye(3)


def _boxes_overlap(pa, qa, ha, pb, qb, hb, margin):
    """Separating-axis test of two oriented boxes over n frames (n,) bool."""
    n = pa.shape[0]
    A = quat_rotate(qa[:, None, :], _EYE[None])        # (n, 3, 3) rows: axes of A
    B = quat_rotate(qb[:, None, :], _EYE[None])
    ha = ha + margin
    hb = hb + margin
    axes = [A, B]
    for i in range(3):
        axes.append(np.cross(A[:, i:i + 1, :], B))     # (n, 3, 3)
    ax = np.concatenate(axes, 1)                       # (n, 15, 3)
    norm = np.sqrt(_unit_dot(ax, ax))
    valid = norm > 1e-9
    d = (pb - pa)[:, None, :]
    proj_d = np.abs(_unit_dot(ax, d))
    pa_ = np.abs(_unit_dot(ax[:, :, None, :], A[:, None, :, :]))  # (n, 15, 3)
    pb_ = np.abs(_unit_dot(ax[:, :, None, :], B[:, None, :, :]))
    ra = pa_[..., 0] * ha[0] + pa_[..., 1] * ha[1] + pa_[..., 2] * ha[2]
    rb = pb_[..., 0] * hb[0] + pb_[..., 1] * hb[1] + pb_[..., 2] * hb[2]
    separated = valid & (proj_d > (ra + rb) * (1.0 + 1e-12))
    return ~separated.any(axis=1) if n else np.zeros(0, bool)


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
        self.conn_stack = [np.concatenate(c) if len(c[0]) else None for c in self.conn]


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

    Holds the hysteresis state of Moving, the object each hand acts on, the
    held objects derived from grips (when a recording has no ``held``), the
    sub-assemblies joined by snaps, and the snap events seen so far
    (``snaps``: dicts with ``t``, ``frame`` and ``connectors``).
    """

    def __init__(self, header: Header, thresholds: dict):
        self.header = header
        self.th = dict(thresholds)
        self.geo = _Geometry(header)
        H = len(header.hands)
        self.H = H
        self.moving = [False] * H
        self.acted = [-1] * H
        self.derived_held = [-1] * H
        self.prev_grip = [0] * H
        self.asm = _Assemblies(len(header.objects))
        self.snaps: list[dict] = []
        self.frame_index = 0

    def derive_held(self, grip, held_given, dist):
        """ObjectInHand of one frame: given by the recording or derived from the grip."""
        H, th = self.H, self.th
        held = [-1] * H
        for h in range(H):
            g = grip[h]
            if held_given is not None:
                held[h] = held_given[h]
                self.derived_held[h] = held_given[h] if g else -1
            else:
                if g and not self.prev_grip[h]:
                    row = dist[h]
                    o = int(np.argmin(row)) if len(row) else -1
                    others = [self.derived_held[k] for k in range(H) if k != h]
                    ok = o >= 0 and row[o] <= th["grasp_radius"] and o not in others
                    self.derived_held[h] = o if ok else -1
                elif not g:
                    self.derived_held[h] = -1
                held[h] = self.derived_held[h]
            self.prev_grip[h] = g
        return held

    def apply_events(self, t, frame, events):
        for ev in events:
            kind = ev.get("type")
            if kind == "snap":
                cs = ev.get("connectors") or []
                idx = [self.geo.conn_index.get(c) for c in cs]
                if len(idx) == 2 and None not in idx:
                    self.asm.join(idx[0][0], idx[1][0])
                self.snaps.append({"t": float(t), "frame": int(frame), "connectors": list(cs)})
            elif kind == "reset":
                self.asm.reset()

    def pair_key(self, held):
        """(members A, members B, held A, held B) when both hands hold different assemblies."""
        if self.H == 2 and held[0] >= 0 and held[1] >= 0:
            a, b = self.asm.find(held[0]), self.asm.find(held[1])
            if a != b:
                return (self.asm.members(held[0]), self.asm.members(held[1]), held[0], held[1])
        return None


def _alloc(n, H):
    return Attributes(
        line=np.zeros(n, np.int64), t=np.zeros(n), moving=np.zeros((n, H), bool),
        in_hand=np.full((n, H), -1, np.int32), acted_on=np.full((n, H), -1, np.int32),
        closed=np.zeros((n, H), bool), speed=np.zeros((n, H)), angular=np.zeros((n, H)),
        both_valid=np.zeros(n, bool), both_moving=np.zeros(n, bool), close=np.zeros(n, bool),
        collide=np.zeros(n, bool), connect=np.zeros(n, bool), distance=np.full(n, np.nan))


def _fill_pairs(engine, out, rows, keys, obj_pos, obj_quat, axes, contacts, connectable):
    """Two-hand attributes for the frames ``rows`` (indices into out and the pose arrays)."""
    th, geo = engine.th, engine.geo
    groups: dict = {}
    for r, key in zip(rows, keys):
        groups.setdefault(key, []).append(r)
    for (ma, mb, ha, hb), idx in groups.items():
        idx = np.asarray(idx)
        need_connect = any(connectable[i] is None for i in idx)
        need_collide = any(contacts[i] is None for i in idx)
        distance, conn, coll = _pair_kernel(obj_pos[idx], obj_quat[idx], axes[idx], ma, mb, ha, hb,
                                            geo, th, need_connect, need_collide)
        out.both_valid[idx] = True
        out.distance[idx] = distance
        out.close[idx] = distance < th["alpha"]
        sa, sb = set(ma), set(mb)
        for k, i in enumerate(idx.tolist()):
            cn = connectable[i]
            if cn is None:
                out.connect[i] = conn[k]
            else:
                out.connect[i] = any((p[0][0] in sa and p[1][0] in sb) or
                                     (p[0][0] in sb and p[1][0] in sa) for p in cn)
            ct = contacts[i]
            if ct is None:
                out.collide[i] = coll[k]
            else:
                out.collide[i] = any((a in sa and b in sb) or (a in sb and b in sa) for a, b in ct)


# --------------------------------------------------------------------------
# batch form

class _HandTimeline:
    """Prefix sums of recent hand poses, for centred speed windows across chunks.

    Sums run from the first frame of the recording, added one frame after
    the other (``np.add.accumulate`` is sequential), so the streaming form
    can keep the same sums with plain float additions and get the same bits.
    Quaternions are sign-aligned with the previous frame first (q and -q
    are one rotation).
    """

    def __init__(self, H):
        self.t = np.zeros(0)
        self.T = (np.zeros(0), np.zeros(0))
        self.P = (np.zeros((0, H, 3)), np.zeros((0, H, 3)))
        self.Q = (np.zeros((0, H, 4)), np.zeros((0, H, 4)))
        self.carry_t = 0.0
        self.carry_p = np.zeros((H, 3))
        self.carry_q = np.zeros((H, 4))
        self.last_raw = None            # (H, 4) quaternion of the last frame, as recorded
        self.sign = np.ones(H)

    @staticmethod
    def _prefix(carry, x):
        post = np.add.accumulate(np.concatenate([carry[None], x]), axis=0)[1:]
        pre = np.concatenate([carry[None], post[:-1]])
        return pre, post

    def extend(self, t, p, q):
        if self.last_raw is None:
            prev, cur = q[:-1], q[1:]
        else:
            prev, cur = np.concatenate([self.last_raw[None], q[:-1]]), q
        dot = (prev[..., 0] * cur[..., 0] + prev[..., 1] * cur[..., 1] + prev[..., 2] * cur[..., 2]
               + prev[..., 3] * cur[..., 3])
        flip = np.where(dot < 0.0, -1.0, 1.0)
        if self.last_raw is None:
            flip = np.concatenate([np.ones((1, q.shape[1])), flip])
        sign = self.sign * np.multiply.accumulate(flip, axis=0)
        qa = q * sign[..., None]
        self.sign = sign[-1].copy()
        self.last_raw = q[-1].copy()
        T = self._prefix(np.array(self.carry_t), t)
        P = self._prefix(self.carry_p, p)
        Q = self._prefix(self.carry_q, qa)
        self.carry_t, self.carry_p, self.carry_q = T[1][-1], P[1][-1], Q[1][-1]
        self.t = np.concatenate([self.t, t])
        self.T = tuple(np.concatenate([a, b]) for a, b in zip(self.T, T))
        self.P = tuple(np.concatenate([a, b]) for a, b in zip(self.P, P))
        self.Q = tuple(np.concatenate([a, b]) for a, b in zip(self.Q, Q))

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


def _hysteresis(on, off, prev: bool):
    """Vectorised two-threshold switch: True after an ``on``, False after an ``off``."""
    n = len(on)
    idx = np.arange(n)
    init_on, init_off = (-1, -2) if prev else (-2, -1)
    last_on = np.maximum(np.maximum.accumulate(np.where(on, idx, -3)), init_on)
    last_off = np.maximum(np.maximum.accumulate(np.where(off, idx, -3)), init_off)
    return last_on > last_off


def _acted_on(dist, approach, held, th, prev: int):
    """ObjectActedOn of one hand over n frames.

    The candidate of a frame is the nearest object within ``acted_on_radius``
    that the hand approaches faster than ``approach_speed`` (never its own
    object). The object acted on stays the same while the empty hand keeps
    within ``acted_on_hold`` of it without moving away faster than
    ``recede_speed`` -- unless a nearer candidate appears; otherwise it is
    the frame's candidate (or none). Candidates are found with numpy; the
    short scan that keeps the object is the same as the streaming form's.
    """
    n, O = dist.shape
    out = np.full(n, -1, np.int32)
    if O == 0 or n == 0:
        return out
    obj = np.arange(O)
    ok = (dist < th["acted_on_radius"]) & (approach > th["approach_speed"]) & (obj != held[:, None])
    masked = np.where(ok, dist, np.inf)
    cand = np.where(ok.any(axis=1), np.argmin(masked, axis=1), -1)
    hold, recede = th["acted_on_hold"], -th["recede_speed"]
    cur = prev
    if cur < 0 and not (cand >= 0).any():
        return out
    cl, hl = cand.tolist(), held.tolist()
    for k in range(n):
        c = cl[k]
        if cur >= 0 and hl[k] < 0:
            dc = dist[k, cur]
            if dc < hold and approach[k, cur] > recede:
                if c >= 0 and c != cur and dist[k, c] < dc:
                    cur = c
                out[k] = cur
                continue
        cur = c
        out[k] = cur
    return out


def _batch_chunk(engine: AttributeEngine, tl: _HandTimeline, c: Chunk, half_w: float):
    n, H, th = len(c), engine.H, engine.th
    t = c.t
    lo = np.searchsorted(tl.t, t - half_w, "left")
    k = np.searchsorted(tl.t, t, "left")
    hi = np.searchsorted(tl.t, t + half_w, "right") - 1
    quarter = half_w * 0.5
    span_ok = (t - tl.t[lo] >= quarter) & (tl.t[hi] - t >= quarter)
    speed, angular, vel = _window_speeds(tl.T, tl.P, tl.Q, lo, k, hi, span_ok)
    M, B, A = _object_frames(c.obj_pos, c.obj_quat)
    dist, approach = _hand_object(c.hand_pos, vel, M, B, engine.geo.half)
    dist, approach = np.swapaxes(dist, 1, 2), np.swapaxes(approach, 1, 2)   # (n, H, O)
    out = _alloc(n, H)
    out.line[:] = c.line
    out.t[:] = t
    out.speed[:] = speed
    out.angular[:] = angular
    out.closed[:] = c.grip.astype(bool)
    # ObjectInHand: straight from the recording when every frame has it
    if all(h is not None for h in c.held):
        held = np.asarray(c.held, np.int32).reshape(n, H)
        if n:
            engine.derived_held = [int(v) if g else -1 for v, g in zip(held[-1], c.grip[-1])]
            engine.prev_grip = [int(g) for g in c.grip[-1]]
    else:
        grip = c.grip.tolist()
        held = np.array([engine.derive_held(grip[k], c.held[k], dist[k]) for k in range(n)],
                        np.int32).reshape(n, H)
    out.in_hand[:] = held
    for h in range(H):
        on = (speed[:, h] > th["speed_on"]) | (angular[:, h] > th["angular_on"])
        off = (speed[:, h] <= th["speed_off"]) & (angular[:, h] <= th["angular_off"])
        out.moving[:, h] = _hysteresis(on, off, engine.moving[h])
        out.acted_on[:, h] = _acted_on(dist[:, h], approach[:, h], held[:, h], th,
                                       engine.acted[h])
    if n:
        engine.moving = [bool(v) for v in out.moving[-1]]
        engine.acted = [int(v) for v in out.acted_on[-1]]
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
        _fill_pairs(engine, out, rows, keys, c.obj_pos, c.obj_quat, A, c.contacts, c.connectable)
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

    def __init__(self, header: Header, thresholds: dict):
        self.engine = AttributeEngine(header, thresholds)
        self.half_w = self.engine.th["speed_window"] / 2.0
        H = len(header.hands)
        self.hist: deque = deque()     # per frame: (t, index, T, P, Q) prefix sums before/after
        self.pending: deque = deque()  # (frame, its hist entry) not yet emitted
        self._count = 0
        self._t = 0.0
        self._p = [[0.0, 0.0, 0.0] for _ in range(H)]
        self._q = [[0.0, 0.0, 0.0, 0.0] for _ in range(H)]
        self._last_raw = None
        self._sign = [1.0] * H
        self._pose_key = None
        self._frames = None

    def push(self, frame: FrameInput) -> list["FrameAttributes"]:
        raw = frame.hand_quat.tolist()
        if self._last_raw is not None:
            for h, (a, b) in enumerate(zip(self._last_raw, raw)):
                if a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0.0:
                    self._sign[h] = -self._sign[h]
        self._last_raw = raw
        t_pre, p_pre, q_pre = self._t, self._p, self._q
        self._t = t_pre + frame.t
        self._p = [[a + b for a, b in zip(pp, x)] for pp, x in zip(p_pre, frame.hand_pos.tolist())]
        self._q = [[a + b * sg for a, b in zip(qq, x)]
                   for qq, x, sg in zip(q_pre, raw, self._sign)]
        entry = (frame.t, self._count, (t_pre, self._t), (p_pre, self._p), (q_pre, self._q))
        self._count += 1
        self.hist.append(entry)
        self.pending.append((frame, entry))
        out = []
        while self.pending and frame.t > self.pending[0][0].t + self.half_w:
            out.append(self._emit(*self.pending.popleft()))
        return out

    def flush(self) -> list["FrameAttributes"]:
        out = []
        while self.pending:
            out.append(self._emit(*self.pending.popleft()))
        return out

    def _speeds(self, me):
        """Centred-window speeds of each hand, in the same arithmetic as the batch form."""
        hist, hw = self.hist, self.half_w
        t = me[0]
        t_lo = t - hw
        while hist[0][0] < t_lo:
            hist.popleft()
        lo = hi = hist[0]
        t_hi = t + hw
        for item in hist:
            if item[0] <= t_hi:
                hi = item
            else:
                break
        n1 = float(me[1] - lo[1] + 1)
        n2 = float(hi[1] - me[1] + 1)
        dt = (hi[2][1] - me[2][0]) / n2 - (me[2][1] - lo[2][0]) / n1
        quarter = hw * 0.5
        span_ok = t - lo[0] >= quarter and hi[0] - t >= quarter
        inv = 1.0 / dt if dt > 0.0 and span_ok else 0.0
        speed, angular, vel = [], [], []
        sqrt = math.sqrt
        for h in range(len(self._sign)):
            a1, a0, b1, b0 = hi[3][1][h], me[3][0][h], me[3][1][h], lo[3][0][h]
            dx = (a1[0] - a0[0]) / n2 - (b1[0] - b0[0]) / n1
            dy = (a1[1] - a0[1]) / n2 - (b1[1] - b0[1]) / n1
            dz = (a1[2] - a0[2]) / n2 - (b1[2] - b0[2]) / n1
            vel.append((dx * inv, dy * inv, dz * inv))
            speed.append(sqrt(dx * dx + dy * dy + dz * dz) * inv)
            c1, c0, e1, e0 = hi[4][1][h], me[4][0][h], me[4][1][h], lo[4][0][h]
            q1 = [(e1[i] - e0[i]) / n1 for i in range(4)]
            q2 = [(c1[i] - c0[i]) / n2 for i in range(4)]
            m1 = sqrt(q1[0] * q1[0] + q1[1] * q1[1] + q1[2] * q1[2] + q1[3] * q1[3])
            m2 = sqrt(q2[0] * q2[0] + q2[1] * q2[1] + q2[2] * q2[2] + q2[3] * q2[3])
            q1 = [x / m1 for x in q1]
            q2 = [x / m2 for x in q2]
            d = q1[0] * q2[0] + q1[1] * q2[1] + q1[2] * q2[2] + q1[3] * q2[3]
            sg = -1.0 if d < 0.0 else 1.0
            cx, cy = q2[0] * sg - q1[0], q2[1] * sg - q1[1]
            cz, cw = q2[2] * sg - q1[2], q2[3] * sg - q1[3]
            angular.append(2.0 * sqrt(cx * cx + cy * cy + cz * cz + cw * cw) * inv)
        return speed, angular, vel

    def _emit(self, f: FrameInput, entry) -> "FrameAttributes":
        e, th, H = self.engine, self.engine.th, self.engine.H
        speed, angular, vel = self._speeds(entry)
        key = self._pose_key
        if (key is None or not (key[0] is f.obj_pos or np.array_equal(key[0], f.obj_pos))
                or not (key[1] is f.obj_quat or np.array_equal(key[1], f.obj_quat))):
            self._frames = _object_frames(f.obj_pos, f.obj_quat)
            self._pose_key = (f.obj_pos, f.obj_quat)
        M, B, A = self._frames
        dist, approach = _hand_object(f.hand_pos, np.array(vel), M, B, e.geo.half)
        dist, approach = dist.T, approach.T                      # (H, O)
        held = e.derive_held(f.grip, f.held, dist)
        dl, al = dist.tolist(), approach.tolist()
        radius, appr, hold = th["acted_on_radius"], th["approach_speed"], th["acted_on_hold"]
        recede = -th["recede_speed"]
        acted = []
        for h in range(H):
            if e.moving[h]:
                e.moving[h] = speed[h] > th["speed_off"] or angular[h] > th["angular_off"]
            else:
                e.moving[h] = speed[h] > th["speed_on"] or angular[h] > th["angular_on"]
            row, apr = dl[h], al[h]
            c, best_d = -1, math.inf
            mine = held[h]
            for o, d in enumerate(row):
                if d < radius and d < best_d and apr[o] > appr and o != mine:
                    c, best_d = o, d
            cur = e.acted[h]
            best = c
            if cur >= 0 and mine < 0 and row[cur] < hold and apr[cur] > recede:
                best = c if (c >= 0 and c != cur and row[c] < row[cur]) else cur
            e.acted[h] = best
            acted.append(best)
        moving = tuple(e.moving)
        fa = FrameAttributes(f.line, f.t, moving, tuple(held), tuple(acted),
                             tuple(bool(g) for g in f.grip), tuple(speed), tuple(angular),
                             False, any(moving))
        pk = e.pair_key(held)
        if pk is not None:
            one = _PairOut()
            _fill_pairs(e, one, [0], [pk], f.obj_pos[None], f.obj_quat[None], A[None],
                        [f.contacts], [f.connectable])
            fa.both_valid, fa.close = True, bool(one.close[0])
            fa.collide, fa.connect = bool(one.collide[0]), bool(one.connect[0])
            fa.distance = float(one.distance[0])
        if f.events:
            e.apply_events(f.t, e.frame_index, f.events)
        e.frame_index += 1
        return fa


class _PairOut:
    """The two-hand fields of one frame, for :func:`_fill_pairs` in the streaming form."""
    __slots__ = ("both_valid", "distance", "close", "connect", "collide")

    def __init__(self):
        self.both_valid = np.zeros(1, bool)
        self.distance = np.full(1, np.nan)
        self.close = np.zeros(1, bool)
        self.connect = np.zeros(1, bool)
        self.collide = np.zeros(1, bool)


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
