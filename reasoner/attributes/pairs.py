"""Two-hand attributes (paper table 3): ObjectDistance, Collide-flag and Connect-flag.

They are defined where both hands hold parts of different sub-assemblies.
:meth:`PairStage.fill` is the one definition, for any number of frames whose
hands hold the same pair: the streaming form calls it on one frame, the
batch form on the frames of a chunk grouped by pair (:meth:`PairStage.fill_rows`).
The distance is that of the nearest connector pair that faces each other
(forward axes less than 90 degrees apart with ``facing_cos`` 1; NaN, so far,
when no pair does), or the held objects' centres' where an assembly has no
connector; ObjectDistance is close when that distance is under ``alpha`` and
the pair touches, is connectable, or lies along its own axis and does not
recede. Connect is some
connector pair meeting equations 1 and 2, unless the recording gives
``connectable``; Collide is two boxes within the contact margin, unless it
gives ``contacts``; each derived flag with hysteresis (:meth:`PairStage.fill`).
A given flag is used as given, and the output says which were given.
"""
from __future__ import annotations

import numpy as np

from . import kernels

__all__ = ["PairStage", "PairFrames"]

_NO_KEY = object()


class PairStage:
    """The two-hand stage of one recording: its pair keys, link answers and geometry.

    ``geo`` is the recording's :class:`~.engine.Geometry`, ``asm`` its
    :class:`~.engine.Assemblies`; call :meth:`assemblies_changed` when they change.
    """

    def __init__(self, geo, th: dict, asm, hands: int):
        self.geo, self.th, self.asm, self.H = geo, th, asm, hands
        self._keys: dict = {}            # held pair -> key, until the assemblies change
        self._joined: dict = {}          # (members A, members B, pair set, connectors) -> bool
        self._members: dict = {}         # key -> the two assemblies' object indices (arrays)
        self._flags: dict = {}           # key -> (last frame, Connect-flag, Collide-flag) there

    def assemblies_changed(self):
        """Forget the keys worked out from the sub-assemblies (a snap or a reset)."""
        self._keys.clear()

    def key(self, held):
        """(members A, members B, held A, held B) when both hands hold different assemblies, else None."""
        if self.H == 2 and held[0] >= 0 and held[1] >= 0:
            hk = (held[0], held[1])
            key = self._keys.get(hk, _NO_KEY)
            if key is _NO_KEY:
                key = None
                a, b = self.asm.find(held[0]), self.asm.find(held[1])
                if a != b:
                    key = (self.asm.members(held[0]), self.asm.members(held[1]), held[0], held[1])
                self._keys[hk] = key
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

    def fill(self, key, frames, obj_pos, axes, vel, contacts, connectable, out: "PairFrames"):
        """Two-hand attributes of F frames whose hands hold the pair ``key``, into ``out``.

        ``frames`` (F,) are the frames' indices in the recording, in order;
        obj_pos (F, O, 3) and axes (F, O, 3, 3) their object poses, vel (F, H, 3)
        the hands' velocities; ``contacts`` and ``connectable`` their F sets
        as recorded (None: derive it). A given set is used as it is; a derived
        flag switches on where its test passes (the Connect-flag: equations 1
        and 2 with ``epsilon_d`` and ``epsilon_cos``; the Collide-flag: boxes
        within ``contact_margin``) and stays on while the looser test passes
        (``epsilon_d_keep`` and ``epsilon_cos_keep``; ``contact_keep``; each at
        least the bound it switches on at), from one frame to the next of the
        same pair (hysteresis).
        """
        th, geo = self.th, self.geo
        ma, mb, ha, hb = key
        F = len(frames)
        conns = geo.pair_connectors(ma, mb)
        distance, offset, inline = out.distance, np.zeros((F, 3)), np.ones(F)
        connect_on, connect_keep = np.zeros(F, np.bool_), np.zeros(F, np.bool_)
        if conns is not None:
            kernels.pair_geometry(obj_pos, axes, conns[0], conns[1], conns[2], th.epsilon_d,
                                  th.epsilon_cos, max(th.epsilon_d_keep, th.epsilon_d),
                                  max(th.epsilon_cos_keep, th.epsilon_cos), th.facing_cos, distance, offset, inline,
                                  connect_on, connect_keep)
        else:
            kernels.pair_distance(obj_pos, ha, hb, distance, connect_on)
        touch_on, touch_keep = np.zeros(F, np.bool_), np.zeros(F, np.bool_)
        if None in contacts:
            arr = self._members.get(key)
            if arr is None:
                arr = self._members[key] = (np.array(ma, np.int64), np.array(mb, np.int64))
            # each box grown by half the margin: boxes nearer than the margin touch, as
            # the rules define it and the simulator's worlds test it
            kernels.assemblies_touch_run(obj_pos, axes, arr[0], arr[1], geo.half, 0.5 * th.contact_margin,
                                         touch_on)
            kernels.assemblies_touch_run(obj_pos, axes, arr[0], arr[1], geo.half,
                                         0.5 * max(th.contact_keep, th.contact_margin), touch_keep)
        last, was_conn, was_coll = self._flags.get(key, (-2, False, False))
        for k in range(F):
            cn, ct = connectable[k], contacts[k]
            going = frames[k] == last + 1                 # the pair's frame before is this one's
            if cn is not None:
                conn = self.joins(ma, mb, cn, True)
            else:
                conn = bool(connect_on[k] or (going and was_conn and connect_keep[k]))
            if ct is not None:
                coll = self.joins(ma, mb, ct, False)
            else:
                coll = bool(touch_on[k] or (going and was_coll and touch_keep[k]))
            out.connect[k], out.collide[k] = conn, coll
            out.connect_given[k], out.collide_given[k] = cn is not None, ct is not None
            last, was_conn, was_coll = frames[k], conn, coll
        self._flags[key] = (last, was_conn, was_coll)
        # ObjectDistance: close when the facing pair is within alpha and together (touching or
        # connectable), or else coming together: it lies along its own axis (within
        # acos(approach_heading), unless its connectors are within epsilon_d) and does not recede
        recede = ((vel[:, 0] - vel[:, 1]) * offset).sum(axis=1) if vel.shape[1] == 2 else np.zeros(F)
        coming = ((inline >= th.approach_heading) | (distance < th.epsilon_d)) & (recede <= th.recede_speed)
        out.close[:] = (distance < th.alpha) & (out.connect | out.collide | coming)

    def fill_rows(self, out, rows, keys, first_frame, obj_pos, axes, vel, contacts, connectable):
        """Two-hand attributes of a chunk's frames ``rows`` (their pair ``keys``) into ``out``.

        ``out`` is the chunk's :class:`~vrdemo.reasoner.records.Attributes`,
        ``first_frame`` the recording index of the chunk's first frame;
        obj_pos, axes, vel, contacts and connectable are the whole chunk's.
        """
        groups: dict = {}
        for r, key in zip(rows, keys):
            groups.setdefault(key, []).append(r)
        for key, idx in groups.items():
            res = PairFrames.empty(len(idx))
            self.fill(key, np.asarray(idx) + first_frame, obj_pos[idx], axes[idx], vel[idx],
                      [contacts[i] for i in idx], [connectable[i] for i in idx], res)
            out.both_valid[idx] = True
            out.distance[idx] = res.distance
            out.close[idx] = res.close
            out.connect[idx] = res.connect
            out.collide[idx] = res.collide
            out.connect_given[idx] = res.connect_given
            out.collide_given[idx] = res.collide_given


class PairFrames:
    """The two-hand attributes :meth:`PairStage.fill` gives for F frames (arrays of F)."""

    __slots__ = ("distance", "close", "connect", "collide", "connect_given", "collide_given")

    def __init__(self, distance, close, connect, collide, connect_given, collide_given):
        self.distance, self.close, self.connect, self.collide = distance, close, connect, collide
        self.connect_given, self.collide_given = connect_given, collide_given

    @classmethod
    def empty(cls, F: int) -> "PairFrames":
        """Arrays for F frames (distances NaN, flags False)."""
        return cls(np.full(F, np.nan), *(np.zeros(F, np.bool_) for _ in range(5)))


def _links(ma, mb, pairs, connectors: bool) -> bool:
    sa, sb = set(ma), set(mb)
    if connectors:                        # ((object, connector), (object, connector)) pairs
        pairs = [(p[0][0], p[1][0]) for p in pairs]
    return any((a in sa and b in sb) or (a in sb and b in sa) for a, b in pairs)
