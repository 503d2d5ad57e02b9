"""Tests of vrdemo.reasoner.evaluate on literal sequences with hand-computed values."""
import json
import random

import numpy as np
import pytest
from sklearn.metrics import precision_recall_fscore_support

from vrdemo.reasoner.evaluate import (
    Confusion, confusion, display_name, edit_score,
    evaluate_channels, f1_at_overlap, f1_counts, order_labels, segments_of)
from vrdemo.reasoner.rules import load_rules

#: The paper's table 5, in its order: the rules' report order begins with it.
ACTIVITY_ORDER = ("Reach", "Take", "Release", "Idle", "Approach", "Revolve", "PinInHole")

N = None


# ------------------------------------------------------------ labels, order

def test_order_paper_first_then_alphabetical_then_none():
    labels = ["Zoom", N, "PinInHole", "Apple", "Take", "Reach", "Idle"]
    assert order_labels(labels) == ["Reach", "Take", "Idle", "PinInHole",
                                    "Apple", "Zoom", None]
    assert order_labels(labels, order=["Zoom"]) == [
        "Zoom", "Apple", "Idle", "PinInHole", "Reach", "Take", None]


def test_report_order_comes_from_the_rules():
    rules = load_rules()
    assert rules.report_order[:7] == ACTIVITY_ORDER
    assert order_labels(["PutSomethingSomewhere", "Reach", "Apple"]) == [
        "Reach", "PutSomethingSomewhere", "Apple"]    # a rules activity before other labels
    assert confusion(["Apple", "Take"], ["Reach", "Take"]).labels == ("Reach", "Take", "Apple")


def test_display_names_are_the_rules_names():
    # one name per activity: the rules' name, never an alias
    assert display_name("Take") == "Take"
    assert display_name("PinInHole") == "PinInHole"
    assert display_name("Reach") == "Reach"
    assert display_name(None) == "(none)"
    rules = load_rules()
    for name in rules.report_order:
        assert display_name(name) == name and rules.canonical(name) == name


# ------------------------------------------------------------ confusion

def test_confusion_counts_rows_are_truth():
    t = ["Reach", "Reach", "Reach", "Take", "Take"]
    p = ["Reach", "Take", "Take", "Take", "Reach"]
    c = confusion(t, p)
    assert c.labels == ("Reach", "Take")
    assert c.counts.dtype == np.int64
    assert c.counts.tolist() == [[1, 2], [1, 1]]
    assert c.total == 5
    assert c.accuracy == pytest.approx(40.0)
    pct = c.percent()
    assert pct == pytest.approx(np.array([[100 / 3, 200 / 3], [50.0, 50.0]]))
    assert c.mean_row_accuracy == pytest.approx((100 / 3 + 50) / 2)


def test_none_is_a_class_only_when_it_occurs():
    assert None not in confusion(["Idle"], ["Idle"]).labels
    c = confusion(["Idle", N, N], ["Idle", "Reach", N])
    assert c.labels == ("Reach", "Idle", None)
    assert c.display_names == ["Reach", "Idle", "(none)"]
    assert c.counts.tolist() == [[0, 0, 0], [0, 1, 0], [1, 0, 1]]
    # the None row is left out of the average correct rate
    assert c.mean_row_accuracy == pytest.approx(100.0)


def test_explicit_labels_keep_empty_rows_and_append_unlisted():
    c = confusion(["Take", "Zoom"], ["Take", "Take"], labels=["Revolve", "Take"])
    assert c.labels == ("Revolve", "Take", "Zoom")
    pct = c.percent()
    assert pct[0].tolist() == [0, 0, 0]          # empty row stays zero
    assert pct[1].sum() == pytest.approx(100)
    assert pct[2].tolist() == [0, 100, 0]
    assert c.mean_row_accuracy == pytest.approx(50.0)  # Revolve has no support
    c = confusion(["Take"], ["Take"], labels=["Take", None])
    assert c.labels == ("Take", None)


def test_percent_rows_sum_to_100_or_0():
    rng = random.Random(1)
    acts = list(ACTIVITY_ORDER) + [None]
    t = [rng.choice(acts) for _ in range(500)]
    p = [rng.choice(acts) if rng.random() < 0.4 else x for x in t]
    c = confusion(t, p, labels=acts + ["Extra"])
    sums = c.percent().sum(axis=1)
    assert sums[:-1] == pytest.approx(100.0)
    assert sums[-1] == 0


