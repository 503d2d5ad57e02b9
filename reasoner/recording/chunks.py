"""Chunk assembly: decoded frames into checked, converted struct-of-arrays blocks.

A :class:`Batch` gathers the decoded frames of one chunk as flat lists;
:meth:`ChunkBuilder.finish` checks their numbers with numpy (finite,
quaternions not zero, grip 0 or 1, time strictly increasing, a complete
first frame), drops or raises on bad frames, normalises quaternions, carries
left-out object poses forward, converts Unity axes and builds the
:class:`~vrdemo.reasoner.records.Chunk`.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .. import kernels
from ..geometry import unity_quat_to_flu, unity_to_flu
from ..records import Chunk, Header, ReadReport
from .errors import BadField
from .names import HeaderNames
from .validate import validate_frame
from .values import QUAT_EPS

__all__ = ["Batch", "Columns", "ChunkBuilder", "concat_chunks"]


class Batch:
    """Per-chunk accumulators (lists), one entry (or flat run) per accepted line.

    ``lines`` (numbers), ``raw`` (the bytes, to explain a bad number), ``t``;
    the hands flat in header order: ``hpos``, ``hquat``, ``grip``. Object
    poses: the frames that give every object in header order go to
    ``full_rows``/``full_pos``/``full_quat`` (flat), the rest cell by cell
    (``cells`` holds ``row * O + object index``, ``cell_pos``,
    ``cell_quat``). Then a converted value per line: ``held``, ``contacts``,
    ``connectable``, ``events``, ``truth``.
    """

    __slots__ = ("lines", "raw", "t", "hpos", "hquat", "grip", "full_rows", "full_pos", "full_quat",
                 "cells", "cell_pos", "cell_quat", "held", "contacts", "connectable", "events", "truth")

    def __init__(self):
        for k in self.__slots__:
            setattr(self, k, [])

    def __len__(self):
        return len(self.t)


class Columns:
    """One chunk's frames as arrays, filled in file order: by :mod:`.scan`, or from a :class:`Batch`.

    At most ``cap`` rows, ``n`` of them filled: ``t``, ``hpos``, ``hquat``,
    ``grip``, the object poses given (``opos``, ``oquat``, as read, where
    ``given``; the others not set), ``line``, and a converted value per row
    in ``held``, ``contacts``, ``connectable``, ``events``, ``truth``.
    :meth:`raw` gives a row's line (to explain a bad number). ``lstart``,
    ``lend``, ``span`` and ``change`` are the scanner's working columns.
    """

    def __init__(self, H: int, O: int, cap: int):
        self.cap, self.n, self.H, self.O = cap, 0, H, O
        self.t = np.empty(cap)
        self.hpos, self.hquat, self.grip = np.empty((cap, H, 3)), np.empty((cap, H, 4)), np.empty((cap, H))
        self.opos, self.oquat = np.empty((cap, O, 3)), np.empty((cap, O, 4))
        self.given = np.empty((cap, O), dtype=bool)
        self.line = np.empty(cap, dtype=np.int64)
        self.lstart, self.lend = np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.int64)
        self.span = np.empty((cap, 5, 2), dtype=np.int64)
        self.change = np.empty((cap, 5), dtype=bool)
        self.held, self.contacts, self.connectable, self.events, self.truth = [], [], [], [], []
        self._sources: list = []          # (first row, the buffer its lines are in, or their list)

    def __len__(self):
        return self.n

    def raw(self, i: int) -> bytes:
        """The line of row ``i``."""
        for first, src in reversed(self._sources):
            if first <= i:
                return src[i - first] if isinstance(src, list) else src[int(self.lstart[i]):int(self.lend[i])]
        raise IndexError(i)

    def scanned(self, first: int, n: int, buf: bytes):
        """Rows ``first`` to ``n`` were read from ``buf`` (``lstart``/``lend`` say where)."""
        if n > first:
            self._sources.append((first, buf))
            self.n = n

    def take(self, b: Batch):
        """Add the frames of a batch (then empty it) after the rows so far."""
        m = len(b)
        if not m:
            return
        H, O, r = self.H, self.O, self.n
        s = slice(r, r + m)
        self.t[s] = b.t
        self.hpos[s] = np.array(b.hpos, dtype=np.float64).reshape(m, H, 3)
        self.hquat[s] = np.array(b.hquat, dtype=np.float64).reshape(m, H, 4)
        self.grip[s] = np.array(b.grip, dtype=np.float64).reshape(m, H)
        full_rows = np.array(b.full_rows, dtype=np.int64)
        cells = np.array(b.cells, dtype=np.int64)
        kernels.place_objects(full_rows, np.array(b.full_pos, dtype=np.float64).reshape(len(full_rows), O, 3),
                              np.array(b.full_quat, dtype=np.float64).reshape(len(full_rows), O, 4),
                              cells, np.array(b.cell_pos, dtype=np.float64).reshape(len(cells), 3),
                              np.array(b.cell_quat, dtype=np.float64).reshape(len(cells), 4),
                              self.opos[s], self.oquat[s], self.given[s])
        self.line[s] = b.lines
        self.held += b.held
        self.contacts += b.contacts
        self.connectable += b.connectable
        self.events += b.events
        self.truth += b.truth
        self._sources.append((r, b.raw))
        self.n = r + m
        b.__init__()


class ChunkBuilder:
    """Turns batches into chunks, keeping what carries from chunk to chunk.

    Parameters
    ----------
    header : Header
    names : HeaderNames
        Of ``header``.
    report : ReadReport
        ``report.frames`` counts the frames delivered.
    reject : callable
        ``reject(line, field, reason)`` for a bad frame: skip it or raise
        (see :class:`~.errors.BadFrames`).
    """

    def __init__(self, header: Header, names: HeaderNames, report: ReadReport,
                 reject: Callable[[int, str, str], None]):
        self.names = names
        self.report = report
        self.reject = reject
        self.H = len(header.hands)
        self.O = len(header.objects)
        self.unity = header.axes == "unity"
        self.last_t = -math.inf
        self.started = False                      # a frame was delivered
        self.carry_pos = np.full((self.O, 3), np.nan)
        self.carry_quat = np.full((self.O, 4), np.nan)

    def explain(self, raw: bytes, fallback: str) -> BadField:
        """The precise reason a line the numbers check rejected is wrong."""
        try:
            validate_frame(raw, self.names)
        except BadField as e:
            return e
        return BadField("", fallback)

    def finish(self, b: Columns) -> Chunk | None:
        """Check the numbers of a chunk's rows, drop or raise on bad frames, build the Chunk (None: no frame)."""
        n, O = b.n, self.O
        if n == 0:
            return None
        t, hpos, hquat, grip = b.t[:n], b.hpos[:n], b.hquat[:n], b.grip[:n]
        opos, oquat, given = b.opos[:n], b.oquat[:n], b.given[:n]

        # numbers: finite, quaternions not zero, grip 0/1 (objects: only the poses given; the
        # others are not set, and forward filled below)
        hn = np.sqrt(np.einsum("nhk,nhk->nh", hquat, hquat))
        flag = ~np.isfinite(t)
        flag |= ~np.isfinite(hpos).all(axis=(1, 2))
        flag |= ~(hn >= QUAT_EPS).all(axis=1)     # also catches NaN norms
        flag |= ~((grip == 0) | (grip == 1)).all(axis=1)
        mask = None if given.all() else given
        if mask is None:                          # every pose given (the norms: as the cells' below)
            fn = np.sqrt(np.einsum("nok,nok->no", oquat, oquat))
            flag |= ~(np.isfinite(opos).all(axis=2) & (fn >= QUAT_EPS)).all(axis=1)
            with np.errstate(divide="ignore", invalid="ignore"):     # bad frames are dropped below
                oquat /= fn[..., None]
        else:
            cells = np.flatnonzero(given)
            cell_pos, cell_quat = opos.reshape(-1, 3)[cells], oquat.reshape(-1, 4)[cells]
            cn = np.sqrt(np.einsum("nk,nk->n", cell_quat, cell_quat))
            flag[cells[~(np.isfinite(cell_pos).all(axis=1) & (cn >= QUAT_EPS))] // max(O, 1)] = True
            with np.errstate(divide="ignore", invalid="ignore"):
                oquat.reshape(-1, 4)[cells] = cell_quat / cn[:, None]

        # time strictly increasing, first frame complete ----------------------
        simple = (not flag.any() and t[0] > self.last_t and bool(np.all(np.diff(t) > 0))
                  and (self.started or mask is None or bool(mask[0].all())))
        lines, held, contacts, connectable, events, truth = (b.line[:n], b.held, b.contacts, b.connectable,
                                                             b.events, b.truth)
        if simple:
            self.last_t = float(t[-1])
            self.started = True
        else:
            keep = self._keep(b, flag, t, mask)
            if not keep.any():
                return None
            if not keep.all():
                idx = np.flatnonzero(keep)
                t, hpos, hquat, grip = t[keep], hpos[keep], hquat[keep], grip[keep]
                opos, oquat, hn, lines = opos[keep], oquat[keep], hn[keep], lines[keep]
                if mask is not None:
                    mask = mask[keep]
                pick = lambda xs: [xs[k] for k in idx]  # noqa: E731
                held, contacts, connectable = pick(held), pick(contacts), pick(connectable)
                events, truth = pick(events), pick(truth)
                n = len(t)

        # normalise, forward fill, convert axes --------------------------------
        if mask is not None and not mask.all():
            kernels.forward_fill(opos, oquat, mask, self.carry_pos, self.carry_quat)
        hpos, hquat, opos, oquat = self._delivered(hpos, hquat / hn[..., None], opos, oquat)
        return Chunk(line=np.array(lines, dtype=np.int64), t=np.array(t, dtype=np.float64),
                     hand_pos=np.ascontiguousarray(hpos), hand_quat=np.ascontiguousarray(hquat),
                     grip=grip.astype(np.int8),
                     obj_pos=np.ascontiguousarray(opos), obj_quat=np.ascontiguousarray(oquat),
                     held=held, contacts=contacts, connectable=connectable, events=events, truth=truth)

    def _delivered(self, hpos, hquat, opos, oquat):
        """Rows about to be delivered (quaternions normalised, every pose filled): the last carried to
        the next chunk, the axes converted, counted in the report."""
        if self.O:
            self.carry_pos = opos[-1].copy()
            self.carry_quat = oquat[-1].copy()
        if self.unity:
            hpos, opos = unity_to_flu(hpos), unity_to_flu(opos)
            hquat, oquat = unity_quat_to_flu(hquat), unity_quat_to_flu(oquat)
        self.report.frames += len(hpos)
        return hpos, hquat, opos, oquat

    def finish_one(self, b: Batch):
        """The one frame of a batch of one line, as :meth:`finish` makes it, without the columns.

        A live session reads a line at a time, where the columns' set-up is
        most of the cost. This takes only a frame with nothing to say about it:
        numbers finite, quaternions not zero, grips 0 or 1, time after the
        frame before, the first frame complete. For anything else it returns
        None and leaves everything as it was, and :meth:`finish` (of the same
        batch, through the columns) says what is wrong. The values are
        :meth:`finish`'s, bit for bit (tests/test_recording_lines.py): the same
        numpy operations on one row. Returns ``(t, hand_pos, hand_quat, grip,
        obj_pos, obj_quat)`` of the frame (arrays of one frame, not of a chunk).
        """
        H, O = self.H, self.O
        t = b.t[0]
        grip = b.grip
        if not t > self.last_t or not math.isfinite(t) or not all(g == 0 or g == 1 for g in grip):
            return None
        hpos = np.array(b.hpos, dtype=np.float64).reshape(1, H, 3)
        hquat = np.array(b.hquat, dtype=np.float64).reshape(1, H, 4)
        hn = np.sqrt(np.einsum("nhk,nhk->nh", hquat, hquat))
        if not (np.isfinite(hpos).all() and (hn >= QUAT_EPS).all()):
            return None
        if b.full_rows:                           # every object's pose given
            opos = np.array(b.full_pos, dtype=np.float64).reshape(1, O, 3)
            oquat = np.array(b.full_quat, dtype=np.float64).reshape(1, O, 4)
            fn = np.sqrt(np.einsum("nok,nok->no", oquat, oquat))
            if not (np.isfinite(opos).all() and (fn >= QUAT_EPS).all()):
                return None
            oquat /= fn[..., None]
        else:                                     # the others repeat the frame before's
            if not self.started:
                return None
            cells = b.cells
            cell_pos = np.array(b.cell_pos, dtype=np.float64).reshape(len(cells), 3)
            cell_quat = np.array(b.cell_quat, dtype=np.float64).reshape(len(cells), 4)
            cn = np.sqrt(np.einsum("nk,nk->n", cell_quat, cell_quat))
            if not (np.isfinite(cell_pos).all() and (cn >= QUAT_EPS).all()):
                return None
            opos, oquat = self.carry_pos.copy()[None], self.carry_quat.copy()[None]
            opos[0, cells] = cell_pos
            oquat[0, cells] = cell_quat / cn[:, None]
        self.last_t = float(t)
        self.started = True
        hpos, hquat, opos, oquat = self._delivered(hpos, hquat / hn[..., None], opos, oquat)
        return float(t), hpos[0], hquat[0], tuple([int(g) for g in grip]), opos[0], oquat[0]

    def _keep(self, b: Columns, flag: np.ndarray, t: np.ndarray, mask) -> np.ndarray:
        """Which frames of the chunk to keep, in file order; each bad one goes to ``reject``."""
        keep = np.ones(len(t), dtype=bool)
        lines = b.line.tolist()
        for i in range(len(t)):
            if flag[i]:
                e = self.explain(b.raw(i), "bad number")
                keep[i] = False
                self.reject(lines[i], e.field, e.reason)
            elif not t[i] > self.last_t:
                keep[i] = False
                self.reject(lines[i], "t", f"not strictly increasing ({float(t[i])!r} after {float(self.last_t)!r})")
            elif not self.started and mask is not None and not mask[i].all():
                keep[i] = False
                missing = [self.names.obj_ids[k] for k in np.flatnonzero(~mask[i])]
                self.reject(lines[i], "objects",
                            "the first frame must give every object of the header; missing "
                            + ", ".join(missing[:5]) + (" ..." if len(missing) > 5 else ""))
            else:
                self.last_t = float(t[i])
                self.started = True
        return keep


def concat_chunks(chunks: list[Chunk], header: Header) -> Chunk:
    """Join chunks into one (an empty chunk when there are none)."""
    H, O = len(header.hands), len(header.objects)
    if not chunks:
        return Chunk(line=np.zeros(0, np.int64), t=np.zeros(0), hand_pos=np.zeros((0, H, 3)),
                     hand_quat=np.zeros((0, H, 4)), grip=np.zeros((0, H), np.int8),
                     obj_pos=np.zeros((0, O, 3)), obj_quat=np.zeros((0, O, 4)),
                     held=[], contacts=[], connectable=[], events=[], truth=[])
    if len(chunks) == 1:
        return chunks[0]
    cat = lambda name: np.concatenate([getattr(c, name) for c in chunks])  # noqa: E731
    lst = lambda name: [x for c in chunks for x in getattr(c, name)]  # noqa: E731
    return Chunk(line=cat("line"), t=cat("t"), hand_pos=cat("hand_pos"), hand_quat=cat("hand_quat"),
                 grip=cat("grip"), obj_pos=cat("obj_pos"), obj_quat=cat("obj_quat"),
                 held=lst("held"), contacts=lst("contacts"), connectable=lst("connectable"),
                 events=lst("events"), truth=lst("truth"))
