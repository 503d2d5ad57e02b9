"""How far the predicted boundaries of each activity lie from the truth's.

A *boundary* is where a channel's labels enter an activity (its *start*:
the first frame of a segment) or leave it (its *end*: the first frame after
the segment). Each boundary the truth has inside a recording (not at its
first frame or one past its last, which are the file's edges, not
transitions) is paired with the nearest predicted boundary of the same
activity and side (a true start with a predicted start) within a window of
frames: the *offset* is ``predicted - true`` in frames, negative when the
prediction is early. A true boundary with no predicted one within the window
is *missed* and has no offset (it is counted, not given a large number).

Boundaries are found per recording and per channel; the offsets are then
pooled per activity and channel kind ("hand" pools "left" and "right";
"both" is the two-hand channel): :func:`boundary_scores` gives one
:class:`BoundaryScores` per pair. The boundary bar is a median absolute
offset within :data:`BOUNDARY_BAR` frames for every activity, taken over
all its true boundaries with a missed one counting as beyond the window
(:func:`boundary_verdict`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Hashable, Iterable, Sequence

import numpy as np

from .segments_metrics import segments_of

__all__ = ["BOUNDARY_WINDOW", "BOUNDARY_BAR", "SIDES", "channel_kind", "boundaries_of",
           "boundary_offsets", "BoundaryScores", "boundary_scores", "boundary_verdict"]

#: How many frames either side of a true boundary a predicted one is looked for.
BOUNDARY_WINDOW: int = 30

#: The boundary bar: every activity's median absolute offset (missed boundaries beyond the window) within this many frames.
BOUNDARY_BAR: float = 3.0

#: The two sides of a segment, in report order.
SIDES: tuple[str, ...] = ("start", "end")


def channel_kind(channel: str) -> str:
    """The kind a channel is pooled into: ``"hand"`` for ``"left"`` and ``"right"``, else itself.

    >>> channel_kind("left"), channel_kind("right"), channel_kind("both")
    ('hand', 'hand', 'both')
    """
    return "hand" if channel in ("left", "right") else channel


def boundaries_of(labels: Sequence[Hashable],
                  background: Iterable[Hashable] = (None,)) -> dict[tuple, np.ndarray]:
    """The boundaries inside one recording's labels, per activity and side.

    Parameters
    ----------
    labels : sequence
        One label per frame of one recording.
    background : iterable, optional
        Labels that are no activity (their runs have no boundaries).

    Returns
    -------
    dict
        ``(label, side)`` -> sorted int array of frame positions: a start
        is the first frame of a segment, an end the first frame after it.
        The recording's edges (a segment starting at frame 0 or ending at
        its last frame) are left out.

    Examples
    --------
    >>> b = boundaries_of(["a", "a", None, "b", "b", "a"])
    >>> {k: v.tolist() for k, v in sorted(b.items())}
    {('a', 'end'): [2], ('a', 'start'): [5], ('b', 'end'): [5], ('b', 'start'): [3]}
    """
    n = len(labels)
    found: dict[tuple, list[int]] = {}
    for label, s, e in segments_of(labels, background):
        if s > 0:
            found.setdefault((label, "start"), []).append(s)
        if e < n:
            found.setdefault((label, "end"), []).append(e)
    return {k: np.asarray(v, dtype=np.int64) for k, v in found.items()}


def _nearest(true_pos: np.ndarray, pred_pos: np.ndarray, window: int) -> np.ndarray:
    """Signed offset from each true position to the nearest predicted one, NaN beyond `window`.

    Of two predicted positions equally far, the earlier is taken.
    """
    out = np.full(len(true_pos), np.nan)
    if len(pred_pos) == 0 or len(true_pos) == 0:
        return out
    i = np.searchsorted(pred_pos, true_pos)              # pred_pos[i-1] < t <= pred_pos[i]
    later = np.where(i < len(pred_pos), pred_pos[np.minimum(i, len(pred_pos) - 1)] - true_pos, np.inf)
    earlier = np.where(i > 0, pred_pos[np.maximum(i - 1, 0)] - true_pos, -np.inf)
    best = np.where(-earlier <= later, earlier, later)
    ok = np.abs(best) <= window
    out[ok] = best[ok]
    return out


def boundary_offsets(truth: Sequence[Hashable], pred: Sequence[Hashable],
                     window: int = BOUNDARY_WINDOW,
                     background: Iterable[Hashable] = (None,)) -> dict[tuple, tuple[np.ndarray, int, int]]:
    """Offsets of one recording's predicted boundaries from its true ones.

    Parameters
    ----------
    truth, pred : sequence
        One label per frame of one recording, of equal length.
    window : int, optional
        A true boundary without a predicted one within this many frames is missed.
    background : iterable, optional
        Labels that are no activity.

    Returns
    -------
    dict
        ``(label, side)`` -> ``(offsets, predicted, spurious)`` for every
        activity and side either labelling has a boundary of: ``offsets``
        has one float per true boundary (``predicted - true`` in frames,
        NaN where missed); ``predicted`` counts the predicted boundaries and
        ``spurious`` those with no true one within the window.

    Examples
    --------
    >>> o = boundary_offsets(list("aaabbb"), list("aabbbb"))
    >>> o[("a", "end")][0].tolist(), o[("b", "start")][0].tolist()
    ([-1.0], [-1.0])
    """
    if len(truth) != len(pred):
        raise ValueError(f"truth has {len(truth)} frames, prediction {len(pred)}")
    bg = tuple(background)
    tb, pb = boundaries_of(truth, bg), boundaries_of(pred, bg)
    empty = np.zeros(0, dtype=np.int64)
    out = {}
    for key in set(tb) | set(pb):
        t, p = tb.get(key, empty), pb.get(key, empty)
        spurious = int(np.isnan(_nearest(p, t, window)).sum())
        out[key] = (_nearest(t, p, window), len(p), spurious)
    return out


@dataclass(frozen=True)
class BoundaryScores:
    """The boundary offsets of one activity in one channel kind, pooled over recordings.

    Attributes
    ----------
    activity : str
        The activity's name.
    channel : str
        The channel kind: ``"hand"`` (left and right) or ``"both"``.
    truth : int
        True boundaries (starts and ends).
    matched : int
        Of them, those with a predicted boundary within the window.
    predicted : int
        Predicted boundaries (starts and ends).
    spurious : int
        Of them, those with no true boundary within the window.
    median_abs, median, p90_abs : float or None
        Median absolute offset, median signed offset (negative: early)
        and 90th percentile of the absolute offset, in frames, over the
        matched boundaries; ``None`` when none matched.
    median_start, median_end : float or None
        Median signed offset of the matched starts, and of the matched ends.
    truth_start, matched_start, truth_end, matched_end : int
        ``truth`` and ``matched`` of the starts alone, and of the ends.
    window : int
        The search window in frames.
    median_abs_all : float or None
        Median absolute offset over every true boundary, a missed one
        counting as beyond the window: what the bar judges (``None`` when
        half or more are missed, or there are none).
    """
    activity: str
    channel: str
    truth: int
    matched: int
    predicted: int
    spurious: int
    median_abs: float | None
    median: float | None
    p90_abs: float | None
    median_start: float | None
    median_end: float | None
    truth_start: int = 0
    matched_start: int = 0
    truth_end: int = 0
    matched_end: int = 0
    window: int = BOUNDARY_WINDOW
    median_abs_all: float | None = None

    @property
    def missed(self) -> int:
        """True boundaries with no predicted one within the window."""
        return self.truth - self.matched

    def within(self, bar: float = BOUNDARY_BAR) -> bool:
        """Whether the median absolute offset over every true boundary (a missed one counting
        as beyond the window) is within `bar` frames: more than half of them are matched
        within `bar`."""
        return self.median_abs_all is not None and self.median_abs_all <= bar

    def to_dict(self) -> dict:
        """JSON-safe form, with ``missed`` and ``within_bar`` (against :data:`BOUNDARY_BAR`)."""
        return {"activity": self.activity, "channel": self.channel, "truth": self.truth,
                "matched": self.matched, "missed": self.missed, "predicted": self.predicted,
                "spurious": self.spurious, "median_abs": self.median_abs, "median": self.median,
                "p90_abs": self.p90_abs, "median_start": self.median_start,
                "median_end": self.median_end, "truth_start": self.truth_start,
                "matched_start": self.matched_start, "truth_end": self.truth_end,
                "matched_end": self.matched_end, "window": self.window,
                "median_abs_all": self.median_abs_all, "within_bar": self.within()}


def _median(x: np.ndarray) -> float | None:
    return float(np.median(x)) if len(x) else None


def _median_all(offsets: np.ndarray) -> float | None:
    """Median absolute offset, a missed boundary (NaN) counting as infinitely far; None when that is."""
    m = _median(np.where(np.isnan(offsets), np.inf, np.abs(offsets)))
    return None if m is None or not np.isfinite(m) else m


def boundary_scores(parts: Iterable[tuple[str, Sequence, Sequence]],
                    order: Sequence[str] = (), window: int = BOUNDARY_WINDOW,
                    background: Iterable[Hashable] = (None,)) -> list[BoundaryScores]:
    """Boundary scores per activity and channel kind, pooled over parts.

    Parameters
    ----------
    parts : iterable of (channel, truth, pred)
        One recording's labels of one channel each (a segment never runs
        from one part into the next).
    order : sequence of str, optional
        Activities in report order (the rules' ``report_order``); others
        follow alphabetically.
    window : int, optional
        Search window in frames.
    background : iterable, optional
        Labels that are no activity.

    Returns
    -------
    list of BoundaryScores
        One per activity and channel kind with a true or predicted
        boundary: by activity in `order`, then channel kind ("hand" first).

    Examples
    --------
    >>> (s,) = boundary_scores([("left", list("..aaa..."), list("...aaa.."))], background=".")
    >>> s.activity, s.channel, s.truth, s.matched, s.median, s.median_abs
    ('a', 'hand', 2, 2, 1.0, 1.0)
    """
    bg = tuple(background)
    pooled: dict[tuple, list] = {}
    for channel, truth, pred in parts:
        kind = channel_kind(channel)
        for (label, side), (off, n_pred, spurious) in boundary_offsets(truth, pred, window, bg).items():
            entry = pooled.setdefault((label, kind), [{s: [] for s in SIDES}, 0, 0])
            entry[0][side].append(off)
            entry[1] += n_pred
            entry[2] += spurious
    rank = {name: i for i, name in enumerate(order)}
    kinds = {"hand": 0, "both": 1}
    out = []
    for (label, kind) in sorted(pooled, key=lambda k: (rank.get(k[0], len(rank)), str(k[0]),
                                                       kinds.get(k[1], 2), k[1])):
        sides, n_pred, spurious = pooled[(label, kind)]
        by_side = {s: np.concatenate(v) if v else np.zeros(0) for s, v in sides.items()}
        hits = {s: o[~np.isnan(o)] for s, o in by_side.items()}
        every = np.concatenate([by_side[s] for s in SIDES])
        hit = every[~np.isnan(every)]
        out.append(BoundaryScores(
            activity=label, channel=kind, truth=len(every), matched=len(hit),
            predicted=n_pred, spurious=spurious,
            median_abs=_median(np.abs(hit)), median=_median(hit),
            p90_abs=float(np.percentile(np.abs(hit), 90)) if len(hit) else None,
            median_start=_median(hits["start"]), median_end=_median(hits["end"]),
            truth_start=len(by_side["start"]), matched_start=len(hits["start"]),
            truth_end=len(by_side["end"]), matched_end=len(hits["end"]), window=window,
            median_abs_all=_median_all(every)))
    return out


def boundary_verdict(scores: Iterable[BoundaryScores], bar: float = BOUNDARY_BAR) -> tuple[bool, list[str]]:
    """The boundary bar over the activities the truth has boundaries of.

    Returns
    -------
    met : bool
        Every such activity's median absolute offset over all its true
        boundaries (missed ones counting as beyond the window) is within
        `bar` frames.
    failing : list of str
        ``"activity (channel)"`` of each that is not (none matched counts as not).

    Examples
    --------
    >>> boundary_verdict(boundary_scores([("both", list("..aaa..."), list("......aa"))], background="."))
    (False, ['a (both)'])
    """
    failing = [f"{s.activity} ({s.channel})" for s in scores if s.truth and not s.within(bar)]
    return not failing, failing
