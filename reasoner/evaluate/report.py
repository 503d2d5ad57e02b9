"""Scores of the hand channels of one or more recordings, as one :class:`Report`.

:func:`evaluate_channels` combines the channels ("left", "right", "both") of
a recording, or of several laid end to end: one frame-level
:class:`~.confusion.Confusion` over all channels, and segment scores
(:mod:`.segments_metrics`) per channel and overall, and the offsets of the
predicted boundaries from the truth's per activity (:mod:`.boundaries`), as
text or JSON.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, NamedTuple, Sequence

import numpy as np

from ..rules import Rules
from .boundaries import (BOUNDARY_BAR, BOUNDARY_WINDOW, BoundaryScores, boundary_scores, boundary_verdict,
                         channel_kind)
from .confusion import Confusion, confusion
from .labels import display_name, packaged_rules, text_table
from .segments_metrics import edit_score, f1_counts, f1_percent, segments_of

__all__ = ["CHANNELS", "OVERLAPS", "TABLE_5", "SegmentScores", "NoActivityScores", "KindScores", "Report",
           "evaluate_channels"]

#: The channels, in report order; other channel names follow alphabetically.
CHANNELS: tuple[str, ...] = ("left", "right", "both")

#: The classes of the paper's table 5 (its confusion matrix), which :meth:`Report.macro` averages over.
TABLE_5: tuple[str, ...] = ("Reach", "Take", "Release", "Idle", "Approach", "Revolve", "PinInHole")

#: The IoU thresholds of F1@{10,25,50}.
OVERLAPS: tuple[float, ...] = (0.10, 0.25, 0.50)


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
        """JSON-safe form; overlaps become keys ``"10"``, ``"25"``, ``"50"``."""
        return {
            "truth_segments": self.truth_segments,
            "pred_segments": self.pred_segments,
            "edit": self.edit,
            "f1": {f"{round(k * 100)}": v for k, v in self.f1.items()},
            "counts": {f"{round(k * 100)}": dict(zip(("tp", "fp", "fn"), c))
                       for k, c in self.counts.items()},
        }


class NoActivityScores(NamedTuple):
    """"No activity" scored as a class (fractions 0-1), the left-out frames counted as right.

    ``frames`` are the frames whose truth names no activity;
    ``false_activities`` of them were labelled an activity, and ``missed``
    frames of an activity were labelled none.
    """
    precision: float
    recall: float
    f1: float
    frames: int
    false_activities: int
    missed: int


class KindScores(NamedTuple):
    """Frame-level scores (0-1) of one activity on one kind of channel (see
    :func:`~.boundaries.channel_kind`): ``support`` its true frames there."""
    activity: str
    channel: str
    precision: float
    recall: float
    f1: float
    support: int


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
    order : tuple of str
        The classes :meth:`macro` averages over (:data:`TABLE_5`).
    boundaries : tuple of BoundaryScores
        Per activity and channel kind ("hand", "both"), in the rules'
        report order: how far the predicted starts and ends lie from the
        truth's (:func:`~.boundaries.boundary_scores`, per recording, pooled).
    by_kind : tuple of KindScores
        For each activity that occurs on more than one kind of channel (Idle:
        a hand's, and the two hands'), its scores on each kind on its own;
        the confusion pools them.
    tolerance : int
        Frames within this many of a change of the truth's label on a channel
        are not scored in the confusion (0: every frame is).
    near_boundary : dict
        channel -> frames not scored for being that near a change of the truth.
    """
    confusion: Confusion
    frames: dict
    left_out: dict
    segments: dict
    overall: SegmentScores
    notes: list = field(default_factory=list)
    order: tuple = TABLE_5
    boundaries: tuple = ()
    by_kind: tuple = ()
    tolerance: int = 0
    near_boundary: dict = field(default_factory=dict)

    def boundary_verdict(self) -> tuple[bool, list[str]]:
        """The boundary bar: ``(met, failing)``, every activity's median absolute
        boundary offset within :data:`~.boundaries.BOUNDARY_BAR` frames."""
        return boundary_verdict(self.boundaries, BOUNDARY_BAR)

    def every_frame(self) -> Confusion:
        """:attr:`confusion` with the frames it leaves out counted: every frame of every channel.

        The left-out frames (no activity in truth and prediction) are the
        ``(none)`` row's right answers, so they go on its diagonal (a
        ``(none)`` class is added if the confusion has none). Its ``(none)``
        row then holds every frame whose truth names no activity, and its
        precision and recall are :meth:`no_activity`'s; the activities'
        rows and columns are :attr:`confusion`'s. The pictures show this
        matrix (:func:`vrdemo.reasoner.plots.plot_confusion`).

        Examples
        --------
        >>> r = evaluate_channels({"left": ["Reach", None, None]}, {"left": ["Reach", "Take", None]})
        >>> c = r.every_frame()
        >>> c.labels, c.counts.tolist()
        (('Reach', 'Take', None), [[1, 0, 0], [0, 0, 0], [0, 1, 1]])
        """
        c = self.confusion
        left = sum(self.left_out.values())
        labels, counts = list(c.labels), c.counts.copy()
        if None not in labels:
            if not left:
                return c
            labels.append(None)
            counts = np.pad(counts, ((0, 1), (0, 1)))
        i = labels.index(None)
        counts[i, i] += left
        return Confusion(tuple(labels), counts)

    def no_activity(self) -> NoActivityScores:
        """"No activity" as a class: the frames left out (none in truth and
        prediction) are its right answers, which the confusion leaves out."""
        c = self.confusion
        right = sum(self.left_out.values())
        false_acts = missed = 0
        if None in c.labels:
            i = c.labels.index(None)
            false_acts = int(c.counts[i].sum() - c.counts[i, i])
            missed = int(c.counts[:, i].sum() - c.counts[i, i])
            right += int(c.counts[i, i])
        p = right / (right + missed) if right + missed else 0.0
        r = right / (right + false_acts) if right + false_acts else 0.0
        f = 2 * p * r / (p + r) if p + r else 0.0
        return NoActivityScores(p, r, f, right + false_acts, false_acts, missed)

    def macro(self) -> tuple[float, float, tuple]:
        """``(precision %, recall %, classes)``: the means over the classes of
        :attr:`order` the truth has frames of."""
        per = self.confusion.per_class()
        classes = tuple(x for x in self.order if x in per and per[x].support > 0)
        if not classes:
            return 0.0, 0.0, ()
        return (100 * float(np.mean([per[x].precision for x in classes])),
                100 * float(np.mean([per[x].recall for x in classes])), classes)

    def to_text(self) -> str:
        """The report as plain text: confusion in %, per-class scores, segment scores."""
        c = self.confusion
        total_left = sum(self.left_out.values())
        out = [f"Frames: {c.total} scored, {total_left} left out "
               f"(no activity in truth and prediction), channels: "
               + ", ".join(f"{ch} {n}" for ch, n in self.frames.items())]
        if self.tolerance:
            out.append(f"Not scored: {sum(self.near_boundary.values())} frames within {self.tolerance} of a "
                       f"change of the truth's label (--tolerance {self.tolerance})")
        out += ["",
               "Confusion matrix (% per actual activity, rows actual, columns inferred)",
               c.to_text(percent=True),
               "",
               f"Accuracy {c.accuracy:.1f} %, average correct rate "
               f"{c.mean_row_accuracy:.1f} %",
               ""]
        rows = [[display_name(x), f"{s.precision * 100:.1f}",
                 f"{s.recall * 100:.1f}", f"{s.f1 * 100:.1f}", str(s.support)]
                for x, s in c.per_class().items() if x is not None]
        na = self.no_activity()
        rows.append([display_name(None), f"{na.precision * 100:.1f}", f"{na.recall * 100:.1f}",
                     f"{na.f1 * 100:.1f}", str(na.frames)])
        out += text_table(["Activity", "Precision %", "Recall %", "F1 %", "Frames"], rows)
        mp, mr, classes = self.macro()
        if classes:
            out.append(f"Mean over table 5's {', '.join(display_name(x) for x in classes)}: "
                       f"precision {mp:.1f} %, recall {mr:.1f} %")
        out.append(f"No activity ({display_name(None)}, counting the {sum(self.left_out.values())} "
                   f"frames left out): {na.false_activities} frames whose truth names none were "
                   f"labelled an activity, {na.missed} frames of an activity were labelled none")
        out.append("")
        if self.by_kind:
            out.append("Each kind of channel on its own, for the activities on more than one "
                       "(hand: left and right; both: the two hands together)")
            out += text_table(["Activity", "Channel", "Precision %", "Recall %", "F1 %", "Frames"],
                              [[display_name(k.activity), k.channel, f"{k.precision * 100:.1f}",
                                f"{k.recall * 100:.1f}", f"{k.f1 * 100:.1f}", str(k.support)]
                               for k in self.by_kind], left=2)
            out.append("")

        def srow(name, s):
            edit = "-" if s.edit is None else f"{s.edit:.1f}"
            return [name, str(s.truth_segments), str(s.pred_segments), edit] + [
                f"{s.f1[k]:.1f}" for k in OVERLAPS]
        header = ["Channel", "Truth seg.", "Pred. seg.", "Edit"] + [
            f"F1@{round(k * 100)}" for k in OVERLAPS]
        rows = [srow(ch, s) for ch, s in self.segments.items()]
        rows.append(srow("overall", self.overall))
        out += text_table(header, rows)
        out += self._boundary_lines()
        if self.notes:
            out += [""] + [f"Note: {n}" for n in self.notes]
        return "\n".join(out)

    def _boundary_lines(self) -> list[str]:
        """The boundary table and the bar's verdict (nothing when no activity has a boundary)."""
        if not self.boundaries:
            return []
        window = self.boundaries[0].window

        def cell(x):
            return "-" if x is None else f"{x:.1f}"

        def side(median, matched, truth):
            return f"{cell(median)} ({matched}/{truth})"
        rows = [[display_name(b.activity), b.channel, str(b.truth), str(b.matched), str(b.predicted),
                 cell(b.median_abs_all) if b.median_abs_all is not None else "missed",
                 cell(b.median_abs), cell(b.median), side(b.median_start, b.matched_start, b.truth_start),
                 side(b.median_end, b.matched_end, b.truth_end),
                 cell(b.p90_abs), ("yes" if b.within() else "no") if b.truth else "-"]
                for b in self.boundaries]
        met, failing = self.boundary_verdict()
        return (["", f"Boundaries (offset in frames from each true start or end of an activity to the "
                     f"nearest predicted one of the same activity and side within {window} frames,",
                 "per recording; negative: early; Bar |off|: the median over every true boundary, "
                 "a missed one counting as beyond the window;",
                 "the other medians and P90 over the matched; Start and End: the median of each side "
                 "(matched/true))"]
                + text_table(["Activity", "Channel", "True", "Matched", "Pred.", "Bar |off|", "Median |off|",
                              "Median", "Start", "End", "P90 |off|", f"<= {BOUNDARY_BAR:g}"], rows, left=2)
                + [f"Boundaries within {BOUNDARY_BAR:g} frames of the truth's at the median: "
                   + ("met" if met else "not met: " + ", ".join(failing))])

    def to_dict(self) -> dict:
        """JSON-safe form of the report."""
        return {
            "confusion": self.confusion.to_dict(),
            "frames": dict(self.frames),
            "left_out": dict(self.left_out),
            "tolerance": self.tolerance,
            "near_boundary": dict(self.near_boundary),
            "segments": {ch: s.to_dict() for ch, s in self.segments.items()},
            "overall": self.overall.to_dict(),
            "notes": list(self.notes),
            "no_activity": self.no_activity()._asdict(),
            "macro": dict(zip(("precision", "recall", "classes"),
                              (lambda p, r, c: (p, r, list(c)))(*self.macro()))),
            "boundaries": [b.to_dict() for b in self.boundaries],
            "by_kind": [k._asdict() for k in self.by_kind],
            "boundary_bar": dict(zip(("frames", "window", "met", "failing"),
                                     (BOUNDARY_BAR, self.boundaries[0].window if self.boundaries
                                      else BOUNDARY_WINDOW, *self.boundary_verdict()))),
        }


