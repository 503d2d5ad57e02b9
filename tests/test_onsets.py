"""The onset stage: one step, run over chunks or frame by frame, gives the same labels (and its own copy of the
attributes)."""
import itertools

import numpy as np
import pytest

from vrdemo.reasoner.onsets import HAND_FIELDS, OnsetRefiner, onset_pairs, onset_takes, refine_onsets
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.tree import TRUE_VALUE, load_model

PAIRS = {0: {1, 2}, 3: {4}}
TAKES = {1: (1, 0, 1, 0), 2: (1, -1, 0, -1), 4: (1, 1, -1, 1)}
OBJECT_ROWS = [k for k, (_, f) in enumerate(HAND_FIELDS) if f in ("in_hand", "acted_on")]


def reference(codes, speed, attrs, pairs, takes, floor, max_back, settle=None, angular=None, turn=np.inf):
    """The rule written plainly over a whole recording (one hand).

    At a change from a still activity to a movement: if the hand moves at the
    short scale there (speed above ``floor``, or angular speed above ``turn``),
    the frames before it where it moves too are the movement's; if it does not,
    the still activity goes on (at most ``max_back`` frames in a row). At a
    change from a movement to a still activity, the mirror with the movement's
    floor ``settle``. ``attrs`` (n, 4): a frame given to a movement takes
    ``takes[y]`` in the stage's own copy (-1 nothing; an object row's 1 the
    object of the onset frame, or of the frame before a continued one, unless
    it has one). An unknown frame (-1) that holds and grips as the movement's
    take says stands for one of its still activities.
    """
    out, att = codes.copy(), attrs.copy()
    settle = floor if settle is None else settle
    angular = np.zeros(len(codes)) if angular is None else angular
    moving = {m for ms in pairs.values() for m in ms}

    def take(j, y, src):
        for r, v in enumerate(takes.get(y, (1, -1, -1, -1))):
            if r in OBJECT_ROWS:
                if v == 0:
                    att[j, r] = -1
                elif v == 1 and att[j, r] < 0:
                    att[j, r] = src[r]
            elif v >= 0:
                att[j, r] = v

    def still_of(c, j, y):
        if c == -1:
            held, grip = takes.get(y, (1, -1, -1, -1))[1], takes.get(y, (1, -1, -1, -1))[3]
            return (j >= 0 and y in moving and (held < 0 or (att[j, 1] >= 0) == (held == 1))
                    and (grip < 0 or att[j, 3] == grip))
        return y in pairs.get(c, ())

    prev, held = -1, 0
    for k in range(len(out)):
        x, y = prev, int(codes[k])
        prev = y
        if x == y:
            held = 0
            continue
        if x >= 0 and x in moving and still_of(y, k, x):
            if (speed[k] > settle or angular[k] > turn) and held < max_back:
                out[k] = x
                take(k, x, att[k - 1].copy())
                prev, held = x, held + 1
                continue
            j = k - 1
            while j >= max(0, k - max_back) and out[j] == x and speed[j] <= settle and angular[j] <= turn:
                out[j] = y
                j -= 1
        elif y >= 0 and y in moving and still_of(x, k - 1, y):
            if not (speed[k] > floor or angular[k] > turn) and held < max_back:
                out[k] = x
                prev, held = x, held + 1
                continue
            j = k - 1
            while (j >= max(0, k - max_back) and out[j] == x and (speed[j] > floor or angular[j] > turn)
                   and still_of(x, j, y)):
                out[j] = y
                take(j, y, attrs[k])
                j -= 1
        held = 0
    return out, att


