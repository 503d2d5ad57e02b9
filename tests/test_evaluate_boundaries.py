"""Boundary offsets (the bar: boundaries within 3 frames of the truth's at the median).

Tiny hand-made label lists whose offsets are known by hand, then the report
and the command line on a shipped example.
"""
import json
from pathlib import Path

import numpy as np
import pytest

from vrdemo.reasoner.evaluate import (
    BOUNDARY_BAR, BOUNDARY_WINDOW, boundaries_of, boundary_offsets, boundary_scores,
    boundary_verdict, evaluate_channels)

N = None
EXAMPLES = Path(__file__).parent.parent / "sim" / "examples"


def run_of(n, *segments):
    """``n`` frames of no activity with ``(label, start, end_exclusive)`` runs painted in."""
    out = [N] * n
    for label, s, e in segments:
        out[s:e] = [label] * (e - s)
    return out


def only(scores, activity, channel="hand"):
    (s,) = [x for x in scores if x.activity == activity and x.channel == channel]
    return s


# ------------------------------------------------------------ boundaries and offsets

def test_boundaries_leave_out_the_recordings_edges():
    b = boundaries_of(run_of(10, ("Take", 0, 4), ("Reach", 4, 7), ("Idle", 8, 10)))
    # Take starts at the file's first frame and Idle ends at its last: neither is a transition
    assert {k: v.tolist() for k, v in b.items()} == {
        ("Take", "end"): [4], ("Reach", "start"): [4], ("Reach", "end"): [7], ("Idle", "start"): [8]}


def test_early_prediction_is_negative():
    truth = run_of(40, ("Take", 10, 20))
    pred = run_of(40, ("Take", 8, 18))
    o = boundary_offsets(truth, pred)
    assert o[("Take", "start")][0].tolist() == [-2.0] and o[("Take", "end")][0].tolist() == [-2.0]
    s = only(boundary_scores([("left", truth, pred)]), "Take")
    assert (s.truth, s.matched, s.missed, s.predicted, s.spurious) == (2, 2, 0, 2, 0)
    assert (s.median, s.median_abs, s.p90_abs) == (-2.0, 2.0, 2.0)
    assert s.within() and s.within(2.0) and not s.within(1.5)


def test_late_prediction_is_positive_and_fails_the_bar():
    truth = run_of(40, ("Release", 10, 20))
    pred = run_of(40, ("Release", 15, 25))
    s = only(boundary_scores([("right", truth, pred)]), "Release")
    assert (s.median, s.median_abs, s.median_start, s.median_end) == (5.0, 5.0, 5.0, 5.0)
    assert not s.within(BOUNDARY_BAR)
    assert boundary_verdict([s]) == (False, ["Release (hand)"])


def test_missed_boundary_is_counted_not_given_a_number():
    # the second Reach has no predicted Reach within the window: two missed, not two huge offsets
    truth = run_of(200, ("Reach", 10, 20), ("Reach", 100, 110))
    pred = run_of(200, ("Reach", 11, 21))
    s = only(boundary_scores([("left", truth, pred)]), "Reach")
    assert (s.truth, s.matched, s.missed) == (4, 2, 2)
    assert (s.truth_start, s.matched_start, s.truth_end, s.matched_end) == (2, 1, 2, 1)
    assert (s.median, s.median_abs, s.p90_abs) == (1.0, 1.0, 1.0)
    # nothing matched at all: no median, and the bar is not met
    s = only(boundary_scores([("left", truth, run_of(200))]), "Reach")
    assert (s.matched, s.median_abs, s.median, s.p90_abs) == (0, None, None, None)
    assert not s.within() and boundary_verdict([s]) == (False, ["Reach (hand)"])


def test_window_edge_and_nearest_and_ties():
    truth = run_of(200, ("Take", 50, 150))
    at_edge = run_of(200, ("Take", 50 + BOUNDARY_WINDOW, 150))
    beyond = run_of(200, ("Take", 51 + BOUNDARY_WINDOW, 150))
    assert boundary_offsets(truth, at_edge)[("Take", "start")][0].tolist() == [float(BOUNDARY_WINDOW)]
    assert np.isnan(boundary_offsets(truth, beyond)[("Take", "start")][0]).all()
    assert boundary_offsets(truth, at_edge, window=5)[("Take", "start")][2] == 1     # spurious then
    # the nearest of several predicted starts; of two equally far, the earlier
    near = run_of(200, ("Take", 44, 46), ("Take", 53, 150))
    assert boundary_offsets(truth, near)[("Take", "start")][0].tolist() == [3.0]
    tie = run_of(200, ("Take", 47, 49), ("Take", 53, 150))
    assert boundary_offsets(truth, tie)[("Take", "start")][0].tolist() == [-3.0]


