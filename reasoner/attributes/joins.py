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
  and ``epsilon_cos`` (:func:`~vrdemo.reasoner.geometry.connector_test`,
  the test the spec's derived ``connectable`` is).

The nearest such pair snaps (:meth:`JoinDeriver.snap_for`). The attribute
engine (:class:`~.engine.AttributeEngine`) asks at every release, in the
batch and the streaming form alike, and joins the two sub-assemblies after
that frame exactly as a given snap event would.
"""
from __future__ import annotations

import numpy as np

from ..geometry import connector_test, connector_world
from ..records import Header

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
    thresholds : dict
        The rules' thresholds (``epsilon_d``, ``epsilon_cos``).
    """

    def __init__(self, header: Header, thresholds: dict):
        self.eps_d = float(thresholds["epsilon_d"])
        self.eps_cos = float(thresholds["epsilon_cos"])
        owner, local, self.names, self.index = [], [], [], {}
        for i, o in enumerate(header.objects):
            for j, c in enumerate(o.connectors):
                self.index[(i, j)] = len(owner)
                owner.append(i)
                local.append((c.pos, c.forward, c.up))
                self.names.append(f"{o.id}.{c.id}")
        self.owner = np.array(owner, np.int64)
        self.local = np.array(local, float).reshape(-1, 3, 3)       # (C, pos/forward/up, xyz)

    def _world(self, idx, obj_pos, obj_quat):
        o = self.owner[idx]
        return connector_world(obj_pos[o], obj_quat[o], self.local[idx, 0], self.local[idx, 1],
                               self.local[idx, 2])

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
        inside = np.isin(self.owner, np.asarray(members, np.int64))
        if connectable is not None:
            pairs = []
            for a, b in connectable:
                ia, ib = self.index.get(tuple(a)), self.index.get(tuple(b))
                if ia is None or ib is None or inside[ia] == inside[ib]:
                    continue
                pairs.append((ia, ib) if inside[ia] else (ib, ia))
            if not pairs:
                return None
            a_idx, b_idx = np.array(pairs, np.int64).T
            ok = np.ones(len(pairs), bool)
        else:
            a_side, b_side = np.flatnonzero(inside), np.flatnonzero(~inside)
            if not len(a_side) or not len(b_side):
                return None
            a_idx, b_idx = np.repeat(a_side, len(b_side)), np.tile(b_side, len(a_side))
        pa, fa, ua = self._world(a_idx, obj_pos, obj_quat)
        pb, fb, ub = self._world(b_idx, obj_pos, obj_quat)
        if connectable is None:
            ok = np.atleast_1d(connector_test(pa, pb, fa, fb, ua, ub, epsilon_d=self.eps_d,
                                              epsilon_cos=self.eps_cos))
        if not ok.any():
            return None
        dist = np.where(ok, np.linalg.norm(pa - pb, axis=-1), np.inf)
        k = int(np.argmin(dist))
        return int(a_idx[k]), int(b_idx[k])
