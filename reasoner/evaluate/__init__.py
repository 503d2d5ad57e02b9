"""Scores of recognised activities against ground truth.

Frame labels are sequences with one entry per frame: an activity name
(``str``) or ``None`` (no activity). The package holds

* :mod:`.labels`: the order and names reports show (from the rules:
  ``Rules.report_order``, each activity by its one name);
* :mod:`.confusion`: the frame-level confusion matrix (:func:`confusion`),
  shown like table 5 of the paper, with accuracy, the paper's "average
  correct rate" and precision / recall / F1 per class;
* :mod:`.segments_metrics`: segment-level scores of action segmentation,
  the Edit score (:func:`edit_score`) and F1@k (:func:`f1_at_overlap`);
* :mod:`.boundaries`: how far predicted starts and ends of each activity
  lie from the truth's (:func:`boundary_scores`), and the bar of
  3 frames at the median (:func:`boundary_verdict`);
* :mod:`.report`: :func:`evaluate_channels`, which combines the hand
  channels ("left", "right", "both") into a :class:`Report` (an activity
  on hand and two-hand channels, Idle, also scored on each kind:
  :class:`KindScores`);
* :mod:`.recordings`: :func:`evaluate_recordings`, which reasons over
  several recordings and scores them together.

Percentages are on a 0-100 scale everywhere except in
:meth:`Confusion.per_class`, which returns scikit-learn's fractions (0-1).
"""
from .boundaries import (BOUNDARY_BAR, BOUNDARY_WINDOW, BoundaryScores, boundaries_of, boundary_offsets,
                         boundary_scores, boundary_verdict, channel_kind)
from .confusion import ClassScores, Confusion, confusion
from .labels import NONE_NAME, display_name, order_labels, packaged_rules
from .recordings import Evaluation, EvaluationError, evaluate_recordings, merge_channels
from .report import (CHANNELS, OVERLAPS, TABLE_5, KindScores, NoActivityScores, Report, SegmentScores,
                     evaluate_channels)
from .segments_metrics import edit_score, f1_at_overlap, f1_counts, f1_percent, segments_of

__all__ = [
    "NONE_NAME", "CHANNELS", "OVERLAPS", "TABLE_5", "packaged_rules",
    "order_labels", "display_name",
    "Confusion", "ClassScores", "confusion",
    "segments_of", "edit_score", "f1_counts", "f1_percent", "f1_at_overlap",
    "SegmentScores", "NoActivityScores", "KindScores", "Report", "evaluate_channels",
    "BOUNDARY_WINDOW", "BOUNDARY_BAR", "channel_kind", "boundaries_of", "boundary_offsets",
    "BoundaryScores", "boundary_scores", "boundary_verdict",
    "Evaluation", "EvaluationError", "merge_channels", "evaluate_recordings",
]