def test_starts_match_starts_and_ends_match_ends():
    # a predicted end of Take right at the true start does not count for the start
    truth = run_of(100, ("Take", 40, 60))
    pred = run_of(100, ("Take", 5, 40), ("Take", 45, 60))
    o = boundary_offsets(truth, pred)
    assert o[("Take", "start")][0].tolist() == [5.0]        # 45, not the end at 40
    assert o[("Take", "end")][0].tolist() == [0.0]
    assert o[("Take", "start")][1:] == (2, 1)                 # starts 5 and 45; 5 is 35 away: spurious
    assert o[("Take", "end")][1:] == (2, 0)                   # ends 40 and 60; 40 is 20 from 60
    # and an activity only matches itself
    other = run_of(100, ("Reach", 40, 60))
    s = boundary_scores([("left", truth, other)])
    assert only(s, "Take").matched == 0 and only(s, "Reach").truth == 0
    assert only(s, "Reach").spurious == 2


def test_hands_pool_and_both_is_its_own_kind():
    truth = run_of(50, ("Idle", 10, 30))
    left = run_of(50, ("Idle", 9, 29))          # -1, -1
    right = run_of(50, ("Idle", 13, 33))        # +3, +3
    scores = boundary_scores([("left", truth, left), ("right", truth, right), ("both", truth, truth)],
                             order=("Reach", "Idle"))
    assert [(s.activity, s.channel) for s in scores] == [("Idle", "hand"), ("Idle", "both")]
    hand, both = scores
    assert (hand.truth, hand.median, hand.median_abs) == (4, 1.0, 2.0)
    assert (both.truth, both.median_abs) == (2, 0.0)


def test_rows_follow_the_report_order_then_alphabetically():
    truth = run_of(60, ("Zed", 5, 10), ("Take", 15, 20), ("Reach", 25, 30), ("Apple", 35, 40))
    scores = boundary_scores([("left", truth, truth)], order=("Reach", "Take"))
    assert [s.activity for s in scores] == ["Reach", "Take", "Apple", "Zed"]


# ------------------------------------------------------------ several recordings

def test_two_recordings_laid_end_to_end_are_scored_apart():
    # recording A ends in Reach, B begins with Take: laid end to end, the join looks like a
    # Reach end and a Take start, which no person made; each is one file's edge and not counted
    a_t = run_of(20, ("Take", 5, 10), ("Reach", 10, 20))
    a_p = run_of(20, ("Take", 3, 8), ("Reach", 8, 20))         # Take early by 2 (start, end)
    b_t = run_of(20, ("Take", 0, 10))
    b_p = run_of(20, ("Take", 2, 14))                           # B's predicted start is spurious, end +4
    truth, pred = {"left": a_t + b_t}, {"left": a_p + b_p}
    apart = evaluate_channels(truth, pred, starts=[0, 20])
    take = only(apart.boundaries, "Take")
    # A: start -2, end -2; B: its Take ends at 10 (+4), its start is the file's first frame
    assert (take.truth, take.matched, take.predicted, take.spurious) == (3, 3, 4, 1)
    assert (take.median, take.median_abs) == (-2.0, 2.0)
    assert take.median_start == -2.0 and take.median_end == 1.0
    assert (take.truth_start, take.matched_start, take.truth_end, take.matched_end) == (1, 1, 2, 2)
    assert only(apart.boundaries, "Reach").truth == 1           # its start in A only
    together = evaluate_channels(truth, pred)
    assert only(together.boundaries, "Reach").truth == 2        # the join counted as an end
    assert only(together.boundaries, "Take").truth == 4


def test_pooled_over_recordings_median_and_90th_percentile():
    early = (run_of(30, ("Take", 10, 20)), run_of(30, ("Take", 8, 18)))     # -2, -2
    late = (run_of(30, ("Take", 10, 20)), run_of(30, ("Take", 14, 24)))     # +4, +4
    r = evaluate_channels({"left": early[0] + late[0]}, {"left": early[1] + late[1]}, starts=[0, 30])
    s = only(r.boundaries, "Take")
    assert (s.truth, s.matched, s.median, s.median_abs) == (4, 4, 1.0, 3.0)
    assert s.p90_abs == pytest.approx(float(np.percentile([2, 2, 4, 4], 90)))
    assert s.within() and r.boundary_verdict() == (True, [])


# ------------------------------------------------------------ the report