def test_confusion_length_mismatch_and_bad_labels():
    with pytest.raises(ValueError):
        confusion(["a"], ["a", "b"])
    with pytest.raises(ValueError):
        confusion(["a"], ["a"], labels=["a", "a"])
    with pytest.raises(ValueError):
        Confusion(("a", "b"), np.zeros((3, 3)))


def test_empty_confusion():
    c = confusion([], [])
    assert c.labels == () and c.total == 0
    assert c.accuracy == 0 and c.mean_row_accuracy == 0
    assert c.per_class() == {}
    c = confusion([], [], labels=["Reach"])
    assert c.counts.tolist() == [[0]]
    assert c.per_class()["Reach"].support == 0


def test_per_class_matches_sklearn_and_hand_values():
    t = ["a", "a", "b", "b", N, "c"]
    p = ["a", "b", "b", "b", "b", "a"]
    c = confusion(t, p)
    s = c.per_class()
    assert list(s) == ["a", "b", "c", None]
    # b: predicted 4 times, 2 right; truth 2 times, both found
    assert s["b"].precision == pytest.approx(0.5)
    assert s["b"].recall == pytest.approx(1.0)
    assert s["b"].f1 == pytest.approx(2 / 3)
    assert s["b"].support == 2
    assert s["c"] == (0.0, 0.0, 0.0, 1)      # zero_division=0
    # same numbers as scikit-learn on the frames themselves
    enc = {"a": 0, "b": 1, "c": 2, None: 3}
    ref = precision_recall_fscore_support([enc[x] for x in t], [enc[x] for x in p],
                                          labels=[0, 1, 2, 3], zero_division=0)
    for i, label in enumerate(["a", "b", "c", None]):
        assert s[label][:3] == pytest.approx((ref[0][i], ref[1][i], ref[2][i]))
        assert s[label].support == ref[3][i]


def test_to_text_like_table_5():
    acts = list(ACTIVITY_ORDER)
    t = sum(([a] * 10 for a in acts), [])
    p = list(t)
    p[0] = "Take"                               # one Reach frame read as Take
    text = confusion(t, p).to_text()
    lines = text.splitlines()
    assert lines[0] == ("a = Reach, b = Take, c = Release, d = Idle, "
                        "e = Approach, f = Revolve, g = PinInHole")
    assert lines[1].split() == list("abcdefg")
    assert len(lines) == 2 + 7
    assert lines[2].split() == ["a", "90.0", "10.0", "0", "0", "0", "0", "0"]
    assert lines[3].split() == ["b", "0", "100.0", "0", "0", "0", "0", "0"]
    counts = confusion(t, p).to_text(percent=False).splitlines()
    assert counts[2].split() == ["a", "9", "1", "0", "0", "0", "0", "0"]
    assert "Grasp" not in text and "Pin-in-hole" not in text


def test_confusion_to_dict_is_json_safe():
    d = confusion(["a", N], ["a", "a"]).to_dict()
    back = json.loads(json.dumps(d, allow_nan=False))
    assert back["labels"] == ["a", None]
    assert back["counts"] == [[1, 0], [1, 0]]
    assert back["per_class"][0]["label"] == "a"


# ------------------------------------------------------------ segments

def test_segments_of():
    assert segments_of([]) == []
    assert segments_of(["a"]) == [("a", 0, 1)]
    assert segments_of(["a", "a", N, N, "b", "a"]) == [
        ("a", 0, 2), (None, 2, 4), ("b", 4, 5), ("a", 5, 6)]
    assert segments_of(["a", "a", N, N, "b", "a"], background=[None]) == [
        ("a", 0, 2), ("b", 4, 5), ("a", 5, 6)]


def test_edit_score_hand_values():
    seq = list("aaabbbcc")
    assert edit_score(seq, seq) == 100.0
    assert edit_score(seq, list("abc")) == 100.0           # only run order counts
    # one extra segment: [a, b] vs [a, x, b] -> 1 edit / 3
    assert edit_score(list("aabb"), list("aaxbb")) == pytest.approx(100 * 2 / 3)
    # over-segmentation: [a] vs [a, b, a] -> 2 edits / 3
    assert edit_score(list("aaaaa"), list("aabaa")) == pytest.approx(100 / 3)
    # substitution: [a, b, c] vs [a, x, c]
    assert edit_score(list("abc"), list("axc")) == pytest.approx(100 * 2 / 3)
    assert edit_score([], []) == 100.0
    assert edit_score([N, N], [N, N]) == 100.0
    assert edit_score(list("ab"), [N, N]) == 0.0