def _summed(parts: list[SegmentScores], no_edit: float | None) -> SegmentScores:
    """Scores of several parts together: counts (and F1 from them) add up, Edit is
    the mean over the parts that have segments (`no_edit` when none has)."""
    counts = {k: tuple(sum(p.counts[k][i] for p in parts) for i in range(3)) for k in OVERLAPS}
    edits = [p.edit for p in parts if p.truth_segments or p.pred_segments]
    return SegmentScores(
        truth_segments=sum(p.truth_segments for p in parts),
        pred_segments=sum(p.pred_segments for p in parts),
        edit=float(np.mean(edits)) if edits else no_edit,
        f1={k: f1_percent(*c) for k, c in counts.items()},
        counts=counts)


def _cuts(n: int, starts: Sequence[int]) -> list[int]:
    """``0``, the recordings' first frames inside ``0..n``, and ``n``."""
    return [0] + [c for c in sorted(set(starts)) if 0 < c < n] + [n]


def _segment_scores(truth: Sequence, pred: Sequence, starts: Sequence[int] = ()) -> SegmentScores:
    """Scores of one channel; ``starts`` are frames where another recording begins.

    Each recording is scored on its own (a segment never runs from one file
    into the next): counts add up, Edit is the mean over the recordings.
    """
    cuts = _cuts(len(truth), starts)
    if len(cuts) > 2:
        parts = [_segment_scores(truth[a:b], pred[a:b]) for a, b in zip(cuts[:-1], cuts[1:])]
        return _summed(parts, no_edit=100.0)
    counts = {k: f1_counts(truth, pred, k) for k in OVERLAPS}
    return SegmentScores(
        truth_segments=len(segments_of(truth, (None,))),
        pred_segments=len(segments_of(pred, (None,))),
        edit=edit_score(truth, pred),
        f1={k: f1_percent(*c) for k, c in counts.items()},
        counts=counts)


