"""Two-hand attributes (paper table 3): ObjectDistance, Collide-flag and Connect-flag.

They are defined where both hands hold parts of different sub-assemblies.
:meth:`PairStage.fill` is the one definition, for any number of frames whose
hands hold the same pair: the streaming form calls it on one frame, the
batch form on the frames of a chunk grouped by pair (:meth:`PairStage.fill_rows`).
The distance is that of the nearest connector pair that faces each other
(forward axes less than 90 degrees apart with ``facing_cos`` 1; NaN, so far,
when no pair does), or the held objects' centres' where an assembly has no
connector; Connect is some connector pair aligned
(equation 2), unless the recording gives ``connectable``; Collide is two
boxes overlapping, unless it gives ``contacts``.
"""
from __future__ import annotations

import numpy as np

from . import kernels

__all__ = ["PairStage"]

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

    def fill(self, key, obj_pos, axes, contacts, connectable, distance, connect, collide):
        """Two-hand attributes of F frames whose hands hold the pair ``key``.

        obj_pos (F, O, 3) and axes (F, O, 3, 3) of those frames; ``contacts``
        and ``connectable`` their F sets as recorded (None: derive it). Fills
        distance (F,), connect (F,) and collide (F,).
        """
        th, geo = self.th, self.geo
        ma, mb, ha, hb = key
        conns = geo.pair_connectors(ma, mb)
        if conns is not None:
            kernels.pair_geometry(obj_pos, axes, conns[0], conns[1], conns[2], th["epsilon_d"],
                                  th["epsilon_cos"], th["facing_cos"], distance, connect)
        else:
            kernels.pair_distance(obj_pos, ha, hb, distance, connect)
        if None in contacts:
            arr = self._members.get(key)
            if arr is None:
                arr = self._members[key] = (np.array(ma, np.int64), np.array(mb, np.int64))
            # each box grown by half the margin: boxes nearer than contact_margin touch, as
            # the rules define it and the simulator's worlds test it
            kernels.assemblies_touch_run(obj_pos, axes, arr[0], arr[1], geo.half, 0.5 * th["contact_margin"],
                                         collide)
        for k, cn in enumerate(connectable):
            if cn is not None:
                connect[k] = self.joins(ma, mb, cn, True)
        for k, ct in enumerate(contacts):
            if ct is not None:
                collide[k] = self.joins(ma, mb, ct, False)

    def fill_rows(self, out, rows, keys, obj_pos, axes, contacts, connectable):
        """Two-hand attributes of a chunk's frames ``rows`` (their pair ``keys``) into ``out``.

        ``out`` is the chunk's :class:`~vrdemo.reasoner.records.Attributes`;
        obj_pos, axes, contacts and connectable are the whole chunk's.
        """
        groups: dict = {}
        for r, key in zip(rows, keys):
            groups.setdefault(key, []).append(r)
        for key, idx in groups.items():
            n = len(idx)
            distance, connect, collide = np.empty(n), np.empty(n, np.bool_), np.empty(n, np.bool_)
            self.fill(key, obj_pos[idx], axes[idx], [contacts[i] for i in idx],
                      [connectable[i] for i in idx], distance, connect, collide)
            out.both_valid[idx] = True
            out.distance[idx] = distance
            out.close[idx] = distance < self.th["alpha"]
            out.connect[idx] = connect
            out.collide[idx] = collide


def _links(ma, mb, pairs, connectors: bool) -> bool:
    sa, sb = set(ma), set(mb)
    if connectors:                        # ((object, connector), (object, connector)) pairs
        pairs = [(p[0][0], p[1][0]) for p in pairs]
    return any((a in sa and b in sb) or (a in sb and b in sa) for a, b in pairs)