def test_edit_score_background():
    t = ["a", "a", N, "a"]          # two a segments, split by background
    p = ["a", "a", "a", "a"]
    assert edit_score(t, p) == pytest.approx(50.0)            # [a, a] vs [a]
    assert edit_score(t, p, background=()) == pytest.approx(100 / 3)  # [a, None, a]


def test_f1_identical_is_100():
    seq = list("aaabbbcc") + [N, N] + list("dd")
    for k in (0.1, 0.25, 0.5):
        assert f1_at_overlap(seq, seq, k) == 100.0
    assert f1_at_overlap([N] * 3, [N] * 3, 0.5) == 100.0
    assert f1_at_overlap(list("ab"), [N, N], 0.5) == 0.0


def test_f1_shifted_boundary():
    t = list("aaaabbbb")
    p = list("aaaaaaab")        # a: IoU 4/7, b: IoU 1/4
    assert f1_counts(t, p, 0.5) == (1, 1, 1)
    assert f1_at_overlap(t, p, 0.50) == pytest.approx(50.0)
    assert f1_at_overlap(t, p, 0.25) == pytest.approx(100.0)
    assert f1_at_overlap(t, p, 0.10) == pytest.approx(100.0)
    # IoU exactly at the threshold counts: a 4/6, b 2/4
    assert f1_at_overlap(t, list("aaaaaabb"), 0.5) == 100.0


def test_f1_extra_segment():
    t = list("aaaaaaaaaa")
    p = list("aaaabbaaaa")   # a[0,4) IoU .4 -> TP at 10/25; b FP; a[6,10) truth used -> FP
    assert f1_counts(t, p, 0.25) == (1, 2, 0)
    assert f1_at_overlap(t, p, 0.25) == pytest.approx(50.0)  # P 1/3, R 1
    assert f1_at_overlap(t, p, 0.50) == 0.0
    # one extra short segment in an otherwise right prediction
    t = list("aaaabbbb")
    p = list("aaaxbbbb")
    # a: 3/4, b: 1, x: FP -> P 2/3, R 1 -> F1 0.8
    assert f1_at_overlap(t, p, 0.5) == pytest.approx(80.0)


def test_f1_labels_must_match():
    assert f1_counts(list("aaaa"), list("bbbb"), 0.1) == (0, 1, 1)


def test_f1_matches_best_unused_truth_segment():
    t = list("aaaaaa") + [N, N] + ["a"]      # T1 a[0,6), T2 a[8,9)
    p = list("aaa") + ["x"] + list("aaaaa")  # P1 a[0,3), x, P2 a[4,9)
    # P1 takes T1 (IoU .5); P2's best is T1 (2/9) but it is used, T2 gives 1/5
    assert f1_counts(t, p, 0.1) == (2, 1, 0)
    assert f1_at_overlap(t, p, 0.1) == pytest.approx(80.0)


def _mstcn_counts(truth, pred, k):
    """The matching of MS-TCN's eval.py (best truth segment, used or not)."""
    ps, ts = segments_of(pred, [None]), segments_of(truth, [None])
    hits = [0] * len(ts)
    tp = fp = 0
    for label, s, e in ps:
        iou = [(min(e, te) - max(s, ts_)) / (max(e, te) - min(s, ts_)) * (label == tl)
               for tl, ts_, te in ts]
        j = int(np.argmax(iou)) if iou else -1
        if j >= 0 and iou[j] >= k and not hits[j]:
            tp += 1
            hits[j] = 1
        else:
            fp += 1
    return tp, fp, len(ts) - sum(hits)


@pytest.mark.parametrize("k", [0.5, 0.75])
def test_f1_agrees_with_mstcn_from_half_overlap_on(k):
    rng = random.Random(7)
    for _ in range(300):
        n = rng.randint(0, 40)
        t = [rng.choice("ab") if rng.random() < 0.8 else None for _ in range(n)]
        t = [x for x in t for _ in range(rng.randint(1, 3))]
        p = [rng.choice("ab") if rng.random() < 0.3 else x for x in t]
        assert f1_counts(t, p, k) == _mstcn_counts(t, p, k)