def evaluate_channels(truth: Mapping[str, Sequence[str | None]],
                      pred: Mapping[str, Sequence[str | None]],
                      aliases: Mapping[str, str] | None = None, *,
                      labels: Sequence[str | None] | None = None,
                      rules: Rules | None = None,
                      starts: Sequence[int] = (),
                      window: int = BOUNDARY_WINDOW, tolerance: int = 0) -> Report:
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
    labels, rules
        As in :func:`~.confusion.confusion` (`rules` gives the order of the
        classes; by default the packaged rules).
    starts : sequence of int, optional
        Frame indices where the next of several concatenated recordings
        begins: segment scores and boundaries are computed per recording.
    window : int, optional
        How many frames from a true boundary a predicted one is looked for
        (:func:`~.boundaries.boundary_scores`).
    tolerance : int, optional
        Frames within this many of a change of a channel's true label (on
        either side; per recording) are left out of the confusion and the
        per-kind scores, and counted in :attr:`Report.near_boundary`: where a
        boundary depends on a threshold the recording format leaves to the
        reader (how fast is moving, how near is close), a few frames either
        side of it are the reader's to decide. Segment and boundary scores
        count every frame.

    Returns
    -------
    Report
        One confusion over the frames of all channels, leaving out frames
        where truth and prediction are both ``None`` (counted in
        :attr:`Report.left_out`); segment scores per channel and overall;
        boundary offsets per activity and channel kind.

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
    frames, left_out, segs, near = {}, {}, {}, {}
    parts = []                                   # (channel, truth, pred) of each recording
    scored_parts = []                            # the same, less the frames near a change of the truth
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
        cuts = _cuts(len(t), starts)
        scored = _scored_frames(t, cuts, tolerance)
        near[ch] = len(t) - len(scored)
        keep = [i for i in scored if t[i] is not None or p[i] is not None]
        left_out[ch] = len(scored) - len(keep)
        all_t += [t[i] for i in keep]
        all_p += [p[i] for i in keep]
        segs[ch] = _segment_scores(t, p, starts)
        parts += [(ch, t[a:b], p[a:b]) for a, b in zip(cuts[:-1], cuts[1:])]
        scored_parts.append((ch, [t[i] for i in scored], [p[i] for i in scored]))

    overall = _summed(list(segs.values()), no_edit=None)
    order = (packaged_rules() if rules is None else rules).report_order
    conf = confusion(all_t, all_p, labels, rules=rules)
    return Report(conf, frames, left_out, segs, overall, notes,
                  boundaries=tuple(boundary_scores(parts, order, window)),
                  by_kind=_kind_scores(scored_parts, [x for x in conf.labels if x is not None], rules),
                  tolerance=tolerance, near_boundary=near if tolerance else {})