def test_report_text_and_json_carry_the_boundary_table():
    truth = {"left": run_of(40, ("Take", 10, 20)), "both": run_of(40, ("Approach", 12, 30))}
    pred = {"left": run_of(40, ("Take", 6, 20)), "both": run_of(40, ("Approach", 13, 31))}
    r = evaluate_channels(truth, pred)
    text = r.to_text()
    lines = text.splitlines()
    (head,) = [i for i, ln in enumerate(lines) if ln.startswith("Activity") and "Matched" in ln]
    take, approach = lines[head + 1].split(), lines[head + 2].split()
    # Take: start -4, end 0 -> median -2, |median| 2; Approach +1, +1
    # columns: bar |off| (over all), |off| and signed median (over the matched)
    assert take[:8] == ["Take", "hand", "2", "2", "2", "2.0", "2.0", "-2.0"] and take[-1] == "yes"
    assert take[8:12] == ["-4.0", "(1/1)", "0.0", "(1/1)"]             # start, end: median (matched/true)
    assert approach[:2] == ["Approach", "both"] and approach[-1] == "yes"
    assert f"within {BOUNDARY_WINDOW} frames" in text
    assert "Boundaries within 3 frames of the truth's at the median: met" in text
    d = json.loads(json.dumps(r.to_dict()))
    rows = {(b["activity"], b["channel"]): b for b in d["boundaries"]}
    assert rows[("Take", "hand")]["median"] == -2.0 and rows[("Take", "hand")]["median_start"] == -4.0
    assert rows[("Take", "hand")]["within_bar"] is True and rows[("Take", "hand")]["missed"] == 0
    assert rows[("Take", "hand")]["matched_start"] == 1 and rows[("Take", "hand")]["truth_end"] == 1
    assert d["boundary_bar"] == {"frames": BOUNDARY_BAR, "window": BOUNDARY_WINDOW,
                                 "met": True, "failing": []}
    worse = evaluate_channels(truth, {"left": run_of(40, ("Take", 2, 20)), "both": pred["both"]})
    assert "not met: Take (hand)" in worse.to_text()
    assert worse.to_dict()["boundary_bar"]["failing"] == ["Take (hand)"]


def test_aliases_are_applied_before_boundaries():
    truth = {"left": run_of(20, ("Grasp", 5, 10))}
    pred = {"left": run_of(20, ("Take", 5, 10))}
    r = evaluate_channels(truth, pred, aliases={"Grasp": "Take"})
    assert [(b.activity, b.matched, b.median_abs) for b in r.boundaries] == [("Take", 2, 0.0)]


# ------------------------------------------------------------ the command line

def test_evaluate_command_prints_and_writes_the_boundaries(capsys):
    from vrdemo.cli import main
    ex = str(EXAMPLES / "truss_p1.jsonl.gz")
    assert main(["evaluate", ex]) == 0
    out = capsys.readouterr().out
    assert "Boundaries (offset in frames" in out
    assert "Boundaries within 3 frames of the truth's at the median: " in out
    assert main(["evaluate", ex, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    rows = d["boundaries"]
    # the example has hand and two-hand activities with boundaries; every row has its fields
    assert {"hand", "both"} <= {b["channel"] for b in rows}
    assert {"Reach", "Take", "Release"} <= {b["activity"] for b in rows if b["channel"] == "hand"}
    for b in rows:
        assert set(b) >= {"activity", "channel", "truth", "matched", "missed", "median_abs",
                          "median", "p90_abs", "within_bar"}
        assert 0 <= b["matched"] <= b["truth"]
        if b["matched"]:
            assert 0 <= b["median_abs"] <= b["p90_abs"] <= BOUNDARY_WINDOW
    assert d["boundary_bar"]["met"] == (not d["boundary_bar"]["failing"])


def test_the_bar_counts_missed_boundaries_as_beyond_the_window():
    # three Reaches: one matched exactly, two missed; the matched one alone would pass
    truth = run_of(400, ("Reach", 10, 20), ("Reach", 100, 110), ("Reach", 200, 210))
    pred = run_of(400, ("Reach", 10, 20))
    s = only(boundary_scores([("left", truth, pred)]), "Reach")
    assert (s.truth, s.matched, s.median_abs) == (6, 2, 0.0)
    assert s.median_abs_all is None and not s.within()
    # two of three matched within 2 frames: the median over all six is 2
    pred = run_of(400, ("Reach", 10, 20), ("Reach", 102, 112))
    s = only(boundary_scores([("left", truth, pred)]), "Reach")
    assert (s.matched, s.median_abs_all) == (4, 2.0) and s.within()
    assert s.to_dict()["median_abs_all"] == 2.0