def test_f1_bad_overlap():
    with pytest.raises(ValueError):
        f1_at_overlap(["a"], ["a"], 0)
    with pytest.raises(ValueError):
        f1_at_overlap(["a"], ["a"], 1.5)


# ------------------------------------------------------------ channels

def _example():
    truth = {
        "left": ["Reach"] * 5 + ["Take"] * 5 + [N] * 3,
        "right": [N] * 4 + ["Idle"] * 9,
        "both": [N] * 6 + ["Approach"] * 3 + ["PinInHole"] * 4,
    }
    pred = {
        "both": [N] * 7 + ["Approach"] * 2 + ["Revolve"] + ["PinInHole"] * 3,
        "left": ["Reach"] * 4 + ["Grasp"] * 6 + [N] * 3,
        "right": ["Idle"] * 13,
    }
    return truth, pred


def test_evaluate_channels():
    truth, pred = _example()
    r = evaluate_channels(truth, pred, aliases={"Grasp": "Take"})
    assert list(r.segments) == ["left", "right", "both"]
    assert r.frames == {"left": 13, "right": 13, "both": 13}
    assert r.left_out == {"left": 3, "right": 0, "both": 6}
    c = r.confusion
    assert c.total == 39 - 9
    assert c.labels == ("Reach", "Take", "Idle", "Approach", "Revolve", "PinInHole", None)
    i = c.labels.index
    assert c.counts[i("Reach"), i("Take")] == 1
    assert c.counts[i(None), i("Idle")] == 4
    assert c.counts[i("Approach"), i(None)] == 1
    assert c.counts[i("PinInHole"), i("Revolve")] == 1
    assert c.counts[i(None), i(None)] == 0
    assert c.accuracy == pytest.approx(100 * 23 / 30)
    # rows Reach 80, Take 100, Idle 100, Approach 66.7, PinInHole 75
    assert c.mean_row_accuracy == pytest.approx((80 + 100 + 100 + 200 / 3 + 75) / 5)

    left, right, both = (r.segments[ch] for ch in ("left", "right", "both"))
    assert left.edit == 100 and left.f1[0.5] == 100
    assert right.edit == 100 and right.f1[0.5] == 100      # IoU 9/13
    # both: [Approach, PinInHole] vs [Approach, Revolve, PinInHole]
    assert both.edit == pytest.approx(100 * 2 / 3)
    assert both.counts[0.5] == (2, 1, 0)
    assert both.f1[0.5] == pytest.approx(80.0)
    assert r.overall.counts[0.5] == (5, 1, 0)
    assert r.overall.f1[0.5] == pytest.approx(100 * 2 * 5 / 11)
    assert r.overall.edit == pytest.approx((100 + 100 + 200 / 3) / 3)
    assert (r.overall.truth_segments, r.overall.pred_segments) == (5, 6)
    assert r.notes == []


def test_evaluate_without_aliases_keeps_names_apart():
    truth, pred = _example()
    r = evaluate_channels(truth, pred)
    assert "Grasp" in r.confusion.labels and "Take" in r.confusion.labels
    assert r.segments["left"].edit == pytest.approx(50.0)


def test_evaluate_missing_channel_and_empty_channel():
    r = evaluate_channels({"left": ["Reach", "Reach"], "both": [N, N]},
                          {"left": ["Reach", "Reach"]})
    assert r.left_out == {"left": 0, "both": 2}
    assert any("both" in n for n in r.notes)
    # a channel without segments on either side does not count for the overall Edit
    assert r.segments["both"].truth_segments == 0
    assert r.overall.edit == 100.0
    r = evaluate_channels({"left": [N]}, {"left": [N]})
    assert r.overall.edit is None
    assert r.confusion.total == 0
    assert "-" in r.to_text()


def test_evaluate_length_mismatch():
    with pytest.raises(ValueError, match="left"):
        evaluate_channels({"left": ["a"]}, {"left": ["a", "a"]})


