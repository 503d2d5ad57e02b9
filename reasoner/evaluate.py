"""Scores of recognised activities against ground truth.

Frame labels are sequences with one entry per frame: an activity name
(``str``) or ``None`` (no activity). Three kinds of score are computed:

* a frame-level confusion matrix (:func:`confusion`), shown like table 5 of
  the paper (rows are the actual activity, in % per row), with accuracy,
  the paper's "average correct rate" (:attr:`Confusion.mean_row_accuracy`)
  and precision / recall / F1 per class;
* segment-level scores as used in action segmentation (Lea et al. 2017,
  "Temporal Convolutional Networks for Action Segmentation and Detection";
  the evaluation script of MS-TCN): the Edit score (:func:`edit_score`) and
  F1@k (:func:`f1_at_overlap`);
* :func:`evaluate_channels`, which combines the hand channels ("left",
  "right", "both") of one recording into a :class:`Report`.

Percentages are on a 0-100 scale everywhere except in
:meth:`Confusion.per_class`, which returns scikit-learn's fractions (0-1).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Hashable, Iterable, Mapping, NamedTuple, Sequence

import numpy as np

__all__ = [
    "ACTIVITY_ORDER", "DISPLAY_NAMES", "NONE_NAME", "CHANNELS", "OVERLAPS",
    "order_labels", "display_name",
    "Confusion", "ClassScores", "confusion",
    "segments_of", "edit_score", "f1_counts", "f1_at_overlap",
    "SegmentScores", "Report", "evaluate_channels",
]

#: The activities in the order of the paper's table 5 (names as in the rules).
ACTIVITY_ORDER: tuple[str, ...] = (
    "Reach", "Take", "Release", "Idle", "Approach", "Revolve", "PinInHole")

#: Names the paper uses where they differ from the rule names.
DISPLAY_NAMES: dict[str, str] = {"Take": "Grasp", "PinInHole": "Pin-in-hole"}

#: How the "no activity" class (``None``) is shown.
NONE_NAME = "(none)"

#: The channels, in report order; other channel names follow alphabetically.
CHANNELS: tuple[str, ...] = ("left", "right", "both")

#: The IoU thresholds of F1@{10,25,50}.
OVERLAPS: tuple[float, ...] = (0.10, 0.25, 0.50)


# ---------------------------------------------------------------- labels

def order_labels(labels: Iterable[str | None],
                 order: Sequence[str] = ACTIVITY_ORDER) -> list[str | None]:
    """Distinct labels sorted for display.

    Labels listed in `order` come first in that order, the others follow
    alphabetically, and ``None`` (if present) comes last.

    Parameters
    ----------
    labels : iterable of str or None
        Labels, repeats allowed.
    order : sequence of str, optional
        Preferred order, by default the paper's (:data:`ACTIVITY_ORDER`).

    Returns
    -------
    list of str or None

    Examples
    --------
    >>> order_labels(["Zoom", None, "Take", "Reach", "Apple", "Take"])
    ['Reach', 'Take', 'Apple', 'Zoom', None]
    """
    present = set(labels)
    rank = {name: i for i, name in enumerate(order)}
    named = [x for x in present if x is not None]
    first = sorted((x for x in named if x in rank), key=rank.__getitem__)
    rest = sorted(x for x in named if x not in rank)
    return first + rest + ([None] if None in present else [])


def display_name(label: str | None,
                 names: Mapping[str, str] | None = None) -> str:
    """The name shown for `label`.

    Parameters
    ----------
    label : str or None
    names : mapping, optional
        Display names; by default the paper's (:data:`DISPLAY_NAMES`).
        Pass ``{}`` to show the labels as they are.

    Examples
    --------
    >>> display_name("Take"), display_name("Take", {}), display_name(None)
    ('Grasp', 'Take', '(none)')
    """
    if label is None:
        return NONE_NAME
    names = DISPLAY_NAMES if names is None else names
    return names.get(label, label)


def _letters(n: int) -> list[str]:
    """Short codes a, b, ..., z, aa, ab, ... for `n` classes."""
    out = []
    for i in range(n):
        code, i = "", i + 1
        while i:
            i, r = divmod(i - 1, 26)
            code = chr(ord("a") + r) + code
        out.append(code)
    return out


def _fmt_pct(x: float) -> str:
    return "0" if x == 0 else f"{x:.1f}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]],
           left: int = 1) -> list[str]:
    """Plain-text table: the first `left` columns left-aligned, the rest right."""
    cols = list(zip(header, *rows)) if rows else [(h,) for h in header]
    widths = [max(len(c) for c in col) for col in cols]

    def line(cells):
        return "  ".join(c.ljust(w) if j < left else c.rjust(w)
                         for j, (c, w) in enumerate(zip(cells, widths))).rstrip()
    return [line(header)] + [line(r) for r in rows]


# ---------------------------------------------------------------- confusion

class ClassScores(NamedTuple):
    """Frame-level scores of one class; precision, recall and f1 in 0-1."""
    precision: float
    recall: float
    f1: float
    support: int


@dataclass(frozen=True)
class Confusion:
    """A confusion matrix over frames: rows are the truth, columns the prediction.

    Attributes
    ----------
    labels : tuple of str or None
        The classes, in row/column order; ``None`` is "no activity".
    counts : numpy.ndarray
        ``(n, n)`` int64 frame counts, ``counts[i, j]`` frames of truth
        ``labels[i]`` predicted as ``labels[j]``.
    names : mapping, optional
        Display names (``None``: the paper's, :data:`DISPLAY_NAMES`).
    """
    labels: tuple
    counts: np.ndarray
    names: Mapping[str, str] | None = field(default=None, compare=False)

    def __post_init__(self):
        counts = np.asarray(self.counts, dtype=np.int64)
        n = len(self.labels)
        if counts.shape != (n, n):
            raise ValueError(f"counts has shape {counts.shape}, expected ({n}, {n})")
        if len(set(self.labels)) != n:
            raise ValueError(f"labels are not distinct: {self.labels!r}")
        if (counts < 0).any():
            raise ValueError("counts must not be negative")
        object.__setattr__(self, "labels", tuple(self.labels))
        object.__setattr__(self, "counts", counts)

    @property
    def display_names(self) -> list[str]:
        """The shown name of every label, in order."""
        return [display_name(x, self.names) for x in self.labels]

    @property
    def total(self) -> int:
        """Number of frames counted."""
        return int(self.counts.sum())

    @property
    def support(self) -> np.ndarray:
        """Frames per actual class (row sums)."""
        return self.counts.sum(axis=1)

    def percent(self) -> np.ndarray:
        """Rows in % of their sum (each row sums to 100; empty rows are zero).

        Examples
        --------
        >>> c = confusion(["a", "a", "a", "b"], ["a", "a", "b", "b"])
        >>> c.percent().round(1).tolist()
        [[66.7, 33.3], [0.0, 100.0]]
        """
        rows = self.support.astype(float)[:, None]
        out = np.zeros(self.counts.shape, dtype=float)
        np.divide(self.counts * 100.0, rows, out=out, where=rows > 0)
        return out

    @property
    def accuracy(self) -> float:
        """Frames on the diagonal, in % of all frames (0 when there are none)."""
        total = self.total
        return 100.0 * np.trace(self.counts) / total if total else 0.0

    @property
    def mean_row_accuracy(self) -> float:
        """Mean of the diagonal of :meth:`percent` over the activities that
        occur in the truth: the paper's "average correct rate" (0 when empty).

        The ``None`` row is left out: :func:`evaluate_channels` drops frames
        where truth and prediction are both ``None``, so its diagonal is 0 by
        construction there.
        """
        present = (self.support > 0) & np.array(
            [x is not None for x in self.labels], dtype=bool)
        if not present.any():
            return 0.0
        return float(np.diag(self.percent())[present].mean())

    def per_class(self) -> dict:
        """Precision, recall, F1 (0-1) and support of every class.

        Computed with scikit-learn's ``precision_recall_fscore_support``
        (``zero_division=0``) on the frames behind :attr:`counts`.

        Returns
        -------
        dict
            label -> :class:`ClassScores`, in the order of :attr:`labels`.

        Examples
        --------
        >>> c = confusion(["a", "a", "b", "b"], ["a", "b", "b", "b"])
        >>> s = c.per_class()["b"]
        >>> round(s.precision, 3), s.recall, s.support
        (0.667, 1.0, 2)
        """
        from sklearn.metrics import precision_recall_fscore_support

        n = len(self.labels)
        if self.total == 0:
            return {x: ClassScores(0.0, 0.0, 0.0, 0) for x in self.labels}
        flat = self.counts.ravel()
        cells = np.repeat(np.arange(n * n), flat)
        y_true, y_pred = np.divmod(cells, n)
        p, r, f, s = precision_recall_fscore_support(
            y_true, y_pred, labels=np.arange(n), zero_division=0)
        return {x: ClassScores(float(p[i]), float(r[i]), float(f[i]), int(s[i]))
                for i, x in enumerate(self.labels)}

    def to_text(self, percent: bool = True) -> str:
        """The matrix as text, laid out like table 5 of the paper.

        A legend line (``a = Reach, b = Grasp, ...``), a header row of the
        letters of the inferred activities, then one row per actual activity.

        Parameters
        ----------
        percent : bool
            Rows in % (default) or frame counts.

        Examples
        --------
        >>> print(confusion(["Reach", "Take"], ["Reach", "Reach"]).to_text())
        a = Reach, b = Grasp
              a     b
        a 100.0     0
        b 100.0     0
        """
        if not self.labels:
            return "(no frames)"
        codes = _letters(len(self.labels))
        legend = ", ".join(f"{c} = {n}" for c, n in zip(codes, self.display_names))
        values = self.percent() if percent else self.counts
        cell = _fmt_pct if percent else (lambda v: str(int(v)))
        rows = [[c] + [cell(v) for v in row] for c, row in zip(codes, values)]
        header = [""] + codes
        first = max(len(c) for c in codes)
        width = max(len(c) for r in [header] + rows for c in r[1:])
        lines = [" ".join([r[0].ljust(first)] + [c.rjust(width) for c in r[1:]])
                 for r in [header] + rows]
        return "\n".join([legend] + lines)

    def to_dict(self) -> dict:
        """JSON-safe form (``None`` labels stay ``None``, i.e. JSON null)."""
        return {
            "labels": list(self.labels),
            "names": self.display_names,
            "counts": self.counts.tolist(),
            "percent": self.percent().tolist(),
            "total": self.total,
            "accuracy": float(self.accuracy),
            "mean_row_accuracy": float(self.mean_row_accuracy),
            "per_class": [
                {"label": x, "name": display_name(x, self.names), **s._asdict()}
                for x, s in self.per_class().items()],
        }


def confusion(truth: Sequence[str | None], pred: Sequence[str | None],
              labels: Sequence[str | None] | None = None, *,
              order: Sequence[str] = ACTIVITY_ORDER,
              names: Mapping[str, str] | None = None) -> Confusion:
    """Frame-level confusion matrix (scikit-learn's ``confusion_matrix``).

    ``None`` ("no activity") is a class of its own, shown as ``(none)``; it
    gets a row and column only if it occurs (or is listed in `labels`).

    Parameters
    ----------
    truth, pred : sequence of str or None
        One label per frame, same length.
    labels : sequence of str or None, optional
        Classes in the order wanted. Labels that occur but are not listed are
        appended (in the default order), so no frame is dropped.
    order : sequence of str, optional
        Default order (see :func:`order_labels`) when `labels` is not given.
    names : mapping, optional
        Display names, by default the paper's (:data:`DISPLAY_NAMES`).

    Returns
    -------
    Confusion

    Raises
    ------
    ValueError
        If `truth` and `pred` differ in length.

    Examples
    --------
    >>> c = confusion(["Reach", "Reach", None], ["Reach", "Take", None])
    >>> c.labels, c.counts.tolist()
    (('Reach', 'Take', None), [[1, 1, 0], [0, 0, 0], [0, 0, 1]])
    """
    from sklearn.metrics import confusion_matrix

    truth, pred = list(truth), list(pred)
    if len(truth) != len(pred):
        raise ValueError(f"truth has {len(truth)} frames, prediction {len(pred)}")
    seen = order_labels(truth + pred, order)
    if labels is None:
        classes = seen
    else:
        classes = list(labels)
        if len(set(classes)) != len(classes):
            raise ValueError(f"labels are not distinct: {classes!r}")
        listed = set(classes)
        classes += [x for x in seen if x not in listed]
    if not truth:
        counts = np.zeros((len(classes), len(classes)), dtype=np.int64)
    else:
        index = {x: i for i, x in enumerate(classes)}
        y_true = np.fromiter((index[x] for x in truth), dtype=np.int64, count=len(truth))
        y_pred = np.fromiter((index[x] for x in pred), dtype=np.int64, count=len(pred))
        with warnings.catch_warnings():
            # scikit-learn warns about a single label even when all are passed
            warnings.filterwarnings("ignore", "A single label", UserWarning)
            counts = confusion_matrix(y_true, y_pred, labels=np.arange(len(classes)))
    return Confusion(tuple(classes), counts, names)


# ---------------------------------------------------------------- segments

def segments_of(labels: Sequence[Hashable],
                background: Iterable[Hashable] = ()) -> list[tuple]:
    """Runs of equal labels as ``(label, start, end_exclusive)``.

    Parameters
    ----------
    labels : sequence
        One label per frame.
    background : iterable, optional
        Labels whose runs are left out (the scores pass ``(None,)``).

    Examples
    --------
    >>> segments_of(["a", "a", None, "b"])
    [('a', 0, 2), (None, 2, 3), ('b', 3, 4)]
    >>> segments_of(["a", "a", None, "b"], background=[None])
    [('a', 0, 2), ('b', 3, 4)]
    """
    bg = set(background)
    out = []
    start = 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            if labels[start] not in bg:
                out.append((labels[start], start, i))
            start = i
    return out


def _levenshtein(a: Sequence, b: Sequence) -> int:
    prev = list(range(len(b) + 1))
    for i, x in enumerate(a, 1):
        cur = [i]
        for j, y in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (x != y)))
        prev = cur
    return prev[-1]


def edit_score(truth: Sequence, pred: Sequence,
               background: Iterable[Hashable] = (None,)) -> float:
    """Segmental edit score (Lea et al. 2017), 0-100.

    ``(1 - d / max(m, n)) * 100`` with ``d`` the Levenshtein distance between
    the sequences of run labels (background runs left out) of length ``m``
    and ``n``. Two sequences without segments score 100.

    Examples
    --------
    >>> edit_score(list("aabbcc"), list("abc"))
    100.0
    >>> edit_score(list("aabbcc"), list("aaxbcc"))
    75.0
    """
    t = [s[0] for s in segments_of(truth, background)]
    p = [s[0] for s in segments_of(pred, background)]
    longest = max(len(t), len(p))
    if longest == 0:
        return 100.0
    return (1.0 - _levenshtein(t, p) / longest) * 100.0


def f1_counts(truth: Sequence, pred: Sequence, k: float,
              background: Iterable[Hashable] = (None,)) -> tuple[int, int, int]:
    """True positives, false positives and false negatives of segments at IoU `k`.

    Each predicted segment, in time order, is matched to the unused truth
    segment of the same label with the highest IoU; it is a true positive if
    that IoU is at least `k` (the truth segment is then used), otherwise a
    false positive. Unmatched truth segments are false negatives. (MS-TCN's
    script takes the best truth segment whether used or not; the two differ
    only when a prediction reaches IoU `k` with two truth segments of its
    label, which cannot happen for ``k >= 0.5``.)

    Examples
    --------
    >>> f1_counts(list("aaaabbbb"), list("aaaaaaab"), 0.5)
    (1, 1, 1)
    """
    bg = tuple(background)
    ts = segments_of(truth, bg)
    ps = segments_of(pred, bg)
    used = [False] * len(ts)
    tp = fp = 0
    for label, s, e in ps:
        best, best_iou = -1, -1.0
        for j, (tl, ts_, te) in enumerate(ts):
            if used[j] or tl != label:
                continue
            inter = min(e, te) - max(s, ts_)
            if inter <= 0:
                continue
            iou = inter / (max(e, te) - min(s, ts_))
            if iou > best_iou:
                best, best_iou = j, iou
        if best >= 0 and best_iou >= k:
            tp += 1
            used[best] = True
        else:
            fp += 1
    return tp, fp, len(ts) - tp


def _f1(tp: int, fp: int, fn: int) -> float:
    """F1 in %, 100 when there is nothing to find and nothing found."""
    if tp + fp + fn == 0:
        return 100.0
    if tp == 0:
        return 0.0
    precision, recall = tp / (tp + fp), tp / (tp + fn)
    return 200.0 * precision * recall / (precision + recall)


def f1_at_overlap(truth: Sequence, pred: Sequence, k: float,
                  background: Iterable[Hashable] = (None,)) -> float:
    """Segmental F1@k (Lea et al. 2017; MS-TCN), 0-100.

    Matching as in :func:`f1_counts`. Two sequences without segments score
    100.

    Parameters
    ----------
    truth, pred : sequence
        One label per frame.
    k : float
        IoU threshold in (0, 1], e.g. 0.10, 0.25, 0.50.
    background : iterable, optional
        Labels left out, by default ``None``.

    Examples
    --------
    >>> f1_at_overlap(list("aaaabbbb"), list("aaaaaaab"), 0.5)
    50.0
    >>> f1_at_overlap(list("aaaabbbb"), list("aaaaaaab"), 0.25)
    100.0
    """
    if not 0 < k <= 1:
        raise ValueError(f"overlap must be in (0, 1], got {k}")
    return _f1(*f1_counts(truth, pred, k, background))


# ---------------------------------------------------------------- channels

@dataclass(frozen=True)
class SegmentScores:
    """Segment-level scores of one channel (or of all, for the overall row).

    ``edit`` is ``None`` for the overall row when no channel has segments;
    ``f1`` maps each overlap in :data:`OVERLAPS` to F1 in %, ``counts`` to
    its ``(tp, fp, fn)``.
    """
    truth_segments: int
    pred_segments: int
    edit: float | None
    f1: dict
    counts: dict

    def to_dict(self) -> dict:
        return {
            "truth_segments": self.truth_segments,
            "pred_segments": self.pred_segments,
            "edit": self.edit,
            "f1": {f"{round(k * 100)}": v for k, v in self.f1.items()},
            "counts": {f"{round(k * 100)}": dict(zip(("tp", "fp", "fn"), c))
                       for k, c in self.counts.items()},
        }


@dataclass(frozen=True)
class Report:
    """Scores of one recording over its channels (see :func:`evaluate_channels`).

    Attributes
    ----------
    confusion : Confusion
        Over the frames of all channels, leaving out frames where truth and
        prediction are both ``None``.
    frames : dict
        channel -> number of frames.
    left_out : dict
        channel -> frames left out of the confusion (both ``None``).
    segments : dict
        channel -> :class:`SegmentScores`.
    overall : SegmentScores
        F1 from the summed counts of all channels; Edit the mean over the
        channels that have segments in truth or prediction.
    notes : list of str
        Anything the caller should know (e.g. a channel only on one side).
    """
    confusion: Confusion
    frames: dict
    left_out: dict
    segments: dict
    overall: SegmentScores
    notes: list = field(default_factory=list)

    def to_text(self) -> str:
        """The report as plain text: confusion in %, per-class scores, segment scores."""
        c = self.confusion
        total_left = sum(self.left_out.values())
        out = [f"Frames: {c.total} scored, {total_left} left out "
               f"(no activity in truth and prediction), channels: "
               + ", ".join(f"{ch} {n}" for ch, n in self.frames.items()),
               "",
               "Confusion matrix (% per actual activity, rows actual, columns inferred)",
               c.to_text(percent=True),
               "",
               f"Accuracy {c.accuracy:.1f} %, average correct rate "
               f"{c.mean_row_accuracy:.1f} %",
               ""]
        rows = [[display_name(x, c.names), f"{s.precision * 100:.1f}",
                 f"{s.recall * 100:.1f}", f"{s.f1 * 100:.1f}", str(s.support)]
                for x, s in c.per_class().items()]
        out += _table(["Activity", "Precision %", "Recall %", "F1 %", "Frames"], rows)
        out.append("")

        def srow(name, s):
            edit = "-" if s.edit is None else f"{s.edit:.1f}"
            return [name, str(s.truth_segments), str(s.pred_segments), edit] + [
                f"{s.f1[k]:.1f}" for k in OVERLAPS]
        header = ["Channel", "Truth seg.", "Pred. seg.", "Edit"] + [
            f"F1@{round(k * 100)}" for k in OVERLAPS]
        rows = [srow(ch, s) for ch, s in self.segments.items()]
        rows.append(srow("overall", self.overall))
        out += _table(header, rows)
        if self.notes:
            out += [""] + [f"Note: {n}" for n in self.notes]
        return "\n".join(out)

    def to_dict(self) -> dict:
        """JSON-safe form of the report."""
        return {
            "confusion": self.confusion.to_dict(),
            "frames": dict(self.frames),
            "left_out": dict(self.left_out),
            "segments": {ch: s.to_dict() for ch, s in self.segments.items()},
            "overall": self.overall.to_dict(),
            "notes": list(self.notes),
        }


def _segment_scores(truth: Sequence, pred: Sequence, starts: Sequence[int] = ()) -> SegmentScores:
    """Scores of one channel; ``starts`` are frames where another recording begins.

    Each recording is scored on its own (a segment never runs from one file
    into the next): counts add up, Edit is the mean over the recordings.
    """
    cuts = [0] + [c for c in sorted(set(starts)) if 0 < c < len(truth)] + [len(truth)]
    if len(cuts) > 2:
        parts = [_segment_scores(truth[a:b], pred[a:b]) for a, b in zip(cuts[:-1], cuts[1:])]
        counts = {k: tuple(sum(p.counts[k][i] for p in parts) for i in range(3)) for k in OVERLAPS}
        edits = [p.edit for p in parts if p.truth_segments or p.pred_segments]
        return SegmentScores(sum(p.truth_segments for p in parts), sum(p.pred_segments for p in parts),
                             float(np.mean(edits)) if edits else 100.0,
                             {k: _f1(*c) for k, c in counts.items()}, counts)
    counts = {k: f1_counts(truth, pred, k) for k in OVERLAPS}
    return SegmentScores(
        truth_segments=len(segments_of(truth, (None,))),
        pred_segments=len(segments_of(pred, (None,))),
        edit=edit_score(truth, pred),
        f1={k: _f1(*c) for k, c in counts.items()},
        counts=counts)


def evaluate_channels(truth: Mapping[str, Sequence[str | None]],
                      pred: Mapping[str, Sequence[str | None]],
                      aliases: Mapping[str, str] | None = None, *,
                      labels: Sequence[str | None] | None = None,
                      order: Sequence[str] = ACTIVITY_ORDER,
                      names: Mapping[str, str] | None = None,
                      starts: Sequence[int] = ()) -> Report:
    """Score predicted frame labels of several channels against the truth.

    Parameters
    ----------
    truth, pred : mapping
        channel ("left", "right", "both", ...) -> one label per frame
        (str or ``None``). A channel on one side only is taken as all
        ``None`` on the other (and noted in :attr:`Report.notes`).
    aliases : mapping, optional
        Other name -> rule name, applied to both sides first (e.g.
        ``{"Grasp": "Take"}``).
    labels, order, names
        As in :func:`confusion`.
    starts : sequence of int, optional
        Frame indices where the next of several concatenated recordings
        begins: segment scores are computed per recording.

    Returns
    -------
    Report
        One confusion over the frames of all channels, leaving out frames
        where truth and prediction are both ``None`` (counted in
        :attr:`Report.left_out`); segment scores per channel and overall.

    Raises
    ------
    ValueError
        If a channel's truth and prediction differ in length.

    Examples
    --------
    >>> r = evaluate_channels({"left": ["Reach", "Reach", None]},
    ...                       {"left": ["Reach", "Grasp", None]},
    ...                       aliases={"Grasp": "Take"})
    >>> r.confusion.counts.tolist(), r.left_out
    ([[1, 1], [0, 0]], {'left': 1})
    """
    aliases = dict(aliases or {})
    rank = {c: i for i, c in enumerate(CHANNELS)}
    channels = sorted(set(truth) | set(pred),
                      key=lambda c: (rank.get(c, len(rank)), c))
    notes = []
    all_t: list = []
    all_p: list = []
    frames, left_out, segs = {}, {}, {}
    for ch in channels:
        t = truth.get(ch)
        p = pred.get(ch)
        if t is None or p is None:
            side = "truth" if t is None else "prediction"
            notes.append(f"channel {ch!r} has no {side}; taken as no activity")
            n = len(p if t is None else t)
            t = [None] * n if t is None else t
            p = [None] * n if p is None else p
        if len(t) != len(p):
            raise ValueError(f"channel {ch!r}: truth has {len(t)} frames, "
                             f"prediction {len(p)}")
        t = [aliases.get(x, x) if x is not None else None for x in t]
        p = [aliases.get(x, x) if x is not None else None for x in p]
        frames[ch] = len(t)
        keep = [i for i in range(len(t)) if t[i] is not None or p[i] is not None]
        left_out[ch] = len(t) - len(keep)
        all_t += [t[i] for i in keep]
        all_p += [p[i] for i in keep]
        segs[ch] = _segment_scores(t, p, starts)

    counts = {k: tuple(sum(s.counts[k][i] for s in segs.values()) for i in range(3))
              for k in OVERLAPS}
    with_segments = [s.edit for s in segs.values()
                     if s.truth_segments or s.pred_segments]
    overall = SegmentScores(
        truth_segments=sum(s.truth_segments for s in segs.values()),
        pred_segments=sum(s.pred_segments for s in segs.values()),
        edit=float(np.mean(with_segments)) if with_segments else None,
        f1={k: _f1(*c) for k, c in counts.items()},
        counts=counts)
    return Report(confusion(all_t, all_p, labels, order=order, names=names),
                  frames, left_out, segs, overall, notes)
