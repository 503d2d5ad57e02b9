"""Joins derived from the connector mechanism, for recordings that log no snap events.

The paper's connector mechanism (section 3.2) joins two parts when a hand
lets go of one while a connector pair between them meets equations 1 and 2.
A recording's ``snap`` events say where that happened; an engine that does
not log them still leaves everything needed to see it, the way the spec
derives ``held``, ``contacts`` and ``connectable`` when they are absent:

- a *release*: a hand whose grip was closed on a part in the frame before
  is open in this one (:func:`releases`);
- a connectable pair: in the frame before the release (the last frame the
  hand held the part), a connector of the released part's sub-assembly and
  one of another sub-assembly (the part in the other hand, or any other
  part) are connectable: listed by the recording's ``connectable`` when it
  gives it, else meeting equations 1 and 2 with the rules' ``epsilon_d``
  and ``epsilon_cos``, computed as the derived Connect-flag is
  (:func:`.kernels.nearest_connectable`, the arithmetic of
  :func:`.kernels.pair_geometry`; :func:`~vrdemo.reasoner.geometry.connector_test`
  is its plain reference, and a test holds them to each other).

The nearest such pair snaps (:meth:`JoinDeriver.snap_for`). The attribute
engine (:class:`~.engine.AttributeEngine`) asks at every release, in the
batch and the streaming form alike, and joins the two sub-assemblies after
that frame exactly as a given snap event would.
"""
from __future__ import annotations

import numpy as np

from ..geometry import connector_world
from ..records import Header
from . import kernels

__all__ = ["JoinDeriver", "releases"]


def releases(prev_grip, prev_held, grip) -> list[tuple[int, int]]:
    """The (hand, part) pairs a frame releases: the grip closed on the part before, open now.

    >>> releases((1, 1), (4, 2), (1, 0))
    [(1, 2)]
    >>> releases((1, 0), (-1, -1), (0, 0))       # a closed hand that held nothing
    []
    """
    return [(h, int(p)) for h, (pg, p, g) in enumerate(zip(prev_grip, prev_held, grip))
            if pg and not g and p >= 0]


class JoinDeriver:
    """The connectors of a recording, flat, and the pair that snaps at a release.

    Parameters
    ----------
    header : Header
        The recording's objects and their connectors.
    thresholds : Thresholds
        The rules' thresholds (``epsilon_d``, ``epsilon_cos``).
    """

    def __init__(self, header: Header, thresholds):
        self.eps_d = float(thresholds.epsilon_d)
        self.eps_cos = float(thresholds.epsilon_cos)
        owner, local, self.names, self.index = [], [], [], {}
        for i, o in enumerate(header.objects):
            for j, c in enumerate(o.connectors):
                self.index[(i, j)] = len(owner)
                owner.append(i)
                local.append((c.pos, c.forward, c.up))
                self.names.append(f"{o.id}.{c.id}")
        self.owner = np.array(owner, np.int64)
        self.local = np.array(local, float).reshape(-1, 3, 3)       # (C, pos/forward/up, xyz)
        self._out = np.empty(2, np.int64)

    def snap_for(self, members, obj_pos, obj_quat, connectable=None) -> tuple[int, int] | None:
        """The connector pair that snaps when the sub-assembly ``members`` is let go, or None.

        Parameters
        ----------
        members : sequence of int
            The objects of the released part's sub-assembly.
        obj_pos, obj_quat : numpy.ndarray
            Every object's pose (O, 3) and (O, 4) in the frame before the release.
        connectable : frozenset or None
            That frame's ``connectable`` as the recording gives it
            (``((oi, ci), (oj, cj))`` pairs), or None: derive it.

        Returns
        -------
        tuple of int or None
            Flat connector indices (the released sub-assembly's, the other's):
            the nearest connectable pair between ``members`` and any object
            outside them. Names are ``self.names[i]``, owners ``self.owner[i]``.
        """
        mine = set(members)
        if connectable is not None:
            pairs = []
            for a, b in connectable:
                ia, ib = self.index.get(tuple(a)), self.index.get(tuple(b))
                if ia is not None and ib is not None and (a[0] in mine) != (b[0] in mine):
                    pairs.append((ia, ib) if a[0] in mine else (ib, ia))
            if len(pairs) < 2:
                return pairs[0] if pairs else None
            pa, pb = self._centres([p[0] for p in pairs], obj_pos, obj_quat), \
                self._centres([p[1] for p in pairs], obj_pos, obj_quat)
            return pairs[int(np.argmin(np.linalg.norm(pa - pb, axis=-1)))]
        inside = np.array([o in mine for o in self.owner.tolist()], np.bool_)
        if inside.all() or not inside.any():
            return None
        kernels.nearest_connectable(np.ascontiguousarray(obj_pos, np.float64),
                                    kernels.object_axes(np.ascontiguousarray(obj_quat, np.float64)),
                                    self.owner, self.local, inside, self.eps_d, self.eps_cos, self._out)
        a, b = self._out.tolist()
        return None if a < 0 else (a, b)

    def _centres(self, idx, obj_pos, obj_quat):
        o = self.owner[idx]
        return connector_world(obj_pos[o], obj_quat[o], self.local[idx, 0], self.local[idx, 1],
                               self.local[idx, 2])[0]