def test_report_text_and_dict():
    truth, pred = _example()
    r = evaluate_channels(truth, pred, aliases={"Grasp": "Take"})
    text = r.to_text()
    assert "a = Reach, b = Take, c = Idle, d = Approach, e = Revolve, " \
           "f = PinInHole, g = (none)" in text
    assert "Grasp" not in text and "Pin-in-hole" not in text
    assert "Precision %" in text and "Recall %" in text
    for head in ("Edit", "F1@10", "F1@25", "F1@50"):
        assert head in text
    overall = [ln for ln in text.splitlines() if ln.startswith("overall")]
    assert overall and overall[0].split()[-1] == f"{100 * 10 / 11:.1f}"
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert d["left_out"] == {"left": 3, "right": 0, "both": 6}
    assert d["segments"]["both"]["f1"]["50"] == pytest.approx(80.0)
    assert d["segments"]["both"]["counts"]["50"] == {"tp": 2, "fp": 1, "fn": 0}
    assert d["confusion"]["labels"][-1] is None
    assert d["overall"]["edit"] == pytest.approx(r.overall.edit)


# ------------------------------------------------------------ several recordings

class _Header:
    def __init__(self, hands):
        self.hands = hands


class _Result:
    """What evaluate_recordings reads of a ReasonResult."""

    def __init__(self, hands, truth, pred, source="rec"):
        self.header = _Header(hands)
        self.truth = truth
        self._pred = pred
        self.frames = len(next(iter(pred.values())))
        self.source = source

    def labels(self, ch):
        return self._pred.get(ch, [None] * self.frames)


def test_merge_channels_lays_recordings_end_to_end():
    from vrdemo.reasoner.evaluate import merge_channels
    two = _Result(("left", "right"), {"left": ["Grasp", "Reach"], "right": [N, N], "both": [N, "Pin-in-hole"]},
                  {"left": ["Take", "Reach"], "right": [N, "Idle"], "both": [N, "PinInHole"]})
    one = _Result(("left",), {"left": ["Reach"]}, {"left": ["Idle"]})
    truth, pred, starts = merge_channels([two, one])
    assert starts == [0, 2]
    # truth aliases become the rules' names; a channel the second lacks is no activity there
    assert truth == {"left": ["Take", "Reach", "Reach"], "right": [N, N, N], "both": [N, "PinInHole", N]}
    assert pred == {"left": ["Take", "Reach", "Idle"], "right": [N, "Idle", N], "both": [N, "PinInHole", N]}
    # a channel only a later recording has is no activity before it
    truth, pred, starts = merge_channels([one, two])
    assert truth["both"] == [N, N, "PinInHole"] and pred["right"] == [N, N, "Idle"]


def test_evaluate_recordings_scores_together_and_refuses_no_truth():
    from vrdemo.reasoner.evaluate import EvaluationError, evaluate_recordings
    recs = {"a": _Result(("left",), {"left": ["Reach", "Grasp"]}, {"left": ["Reach", "Take"]}, "a"),
            "b": _Result(("left",), {"left": ["Reach"]}, {"left": ["Release"]}, "b")}
    seen = []
    ev = evaluate_recordings(["a", "b"], recs.__getitem__, on_result=lambda r: seen.append(r.source))
    assert seen == ["a", "b"] and ev.recordings == 2 and ev.last is recs["b"]
    c = ev.report.confusion
    assert c.labels == ("Reach", "Take", "Release")
    assert c.counts.tolist() == [[1, 0, 1], [0, 1, 0], [0, 0, 0]]
    assert ev.report.segments["left"].truth_segments == 3          # per recording: Reach, Take | Reach
    recs["c"] = _Result(("left",), None, {"left": ["Reach"]}, "c")
    seen.clear()
    with pytest.raises(EvaluationError, match="^c: has no `truth` labels"):
        evaluate_recordings(["a", "c", "b"], recs.__getitem__, on_result=lambda r: seen.append(r.source))
    assert seen == ["a"]                                            # b is never reasoned


