"""The rest stage: two-hand changes move to the pair's rests; chunks, frames and the plain rule agree."""
import numpy as np
import pytest

from vrdemo.reasoner.pipeline import reason
from vrdemo.reasoner.rests import PAIR_FLAGS, RestRefiner, pair_rest, refine_rests, rest_snaps, rest_takes
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.tree import load_model
from vrdemo.sim.examples import example_path

SNAP = np.array([False, True, True, True])            # 0 an idle activity, 1..3 activities that move
TAKE = np.array([[-1, -1, -1], [1, 0, 0], [1, 1, 0], [1, -1, 1]])


def reference(codes, speed, rest, flags, W):
    """The rule written plainly: each change, in order, to the slowest frame of the nearest rest run."""
    out, fl = codes.copy(), flags.copy()
    n = len(codes)
    for t in range(1, n):
        x, y = codes[t - 1], codes[t]
        if x == y or x < 0 or y < 0 or not (SNAP[x] and SNAP[y]):
            continue
        lo, hi = max(0, t - W), min(n - 1, t + W)
        runs, j = [], lo
        while j <= hi:                                  # the runs of rest frames inside the window
            if rest[j]:
                k = j
                while k + 1 <= hi and rest[k + 1]:
                    k += 1
                runs.append(j + int(np.argmin(speed[j:k + 1])))
                j = k + 1
            else:
                j += 1
        if not runs:
            continue
        c = min(runs, key=lambda r: abs(r - t))         # the first of equally near ones
        if c > t:
            lab, span = out[t - 1], range(t, c)
        else:
            lab, span = out[t], range(t - 1, c - 1, -1)
        for k in span:
            if out[k] < 0 or not SNAP[out[k]]:
                break
            out[k] = lab
            fl[k] = np.where(TAKE[lab] >= 0, TAKE[lab], fl[k])
    return out, fl


def sample(n, rng):
    codes = np.repeat(rng.integers(-1, 4, n // 6 + 1), rng.integers(1, 14, n // 6 + 1))[:n]
    codes = np.concatenate([codes, np.full(max(0, n - len(codes)), 2)])
    speed = np.abs(np.cumsum(rng.normal(0, 0.01, n))) + rng.uniform(0, 0.004, n)
    rest = speed < np.quantile(speed, 0.3)
    flags = rng.integers(0, 2, (n, 3))
    return codes, speed, rest, flags


@pytest.mark.parametrize("W", [0, 1, 5, 17])
def test_chunks_and_frames_give_the_plain_rule(W):
    rng = np.random.default_rng(11)
    codes, speed, rest, flags = sample(900, rng)
    want, want_f = reference(codes, speed, rest, flags, W)
    assert (want != codes).sum() > (20 if W > 1 else -1)     # changes do move
    got = refine_rests(codes, speed, rest, flags, SNAP, TAKE, W)
    assert np.array_equal(got[0], want) and np.array_equal(got[1], want_f)
    r = RestRefiner(SNAP, TAKE, W)                           # chunks of random sizes
    parts, s = [], 0
    while s < len(codes):
        e = s + int(rng.integers(1, 60))
        parts.append(r.push_chunk(codes[s:e], speed[s:e], rest[s:e], flags[s:e]))
        s = e
    parts.append(r.flush())
    assert np.array_equal(np.concatenate([p[0] for p in parts]), want)
    assert np.array_equal(np.concatenate([p[1] for p in parts]), want_f)
    r = RestRefiner(SNAP, TAKE, W)                           # one frame at a time, 2 W frames later
    out = []
    for i in range(len(codes)):
        f = r.push(int(codes[i]), float(speed[i]), bool(rest[i]), flags[i].tolist())
        assert (f is None) == (i < 2 * W)
        if f is not None:
            out.append(f)
    out += r.flush_frames()
    assert [c for c, _ in out] == want.tolist()
    assert [f for _, f in out] == want_f.tolist()


def test_only_changes_between_moving_two_hand_activities_move():
    #            Idle  Approach ......... Revolve ........ none
    codes = np.array([0, 0, 1, 1, 1, 2, 2, 2, 2, -1, -1])
    speed = np.array([.001, .001, .2, .1, .05, .03, .01, .02, .1, .001, .001])
    rest = speed < 0.015
    flags = np.zeros((11, 3), np.int64)
    c, f = refine_rests(codes, speed, rest, flags, SNAP, TAKE, 4)
    assert c.tolist() == [0, 0, 1, 1, 1, 1, 2, 2, 2, -1, -1]     # Idle->Approach and Revolve->none stay
    assert f[5].tolist() == [1, 0, 0]                           # the frame Approach took: its definition's flags


def test_the_stage_reads_its_activities_and_flags_from_the_rules():
    rules = load_rules()
    classes = load_model(None, rules).classes
    snap, take = rest_snaps(rules, classes), rest_takes(rules, classes)
    assert {classes[i] for i in np.flatnonzero(snap)} == {"Approach", "Revolve", "PinInHole"}
    names = [a for a, _ in PAIR_FLAGS]
    assert names == ["ObjectDistance", "CollideFlag", "ConnectFlag"]
    assert take[classes.index("Revolve")].tolist() == [1, 1, 0]
    assert take[classes.index("PinInHole")].tolist() == [1, -1, 1]     # its definition names no Collide-flag


def test_the_pair_rests_where_both_hands_are_below_the_moving_off_thresholds():
    th = {"speed_off": 0.02, "angular_off": 0.3, "rest_lever": 0.15}
    assert pair_rest((0.01, 0.015), (0.1, 0.2), th) == (True, pytest.approx(0.015 + 0.15 * 0.2))
    assert pair_rest((0.01, 0.03), (0.1, 0.2), th)[0] is False
    rest, speed = pair_rest(np.array([[0.01, 0.015], [0.01, 0.01]]), np.array([[0.1, 0.2], [0.4, 0.0]]), th)
    assert rest.tolist() == [True, False] and speed == pytest.approx([0.045, 0.07])


def test_in_a_recording_turning_and_inserting_change_where_the_pair_rests():
    model = load_model(None, load_rules())
    res = reason(example_path("truss_p1"), model)
    both = res.labels("both")
    names = set(model.rules.with_role("idle"))
    changes = [i for i in range(1, len(both)) if both[i] != both[i - 1] and both[i] and both[i - 1]
               and both[i] not in names and both[i - 1] not in names]
    assert len(changes) >= 4                                   # two joins: Approach->Revolve->PinInHole
    truth = res.truth["both"]
    true_changes = [i for i in range(1, len(truth)) if truth[i] != truth[i - 1] and truth[i] and truth[i - 1]
                    and truth[i] not in names and truth[i - 1] not in names]
    # one change per true change (no flicker), each within a few frames of it
    assert len(changes) == len(true_changes)
    assert max(abs(a - b) for a, b in zip(changes, true_changes)) <= 8
