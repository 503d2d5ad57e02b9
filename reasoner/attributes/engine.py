"""State carried from frame to frame, shared by the batch and streaming attribute forms.

The per-recording constants (box half extents, connectors by object), the
sub-assemblies joined by snaps (given by snap events, or derived from the
connector mechanism, :mod:`.joins`), the held objects derived from grips
and, for the batch form, the hysteresis of Moving and the object each hand
acts on: arrays the kernels update in place.
"""
from __future__ import annotations

import numpy as np

from ..records import Header
from .joins import JoinDeriver
from .pairs import PairStage

__all__ = ["AttributeEngine", "Geometry", "Assemblies"]


class Geometry:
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
        """Connectors of two sub-assemblies for :func:`.kernels.pair_geometry` (cached), or None."""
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


class Assemblies:
    """Union-find of objects joined by snap events (sub-assemblies move as one)."""

    def __init__(self, n: int):
        self.parent = list(range(n))
        self._members: dict[int, tuple[int, ...]] = {}

    def find(self, i: int) -> int:
        """The representative object of ``i``'s sub-assembly."""
        p = self.parent
        while p[i] != i:
            p[i] = p[p[i]]
            i = p[i]
        return i

    def join(self, a: int, b: int):
        """Join the sub-assemblies of objects ``a`` and ``b``."""
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[max(ra, rb)] = min(ra, rb)
            self._members.clear()

    def members(self, i: int) -> tuple[int, ...]:
        """The objects of ``i``'s sub-assembly, in index order."""
        if self.parent[i] == i and self.parent.count(i) == 1:
            return (i,)              # nothing is joined to i (always so before the first snap)
        r = self.find(i)
        m = self._members.get(r)
        if m is None:
            m = self._members[r] = tuple(j for j in range(len(self.parent)) if self.find(j) == r)
        return m

    def reset(self):
        """Every object on its own again (a ``reset`` event)."""
        self.parent = list(range(len(self.parent)))
        self._members.clear()


class AttributeEngine:
    """State carried from frame to frame, shared by the batch and streaming forms.

    Holds the held objects derived from grips (when a recording has no
    ``held``; arrays the kernels update in place), the sub-assemblies joined
    by snaps, the two-hand stage (``pairs``, a :class:`~.pairs.PairStage`),
    the snaps so far (``snaps``: dicts with ``t``, ``frame``,
    ``connectors`` and ``derived``), and for the batch form the hysteresis
    state of Moving and the object each hand acts on (the streaming form
    keeps those two in its own arrays, next to its other per-frame state).

    Snaps are given or derived, never mixed. A recording's ``snap`` events
    are used as they are (``derived`` false). Until the first of them, each
    release is asked whether it snaps by the connector mechanism
    (:mod:`.joins`; ``derived`` true): so a recording that logs no snaps
    still has its joins. When a snap event comes after joins were derived,
    those are withdrawn (moved to ``withdrawn``, the sub-assemblies rebuilt
    from the given snaps alone) and no join is derived any more; the
    attributes of the frames before stay as they were computed (the online
    recogniser has given them out already).
    """

    def __init__(self, header: Header, thresholds):
        self.th = thresholds
        self.geo = Geometry(header)
        H = len(header.hands)
        self.H = H
        # updated in place by the kernels: held derived from grips, and for the
        # batch form Moving's hysteresis state and the object each hand acts on
        self.moving = np.zeros(H, np.bool_)
        self.acted = np.full(H, -1, np.int64)
        self.derived_held = np.full(H, -1, np.int64)
        self.prev_grip = np.zeros(H, np.int64)
        self.asm = Assemblies(len(header.objects))
        self.pairs = PairStage(self.geo, self.th, self.asm, H)
        self.snaps: list[dict] = []
        self.withdrawn: list[dict] = []
        self.given_snaps = False          # a snap event has been seen: derive no more
        self.joins = JoinDeriver(header, self.th)
        # the frame before, for releases: grip, held, object poses, connectable
        self.before = ((0,) * H, (-1,) * H, None, None, None)
        self.frame_index = 0

    @property
    def derived_snaps(self) -> int:
        """How many of the snaps were derived from the connector mechanism."""
        return sum(1 for s in self.snaps if s["derived"])

    def frame_done(self, t, frame, events, released, obj_pos, obj_quat, connectable):
        """A frame's attributes are computed: its joins and events change the sub-assemblies.

        ``released`` are the (hand, part) pairs this frame lets go of
        (:func:`.joins.releases`); obj_pos, obj_quat and connectable are the
        frame before's (where the hands still held the parts). A frame with
        a snap event applies its events only; otherwise each release may
        snap (while no snap event has been seen), then the events apply.
        """
        if released and not self.given_snaps and not any(ev.get("type") == "snap" for ev in events):
            for _, part in released:
                self._derive(t, frame, part, obj_pos, obj_quat, connectable)
        if events:
            self.apply_events(t, frame, events)

    def _derive(self, t, frame, part, obj_pos, obj_quat, connectable):
        pair = self.joins.snap_for(self.asm.members(part), obj_pos, obj_quat, connectable)
        if pair is None:
            return
        a, b = pair
        self.asm.join(int(self.joins.owner[a]), int(self.joins.owner[b]))
        self.pairs.assemblies_changed()
        self.snaps.append({"t": float(t), "frame": int(frame),
                           "connectors": [self.joins.names[a], self.joins.names[b]], "derived": True})

    def apply_events(self, t, frame, events):
        """Apply one frame's events: a snap joins two sub-assemblies, a reset parts them all."""
        for ev in events:
            kind = ev.get("type")
            if kind == "snap":
                if not self.given_snaps:
                    self.given_snaps = True
                    if self.snaps:            # derived before the first given one: withdrawn
                        self.withdrawn, self.snaps = self.snaps, []
                        self.asm.reset()
                        self.pairs.assemblies_changed()
                cs = ev.get("connectors") or []
                idx = [self.geo.conn_index.get(c) for c in cs]
                if len(idx) == 2 and None not in idx:
                    self.asm.join(idx[0][0], idx[1][0])
                    self.pairs.assemblies_changed()
                self.snaps.append({"t": float(t), "frame": int(frame), "connectors": list(cs),
                                   "derived": False})
            elif kind == "reset":
                self.asm.reset()
                self.pairs.assemblies_changed()