def test_no_activity_is_scored_with_the_frames_left_out_and_table_5_is_averaged():
    truth = {"left": ["Reach", "Reach", None, None, None, "Take", "PutSomethingSomewhere"]}
    pred = {"left": ["Reach", None, None, None, "Reach", "Take", "PutSomethingSomewhere"]}
    r = evaluate_channels(truth, pred)
    assert r.left_out == {"left": 2}
    na = r.no_activity()
    # right: the 2 frames left out; 1 frame of none labelled Reach, 1 of Reach labelled none
    assert (na.frames, na.false_activities, na.missed) == (3, 1, 1)
    assert na.precision == pytest.approx(2 / 3) and na.recall == pytest.approx(2 / 3)
    # the mean is over table 5's classes only (PutSomethingSomewhere is not one of them)
    p, rec, classes = r.macro()
    assert classes == ("Reach", "Take") and p == pytest.approx(75.0) and rec == pytest.approx(75.0)
    text = r.to_text()
    (row,) = [ln for ln in text.splitlines() if ln.startswith("(none)")]
    assert row.split() == ["(none)", "66.7", "66.7", "66.7", "3"]
    assert "Mean over table 5's Reach, Take: precision 75.0 %, recall 75.0 %" in text
    assert "1 frames whose truth names none were labelled an activity, 1 frames of an activity" in text
    d = json.loads(json.dumps(r.to_dict()))
    assert d["no_activity"]["false_activities"] == 1 and d["no_activity"]["frames"] == 3
    assert d["macro"] == {"precision": pytest.approx(75.0), "recall": pytest.approx(75.0),
                          "classes": ["Reach", "Take"]}


def test_an_activity_on_hand_and_two_hand_channels_is_also_scored_on_each():
    # Idle is a hand activity and a two-hand one (tables 2 and 4): the pooled row hides a
    # two-hand Idle that is often wrong, so each kind of channel gets its own row too
    truth = {"left": ["Idle", "Idle", "Take", "Take"], "right": ["Idle", "Idle", "Idle", "Take"],
             "both": [None, None, None, "Idle"]}
    pred = {"left": ["Idle", "Idle", "Take", "Take"], "right": ["Idle", "Idle", "Idle", "Idle"],
            "both": [None, "Idle", "Idle", "Idle"]}
    r = evaluate_channels(truth, pred)
    kinds = {(k.activity, k.channel): k for k in r.by_kind}
    assert set(kinds) == {("Idle", "hand"), ("Idle", "both")}          # Take is on hands only
    hand, both = kinds[("Idle", "hand")], kinds[("Idle", "both")]
    assert (hand.precision, hand.recall, hand.support) == (pytest.approx(5 / 6), 1.0, 5)
    assert (both.precision, both.recall, both.support) == (pytest.approx(1 / 3), 1.0, 1)
    pooled = r.confusion.per_class()["Idle"]
    assert pooled.precision == pytest.approx(6 / 9) and pooled.support == 6
    section = r.to_text().split("Each kind of channel on its own", 1)[1].split("\n\n", 1)[0]
    rows = {tuple(ln.split()[:2]): ln.split()[2:] for ln in section.splitlines()[2:]}
    assert set(rows) == {("Idle", "hand"), ("Idle", "both")}
    assert rows[("Idle", "both")] == ["33.3", "100.0", "50.0", "1"]
    assert rows[("Idle", "hand")] == ["83.3", "100.0", "90.9", "5"]
    d = json.loads(json.dumps(r.to_dict()))
    assert d["by_kind"] == [
        {"activity": "Idle", "channel": "hand", "precision": pytest.approx(5 / 6), "recall": 1.0,
         "f1": pytest.approx(10 / 11), "support": 5},
        {"activity": "Idle", "channel": "both", "precision": pytest.approx(1 / 3), "recall": 1.0,
         "f1": pytest.approx(0.5), "support": 1}]


def test_a_tolerance_leaves_the_frames_near_a_change_of_the_truth_unscored():
    truth = {"left": ["Idle"] * 5 + ["Reach"] * 5 + ["Take"] * 5}
    pred = {"left": ["Idle"] * 6 + ["Reach"] * 3 + ["Take"] * 6}      # one frame late, then one early
    strict = evaluate_channels(truth, pred)
    assert strict.confusion.total == 15 and strict.near_boundary == {}
    loose = evaluate_channels(truth, pred, tolerance=1)
    # frames 4, 5 and 9, 10 are within one frame of a change: not scored; the rest are right
    assert loose.confusion.total == 11 and loose.near_boundary == {"left": 4}
    assert loose.confusion.accuracy == 100.0 and strict.confusion.accuracy < 100.0
    assert "Not scored: 4 frames within 1" in loose.to_text()
    assert loose.to_dict()["tolerance"] == 1
    # recordings laid end to end: a change across the cut is no change of the truth
    two = evaluate_channels({"left": ["Idle"] * 4 + ["Reach"] * 4}, {"left": ["Idle"] * 4 + ["Reach"] * 4},
                            starts=[4], tolerance=1)
    assert two.near_boundary == {"left": 0}
