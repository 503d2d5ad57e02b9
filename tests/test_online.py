"""The streaming recogniser gives the labels, attributes and segments of the batch pipeline."""
import csv
from pathlib import Path

import numpy as np
import pytest

from builders import online_labels
from vrdemo.reasoner.attributes import compute_attributes
from vrdemo.reasoner.tree import load_model
from vrdemo.reasoner.online import OnlineRecogniser
from vrdemo.reasoner.pipeline import reason
from vrdemo.reasoner.recording import open_recording
from vrdemo.reasoner.rules import load_rules

EXAMPLES = Path(__file__).parent.parent / "sim" / "examples"


def test_online_and_batch_write_the_attributes_as_computed_and_mark_the_same_refined_labels(tmp_path):
    """Every frame's hand attributes are the attribute stage's, online and in the batch pipeline's
    result and frames CSV; the labels the onset stage gave differ from the trees' there, and both
    forms mark the same frames as refined."""
    rules = load_rules()
    model = load_model(None, rules)
    path = EXAMPLES / "truss_p3.jsonl.gz"
    res = reason(path, model, frames_csv=tmp_path / "frames.csv")
    online, labels = online_labels(path, model)
    header = open_recording(path).header
    assert all(type(v) is bool for x in labels for v in x.moving + x.closed)     # flushed frames too
    raw = list(compute_attributes(header, open_recording(path).chunks(), rules.thresholds))
    for field in ("in_hand", "acted_on", "moving", "closed"):
        computed = np.concatenate([getattr(a, field) for a in raw])
        assert np.array_equal([getattr(x, field) for x in labels], computed), field
    assert np.array_equal(res.in_hand, np.concatenate([a.in_hand for a in raw]))
    assert np.array_equal(res.acted_on, np.concatenate([a.acted_on for a in raw]))
    ids = [o.id for o in header.objects]
    with open(tmp_path / "frames.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(labels)
    refined = 0
    for k, (row, x) in enumerate(zip(rows, labels)):
        for h, hand in enumerate(header.hands):
            assert row[f"{hand}_Moving"] == ("Move" if x.moving[h] else "NotMove")
            assert row[f"{hand}_HandState"] == ("Close" if x.closed[h] else "Open")
            assert row[f"{hand}_ObjectInHand"] == (ids[x.in_hand[h]] if x.in_hand[h] >= 0 else "")
            assert row[f"{hand}_ObjectActedOn"] == (ids[x.acted_on[h]] if x.acted_on[h] >= 0 else "")
            assert row[f"{hand}_refined_by"] == (x.refined[h] or "") == (res.refined(hand)[k] or "")
            refined += x.refined[h] is not None
        assert row["both_refined_by"] == (x.refined[-1] or "") == (res.refined("both")[k] or "")
    assert refined > 0                    # the stage did give frames the movements they begin or end
    # a refined frame's label is the stage's; elsewhere it is the trees' label of the attributes
    for h, hand in enumerate(header.hands):
        mark = np.array([x.refined[h] is not None for x in labels])
        assert np.array_equal(mark, res.hand_codes[:, h] != res.hand_defined[:, h])
