"""Evaluation of several recordings at once: their channels laid end to end.

:func:`evaluate_recordings` reasons over each recording (with the function
it is given), checks that it carries truth, and lays the channels of all of
them end to end, so one :class:`~.report.Report` scores them together while
segments are still scored per recording (a segment never runs from one file
into the next).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable

from ..errors import VrdemoError
from ..rules import Rules
from .labels import packaged_rules
from .report import Report, evaluate_channels

__all__ = ["EvaluationError", "Evaluation", "merge_channels", "evaluate_recordings", "check_truth_labels"]


class EvaluationError(VrdemoError, ValueError):
    """A recording cannot be evaluated (it has no truth, or a truth label the rules do not know);
    the message names it."""


@dataclass(frozen=True)
class Evaluation:
    """What :func:`evaluate_recordings` found.

    Attributes
    ----------
    report : Report
        The scores of all recordings together.
    recordings : int
        How many recordings were scored.
    last : object
        The last recording's result (a
        :class:`~vrdemo.reasoner.pipeline.ReasonResult`), for a timeline
        picture.
    """
    report: Report
    recordings: int
    last: Any


def merge_channels(results: Iterable, rules: Rules | None = None) -> tuple[dict, dict, list[int]]:
    """The truth and predicted labels of several results, laid end to end.

    Parameters
    ----------
    results : iterable of ReasonResult
        Each with ``truth`` (channel -> labels), ``header.hands``,
        ``frames`` and ``labels(channel)``.
    rules : Rules, optional
        Names the truth's labels (aliases become activity names with
        ``rules.name_of``); by default the packaged rules.

    Returns
    -------
    truth, pred : dict
        channel -> one label per frame of all results. The channels are
        the hands and, where there are two hands, "both"; a channel a
        result lacks is no activity (``None``) over its frames.
    starts : list of int
        The first frame of each result.
    """
    rules = packaged_rules() if rules is None else rules
    truth: dict = {}
    pred: dict = {}
    starts: list[int] = []
    n = 0
    for res in results:
        channels = list(res.header.hands) + (["both"] if len(res.header.hands) == 2 else [])
        for ch in set(truth) | set(channels):      # a channel a recording lacks: no activity
            tr = [rules.name_of(x) for x in res.truth[ch]] if ch in channels else [None] * res.frames
            truth.setdefault(ch, [None] * n).extend(tr)
            pred.setdefault(ch, [None] * n).extend(res.labels(ch) if ch in channels
                                                   else [None] * res.frames)
        starts.append(n)
        n += res.frames
    return truth, pred, starts


def check_truth_labels(path, res, rules: Rules) -> None:
    """Refuse a truth label that names no activity: neither the rules' (or an alias of one) nor one
    the model labels (``res.classes``: a model trained on such truth learnt it as a class).

    The message names the file, the line (``res.line``, when the result has it) and the label.
    """
    known = set(rules.activity_names()) | set(rules.aliases()) | set(getattr(res, "classes", ()) or ())
    for channel, labels in res.truth.items():
        unknown = set(labels) - known - {None}
        if not unknown:
            continue
        i = next(k for k, x in enumerate(labels) if x in unknown)
        lines = getattr(res, "line", None)
        where = f"line {int(lines[i])}" if lines is not None and i < len(lines) else f"frame {i + 1}"
        aliases = ", ".join(sorted(rules.aliases()))
        raise EvaluationError(
            f"{path}: {where}: truth {channel} \"{labels[i]}\" is not an activity the rules define "
            f"({', '.join(rules.activity_names())}{'; aliases: ' + aliases if aliases else ''}); "
            f"define it in a rules folder (--rules DIR) or correct the label")


def evaluate_recordings(paths: Iterable, reason_one: Callable, rules: Rules | None = None, *,
                        on_result: Callable | None = None, tolerance: int = 0) -> Evaluation:
    """Reason over recordings and score them together against their truth.

    Parameters
    ----------
    paths : iterable
        Recordings, in the order they are laid end to end.
    reason_one : callable
        ``reason_one(path)`` gives the recording's
        :class:`~vrdemo.reasoner.pipeline.ReasonResult` (e.g.
        :func:`~vrdemo.reasoner.pipeline.reason` with a model).
    rules : Rules, optional
        The model's rules: they name the truth's labels (aliases accepted)
        and order the report; by default the packaged rules.
    on_result : callable, optional
        Called with each result once it is known to carry truth (the CLI
        prints what was read).
    tolerance : int, optional
        As :func:`~.report.evaluate_channels` takes it: frames this near a
        change of the truth are not scored.

    Returns
    -------
    Evaluation

    Raises
    ------
    EvaluationError
        A recording has no truth labels, or a label that is neither an
        activity of the rules (or of the model), nor an alias of one
        (nothing after it is reasoned).
    """
    rules = packaged_rules() if rules is None else rules
    count, last = 0, None

    def results():
        nonlocal count, last
        for path in paths:
            res = reason_one(path)
            if res.truth is None:
                raise EvaluationError(f"{path}: has no `truth` labels to evaluate against")
            check_truth_labels(path, res, rules)
            if on_result is not None:
                on_result(res)
            count += 1
            last = res
            yield res

    truth, pred, starts = merge_channels(results(), rules)
    report = evaluate_channels(truth, pred, aliases=rules.aliases(), rules=rules, starts=starts,
                               tolerance=tolerance)
    return Evaluation(report, count, last)