def _scored_frames(t: Sequence, cuts: Sequence[int], tolerance: int) -> list[int]:
    """The frames of a channel's truth ``t`` farther than ``tolerance`` frames from a change of its
    label within one recording (``cuts``: where each begins); every frame when ``tolerance`` is 0.

    >>> _scored_frames(["a", "a", "a", "b", "b", "b"], [0, 6], 1)
    [0, 1, 4, 5]
    """
    n = len(t)
    if tolerance <= 0:
        return list(range(n))
    near = np.zeros(n, bool)
    for a, b in zip(cuts[:-1], cuts[1:]):
        for i in range(a + 1, b):
            if t[i] != t[i - 1]:
                near[max(a, i - tolerance):min(b, i + tolerance)] = True
    return np.flatnonzero(~near).tolist()


def _kind_scores(parts, labels, rules) -> tuple:
    """:class:`KindScores` of each label found on more than one kind of channel, kinds
    in channel order ("hand" first): a confusion of each kind's frames on their own
    (``parts`` are (channel, truth, pred) triples)."""
    frames: dict = {}                            # kind -> (truth, pred) of its channels' frames
    for ch, t, p in parts:
        tk, pk = frames.setdefault(channel_kind(ch), ([], []))
        tk += t
        pk += p
    kinds = {"hand": 0, "both": 1}
    per = {k: confusion(t, p, rules=rules).per_class()
           for k, (t, p) in sorted(frames.items(), key=lambda kv: (kinds.get(kv[0], 2), kv[0]))}
    out = []
    for label in labels:
        mine = [k for k, scores in per.items() if label in scores]
        if len(mine) > 1:
            out += [KindScores(label, k, *per[k][label]) for k in mine]
    return tuple(out)