def sample(n, rng):
    """Runs of still and moving activities, speeds that rise and fall, turns now and then, attributes."""
    codes = np.repeat(rng.integers(-1, 5, n // 4 + 1), rng.integers(1, 9, n // 4 + 1))[:n]
    codes = np.concatenate([codes, np.zeros(max(0, n - len(codes)), int)])
    speed = np.abs(np.cumsum(rng.normal(0, 0.01, n))) + rng.uniform(0, 0.004, n)
    angular = rng.uniform(0, 0.2, n) * (rng.random(n) < 0.9) + rng.uniform(0, 1.0, n) * (rng.random(n) < 0.1)
    attrs = np.stack([rng.integers(0, 2, n), rng.integers(-1, 4, n), rng.integers(-1, 4, n),
                      rng.integers(0, 2, n)], 1)
    return (np.stack([codes, codes[::-1]], 1), np.stack([speed, speed[::-1]], 1),
            np.stack([angular, angular[::-1]], 1), np.stack([attrs, attrs[::-1]], 2))


@pytest.mark.parametrize("max_back", [0, 1, 4, 9])
def test_chunks_and_frames_give_the_plain_rule(max_back):
    rng = np.random.default_rng(5)
    codes, speed, angular, attrs = sample(1200, rng)
    plain = [reference(codes[:, h], speed[:, h], attrs[:, :, h], PAIRS, TAKES, 0.012, max_back, 0.016,
                       angular[:, h], 0.3) for h in range(2)]
    want, want_a = np.stack([p[0] for p in plain], 1), np.stack([p[1] for p in plain], 2)
    if max_back:
        onsets = np.isin(codes, list(PAIRS) + [-1]) & np.isin(want, [1, 2, 4])
        assert onsets.sum() > 15                       # frames before a movement where the hand moved
        ends = np.isin(codes, list(PAIRS)) & np.isin(want, [1, 2, 4])
        assert ends.sum() > 15                         # frames after it where it still moved
        late = np.isin(codes, [1, 2, 4]) & ~np.isin(want, [1, 2, 4])
        assert late.sum() > 5                          # movement frames where it had not set off, or stopped
        assert ((codes == -1) & (want >= 0)).sum() >= 8     # unknown frames that hold and grip as a movement does
        assert (want_a != attrs).any()                 # the stage's own copy of the attributes moved
    got = refine_onsets(codes, speed, attrs, PAIRS, TAKES, 0.012, max_back, 0.016, angular, 0.3)
    assert np.array_equal(got[0], want) and np.array_equal(got[1], want_a)
    # chunks of random sizes
    r = OnsetRefiner(PAIRS, 0.012, max_back, 2, TAKES, 0.016, 0.3)
    got_c, got_a, s = [], [], 0
    while s < len(codes):
        e = s + int(rng.integers(1, 40))
        c, a = r.push_chunk(codes[s:e], speed[s:e], angular[s:e], attrs[s:e])
        got_c.append(c)
        got_a.append(a)
        s = e
    c, a = r.flush()
    assert np.array_equal(np.concatenate(got_c + [c]), want)
    assert np.array_equal(np.concatenate(got_a + [a]), want_a)
    # one frame at a time: each frame comes out max_back frames later (at least one)
    r = OnsetRefiner(PAIRS, 0.012, max_back, 2, TAKES, 0.016, 0.3)
    out_c, out_a = [], []
    for i in range(len(codes)):
        f = r.push(codes[i].tolist(), speed[i].tolist(), angular[i].tolist(), attrs[i].tolist())
        assert (f is None) == (i < max(1, max_back))
        if f is not None:
            out_c.append(f[0])
            out_a.append(f[1])
    assert len(out_c) == len(codes) - max(1, max_back)
    c, a = r.flush()
    assert np.array_equal(np.array(out_c + c.tolist()), want)
    assert np.array_equal(np.array(out_a + a.tolist()), want_a)


def test_a_movement_takes_back_the_frames_where_the_hand_had_set_off():
    codes = np.array([[3]] * 8 + [[4]] * 3)
    speed = np.array([[0.02], [0.01], [0.001], [0.006], [0.007], [0.009], [0.012], [0.02],
                      [0.05], [0.06], [0.07]])
    attrs = np.zeros((11, 4, 1), np.int64)
    attrs[:, 1] = attrs[:, 2] = -1
    attrs[8:, 0], attrs[8:, 1] = 1, 2                  # the movement moves, holding object 2

    def refined(pairs, max_back):
        c, a = refine_onsets(codes, speed, attrs, pairs, TAKES, 0.005, max_back)
        return c[:, 0].tolist(), a[:, :, 0].tolist()

    # back from the onset (frame 8) while the hand moves over the floor: 7..3 (frame 2 is at rest)
    got, att = refined(PAIRS, 10)
    assert got == [3, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4]
    # in the stage's copy the relabelled frames move and hold the movement's object (TAKES[4])
    assert att[3:8] == [[1, 2, -1, 1]] * 5 and att[:3] == [[0, -1, -1, 0]] * 3 and att[8:] == attrs[8:, :, 0].tolist()
    got, att = refined(PAIRS, 2)
    assert got == [3] * 6 + [4] * 5 and att[6:8] == [[1, 2, -1, 1]] * 2 and att[5] == [0, -1, -1, 0]
    # no pair: nothing moves
    assert refined({0: {1}}, 10) == (codes[:, 0].tolist(), attrs[:, :, 0].tolist())


def test_a_movement_the_trees_saw_early_starts_where_the_hand_sets_off():
    # the trees' longer window sees a brisk movement coming before it begins (frame 3); over the
    # short window the hand is still at rest until frame 6: frames 3..5 stay the still activity
    codes = np.array([[3]] * 3 + [[4]] * 8)
    speed = np.array([[0.001], [0.002], [0.001], [0.002], [0.003], [0.004], [0.03], [0.2], [0.5], [0.6], [0.6]])
    attrs = np.zeros((11, 4, 1), np.int64)
    attrs[:, 1], attrs[:, 2] = 2, -1
    c, _ = refine_onsets(codes, speed, attrs, PAIRS, TAKES, 0.02, 10)
    assert c[:, 0].tolist() == [3] * 6 + [4] * 5
    # a hand that turns sets off too, though its linear speed is low
    turning = np.zeros((11, 1))
    turning[3:] = 0.8
    c, _ = refine_onsets(codes, speed, attrs, PAIRS, TAKES, 0.02, 10, angular=turning, turn=0.3)
    assert c[:, 0].tolist() == [3] * 3 + [4] * 8
    # never more than max_back frames in a row: then the movement starts after all
    c, _ = refine_onsets(codes, speed, attrs, PAIRS, TAKES, 0.02, 2)
    assert c[:, 0].tolist() == [3] * 5 + [4] * 6


def test_the_packaged_rules_pair_still_and_moving_activities():
    rules = load_rules()
    classes = load_model(None, rules).classes
    pairs = onset_pairs(rules, classes)
    named = {classes[s]: {classes[m] for m in ms} for s, ms in pairs.items()}
    assert "Reach" in named["Idle"] and "PutSomethingSomewhere" in named["Take"]
    for s, ms in pairs.items():
        assert s not in ms


def _values(column):
    """The attribute values of one frame's column (rows of HAND_FIELDS), as the rules spell them."""
    rules = load_rules()
    out = {}
    for (att, _), v in zip(HAND_FIELDS, column):
        true = TRUE_VALUE[att]
        false = next(x for x in rules.attribute(att).values if x != true)
        out[att] = true if (v >= 0 if att.startswith("Object") else v == 1) else false
    return out


def test_a_relabelled_frame_meets_its_new_definition():
    """For every pair of the packaged rules and every still frame the tree could label x: after the
    onset it meets y's definition, and an object it takes is the one of y's first frame."""
    rules = load_rules()
    classes = load_model(None, rules).classes
    pairs, takes = onset_pairs(rules, classes), onset_takes(rules, classes)
    defs = {a.name: a for a in rules.activities_for("hand")}
    checked = 0
    for x, ys in pairs.items():
        for y in ys:
            dx, dy = defs[classes[x]], defs[classes[y]]
            for bits in itertools.product((0, 1), repeat=4):
                still = [b if r not in OBJECT_ROWS else (5 if b else -1) for r, b in enumerate(bits)]
                if not dx.matches(_values(still)):
                    continue
                for bits_y in itertools.product((0, 1), repeat=4):
                    first = [b if r not in OBJECT_ROWS else (7 if b else -1) for r, b in enumerate(bits_y)]
                    if not dy.matches(_values(first)) or first[0] != 1:    # the movement moves
                        continue
                    attrs = np.array([still, still, first], np.int64)[:, :, None]
                    c, a = refine_onsets(np.array([[x], [x], [y]]), np.array([[0.0], [0.01], [0.05]]), attrs,
                                         pairs, takes, 0.005, 5)
                    assert c[:, 0].tolist() == [x, y, y]
                    got = a[1, :, 0].tolist()
                    assert dy.matches(_values(got)), (classes[x], classes[y], still, got)
                    assert got[0] == 1                                      # it moves
                    for r in OBJECT_ROWS:              # its own object, the movement's, or Null
                        assert got[r] in (still[r], first[r])
                        if still[r] >= 0 and got[r] >= 0:
                            assert got[r] == still[r]  # an object it had is kept
                    assert a[0, :, 0].tolist() == still                     # the frame at rest is untouched
                    checked += 1
    assert checked >= 3                                     # Idle->Reach, Idle->Release, Take->Put at least


def test_a_frame_given_to_a_reach_acts_on_the_reach_object():
    rules = load_rules()
    classes = load_model(None, rules).classes
    idle, reach = classes.index("Idle"), classes.index("Reach")
    attrs = np.array([[0, -1, -1, 0], [0, -1, -1, 0], [1, -1, 4, 0], [1, -1, 4, 0]], np.int64)[:, :, None]
    c, a = refine_onsets(np.array([[idle], [idle], [reach], [reach]]), np.array([[0.0], [0.01], [0.05], [0.1]]),
                         attrs, onset_pairs(rules, classes), onset_takes(rules, classes), 0.005, 5)
    assert c[:, 0].tolist() == [idle, reach, reach, reach]
    assert a[1, :, 0].tolist() == [1, -1, 4, 0]           # Move, Null, the reach's object 4, Open


def test_a_movement_keeps_its_last_frames_while_the_hand_still_moves():
    # PutSomethingSomewhere (1) comes to rest; the tree says Take (0) from frame 3, the hand moves over
    # the floor to frame 6
    codes = np.array([[1], [1], [1], [0], [0], [0], [0], [0]])
    speed = np.array([[0.08], [0.05], [0.03], [0.015], [0.009], [0.006], [0.007], [0.004]])
    attrs = np.zeros((8, 4, 1), np.int64)
    attrs[:, 1], attrs[:, 2], attrs[:, 3] = 5, -1, 1      # holding object 5, acting on nothing, closed
    attrs[:3, 0] = 1                                      # moving while the tree says the movement
    c, a = refine_onsets(codes, speed, attrs, {0: {1}}, {1: (1, 1, -1, 1)}, floor=0.005, max_back=4)
    assert c[:, 0].tolist() == [1, 1, 1, 1, 1, 1, 1, 0]
    assert a[:, 0, 0].tolist() == [1, 1, 1, 1, 1, 1, 1, 0]    # in the stage's copy those frames move
    assert (a[:, 1, 0] == 5).all()
    # and the mirror: the trees' window still says moving after the hand stopped (frames 2, 3)
    codes = np.array([[1]] * 4 + [[0]] * 4)
    speed = np.array([[0.08], [0.03], [0.003], [0.002], [0.002], [0.001], [0.001], [0.001]])
    c, _ = refine_onsets(codes, speed, attrs, {0: {1}}, {1: (1, 1, -1, 1)}, floor=0.005, max_back=4)
    assert c[:, 0].tolist() == [1, 1, 0, 0, 0, 0, 0, 0]


def test_frames_unknown_only_for_not_moving_yet_are_the_movements():
    # a hand holding object 5 sets off towards object 9: its speed rises through frames 1..5,
    # but it is NotMove there, and acting on 9 while holding 5 (NotMove, Something, Something,
    # Close) is defined by no activity: unknown (-1). The movement is PutSomethingSomewhere from
    # frame 6, and at its end the hand slows down, still acting on 9: unknown again.
    rules = load_rules()
    classes = load_model(None, rules).classes
    take, put = classes.index("Take"), classes.index("PutSomethingSomewhere")
    codes = np.array([take] * 2 + [-1] * 4 + [put] * 3 + [-1] * 3 + [take] * 2)[:, None]
    speed = np.array([0.003, 0.006, 0.012, 0.02, 0.028, 0.036, 0.05, 0.06, 0.05,
                      0.03, 0.018, 0.02, 0.01, 0.004])[:, None]
    attrs = np.tile([0, 5, 9, 1], (14, 1))
    attrs[:2, 2] = attrs[12:, 2] = -1                     # acting on nothing while it holds still
    attrs[6:9, 0] = 1                                     # Moving in the movement
    c, a = refine_onsets(codes, speed, attrs[:, :, None].astype(np.int64), onset_pairs(rules, classes),
                         onset_takes(rules, classes), 0.005, 10, 0.015)
    # back from frame 6 over the unknown frames where the hand moves (not into the Take before
    # them); forward from the movement while it still moves over settle_floor (to 11)
    assert c[:, 0].tolist() == [take] * 2 + [put] * 10 + [take, take]
    assert (a[2:12, 0, 0] == 1).all() and (a[:, 1, 0] == 5).all()   # in the stage's copy they move, holding 5


def test_an_unknown_frame_that_holds_nothing_is_not_a_carrys():
    # a closed empty hand acting on 9 (unknown) cannot be the onset of carrying object 5
    rules = load_rules()
    classes = load_model(None, rules).classes
    put = classes.index("PutSomethingSomewhere")
    codes = np.array([-1, -1, put, put])[:, None]
    attrs = np.array([[0, -1, 9, 1], [0, -1, 9, 1], [1, 5, -1, 1], [1, 5, -1, 1]], np.int64)[:, :, None]
    c, _ = refine_onsets(codes, np.array([0.01, 0.02, 0.05, 0.06])[:, None], attrs,
                         onset_pairs(rules, classes), onset_takes(rules, classes), 0.005, 10)
    assert c[:, 0].tolist() == [-1, -1, put, put]


def test_each_movement_comes_to_rest_at_its_own_floor():
    # the same fall of speed after two movements: a carry (class 1, floor 0.008) keeps
    # frames down to 0.009, a retreat (class 2, floor 0.015) only the first
    pairs, takes = {0: {1, 2}}, {1: (1, -1, -1, -1), 2: (1, -1, -1, -1)}
    speed = np.array([0.05, 0.03, 0.02, 0.012, 0.009, 0.006, 0.004])[:, None]
    attrs = np.zeros((7, 4, 1), np.int64)
    attrs[:, 1] = attrs[:, 2] = -1
    for move, kept in ((1, 5), (2, 3)):
        codes = np.array([move] * 2 + [0] * 5)[:, None]
        c, _ = refine_onsets(codes, speed, attrs, pairs, takes, 0.005, 3, {1: 0.008, 2: 0.015})
        assert c[:, 0].tolist() == [move] * kept + [0] * (7 - kept)
    # the packaged rules: every movement the threshold's floor; a user's definition may give its own
    rules = load_rules()
    classes = load_model(None, rules).classes
    r = OnsetRefiner.from_rules(rules, classes, 90.0, 2)
    put, release = classes.index("PutSomethingSomewhere"), classes.index("Release")
    assert r.settle[put] == r.settle[release] == pytest.approx(rules.thresholds.settle_floor)
