"""Segments no known activity explains (reasoner/unknown.py, rules/unknown.yaml, docs/unknown.md)."""
from pathlib import Path

import numpy as np
import pytest

from builders import header_dict, write_lines
from vrdemo.reasoner.pipeline import reason
from vrdemo.reasoner.rules import RulesError, load_rules
from vrdemo.reasoner.tree import load_model, train_model
from vrdemo.reasoner.unknown import on_top_gap, unknown_segments, uncovered_codes

ROOT = Path(__file__).parent.parent
EXAMPLES = sorted((ROOT / "sim" / "examples").glob("*.jsonl.gz"))
BLOCK = (0.05, 0.05, 0.05)
UP = (0.0, 0.0, 0.0, 1.0)
RATE = 90.0
#: 0.035 m above a carried block's centre: the hand holds it by its top (grasp_radius 10 cm)
GRIP_ABOVE = 0.035


@pytest.fixture(scope="module")
def rules():
    return load_rules()


@pytest.fixture(scope="module")
def model(rules):
    return load_model(None, rules)


def _min_jerk(a, b, n):
    s = np.linspace(0.0, 1.0, n)
    s = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
    return np.asarray(a, float) + np.outer(s, np.asarray(b, float) - np.asarray(a, float))


def blocks_recording(path, goal, *, air_grip=False, hover=None):
    """One right hand, three 5 cm blocks on the table: the hand reaches block_2, grips it, carries
    it to ``goal`` (its centre), sets it down, opens and retreats. With ``air_grip``, the hand then
    closes its grip on nothing and waves it about for a second. With ``hover`` (m), the carry
    ends ``hover`` above ``goal`` and the block is then lowered straight down onto it (0.5 s)."""
    blocks = {"block_1": (0.0, 0.0, 0.025), "block_2": (0.3, 0.0, 0.025), "block_3": (-0.3, 0.2, 0.025)}
    objects = [{"id": b, "type": "block", "size": list(BLOCK)} for b in blocks]
    lines = [header_dict(objects=objects, hands=("right",), task="blocks")]
    hand, grip, carried = [], [], []          # per frame: hand position, grip, block_2's position or None

    def still(p, n, g, b2=None):
        for _ in range(n):
            hand.append(np.asarray(p, float))
            grip.append(g)
            carried.append(None if b2 is None else np.asarray(b2, float))

    start = np.array([0.3, -0.35, 0.25])
    above_b2 = np.array(blocks["block_2"]) + [0, 0, GRIP_ABOVE]
    still(start, 45, 0)                                           # idle
    for p in _min_jerk(start, above_b2, 72):                      # reach
        still(p, 1, 0)
    still(above_b2, 18, 0)
    still(above_b2, 27, 1, blocks["block_2"])                     # grip: take
    if hover is None:
        b2_path = np.vstack([_min_jerk(blocks["block_2"], [0.15, 0.0, 0.16], 50),
                             _min_jerk([0.15, 0.0, 0.16], goal, 58)])
    else:
        above = np.asarray(goal, float) + [0.0, 0.0, hover]
        b2_path = np.vstack([_min_jerk(blocks["block_2"], [0.15, 0.0, 0.16], 50),
                             _min_jerk([0.15, 0.0, 0.16], above, 58), _min_jerk(above, goal, 45)])
    for b in b2_path:                                             # carry and set down
        still(b + [0, 0, GRIP_ABOVE], 1, 1, b)
    goal = np.asarray(goal, float)
    still(goal + [0, 0, GRIP_ABOVE], 27, 1, goal)                 # rests in the hand, set down
    still(goal + [0, 0, GRIP_ABOVE], 18, 0)                       # opens
    away = goal + [0.0, -0.3, 0.25]
    for p in _min_jerk(goal + [0, 0, GRIP_ABOVE], away, 72):      # retreats
        still(p, 1, 0)
    still(away, 45, 0)
    if air_grip:                                                  # an empty fist waved about
        still(away, 18, 1)
        wave = away + np.outer(np.sin(np.linspace(0, 2 * np.pi, 90)), [0.12, 0.0, 0.0])
        for p in wave:
            still(p, 1, 1)
        still(away, 18, 1)
        still(away, 27, 0)
    b2 = np.array(blocks["block_2"], float)
    for k, (p, g, c) in enumerate(zip(hand, grip, carried)):
        f = {"t": round(k / RATE, 6), "hands": {"right": {"pos": [float(x) for x in p], "quat": list(UP),
                                                           "grip": g}}}
        if k == 0:
            f["objects"] = {b: {"pos": list(pos), "quat": list(UP)} for b, pos in blocks.items()}
        if c is not None:
            b2 = c
            f["objects"] = {"block_2": {"pos": [float(x) for x in b2], "quat": list(UP)}}
        lines.append(f)
    return write_lines(path, lines)


ON_BLOCK_1 = (0.0, 0.0, 0.075)        # 5 cm above block_1's centre: resting on its top
ON_TABLE = (0.0, 0.2, 0.025)          # beside block_1, on the table


@pytest.fixture(scope="module")
def stacked(tmp_path_factory, model, rules):
    path = blocks_recording(tmp_path_factory.mktemp("unknown") / "stack.jsonl", ON_BLOCK_1)
    res = reason(path, model)
    return res, unknown_segments(res, rules, model=model)


def test_setting_a_block_down_on_another_is_an_effect_no_activity_produces(stacked):
    res, unknown = stacked
    assert [u.effect["effect"] for u in unknown] == ["on_top_of"], [u.why for u in unknown]
    u = unknown[0]
    assert u.effect["relation"] == "on_top_of" and u.effect["objects"] == ["block_2", "block_1"]
    assert u.objects == ("block_2", "block_1") and u.pattern is None and u.channel == "right"
    assert abs(u.effect["gap_m"]) < 1e-6
    # the set-down segment: the one that ends where the hand lets go of block_2
    released = int(np.flatnonzero(res.in_hand[:, 0] == 1)[-1])
    assert u.end == released and u.activity in {"Take", "PutSomethingSomewhere"}
    assert u.t_start == res.t[u.start] and u.t_end == res.t[u.end]
    assert "on_top_of(block_2, block_1)" in u.why and "Stack" not in u.why


def test_the_unknown_segment_covers_the_lowering_onto_the_block(tmp_path, model, rules):
    """The act whose effect is unexplained: the frames of the hold up to the release in which
    on_top_of's approach holds (block_2 over block_1's top face, its centre 15 mm inside the edges,
    its bottom at most its own height above block_1's top): the hover and the straight lowering,
    from where the carry brings it over block_1, not the carry before."""
    hover = 0.03
    path = blocks_recording(tmp_path / "lower.jsonl", ON_BLOCK_1, hover=hover)
    res = reason(path, model)
    (u,) = unknown_segments(res, rules, model=model)
    assert u.effect["objects"] == ["block_2", "block_1"] and u.channel == "right"
    held = np.flatnonzero(res.in_hand[:, 0] == 1)
    assert u.end == held[-1]
    # the built poses of block_2 over the hold: the approach, frame by frame
    b2 = np.array([0.3, 0.0, 0.025])
    pos = []
    import json
    for line in Path(path).read_text().splitlines()[1:]:
        f = json.loads(line)
        b2 = np.asarray(f.get("objects", {}).get("block_2", {}).get("pos", b2), float)
        pos.append(b2)
    pos = np.array(pos)
    over = (np.abs(pos[:, :2]).max(axis=1) <= 0.025 - 0.015) & (pos[:, 2] - 0.025 - 0.05 <= 0.05)
    lowering = held[np.isclose(pos[held, 0], 0) & np.isclose(pos[held, 1], 0)
                    & (pos[held, 2] < 0.075 + hover - 1e-9)]
    assert len(lowering) > 40
    assert u.start <= lowering[0] and u.end >= lowering[-1]              # the lowering is covered
    assert over[u.start:u.end + 1].all() and not over[u.start - 1]        # from where the approach holds
    assert u.start > held[0] + 60                                       # not the whole carry
    # it spans more than the hand's segment at the release, and says from when
    seg = max((s for s in res.segments if s.channel == "right" and s.start <= u.end), key=lambda s: s.start)
    assert u.start < seg.start and "being set on block_1 from" in u.why
    # the same lowering, set down beside block_1, is explained: it rests
    beside = blocks_recording(tmp_path / "beside.jsonl", ON_TABLE, hover=hover)
    assert unknown_segments(reason(beside, model), rules, model=model) == []
    # an activity of the lowering (not the one at the release) that produces on_top_of explains it
    lowered = {s.activity for s in res.segments if s.channel == "right" and s.start <= u.end and s.end >= u.start}
    assert {"PutSomethingSomewhere", "Take"} <= lowered and seg.activity == "Take"
    d = tmp_path / "user"
    d.mkdir()
    src = (ROOT / "rules" / "activities.yaml").read_text()
    put = src.index("name: PutSomethingSomewhere")
    i = src.index("produces: [rests]", put)
    (d / "activities.yaml").write_text(src[:i] + "produces: [rests, on_top_of]" + src[i + len("produces: [rests]"):])
    for name in ("attributes.yaml", "plans.yaml", "unknown.yaml"):
        (d / name).write_text((ROOT / "rules" / name).read_text())
    mine = load_rules([d], packaged=False)
    assert mine.activity("Take").produces == ("rests",)
    assert unknown_segments(res, mine) == []


def test_the_approach_of_on_top_of(rules):
    from vrdemo.reasoner.unknown import on_top_approach
    top = rules.unknown.on_top_of
    z = np.array([0.075, 0.09, 0.12, 0.125, 0.13, 0.065, 0.05])       # block_2's centre heights
    a = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
    b = np.tile([0.0, 0.0, 0.025], (len(z), 1))
    ups = np.tile(UP, (len(z), 1))
    # resting (0), 15 mm, 45 mm, 50 mm (its own height), 55 mm above; 10 mm into it; below it
    assert on_top_approach(a, ups, BLOCK, b, ups, BLOCK, top).tolist() == [True] * 4 + [False] * 3
    # sideways: within 10 mm of the centre on each axis of block_1's top face (25 mm less the inset)
    a = np.array([[0.009, 0.009, 0.1], [0.011, 0.0, 0.1], [0.0, -0.011, 0.1]])
    assert on_top_approach(a, ups[:3], BLOCK, b[:3], ups[:3], BLOCK, top).tolist() == [True, False, False]
    # a tilted support has no top face
    tilt = (float(np.sin(np.pi / 12)), 0.0, 0.0, float(np.cos(np.pi / 12)))
    assert not on_top_approach([(0, 0, 0.1)], [UP], BLOCK, [(0, 0, 0.025)], [tilt], BLOCK, top).any()


def test_the_same_set_down_on_the_table_is_no_unknown(tmp_path, model, rules):
    res = reason(blocks_recording(tmp_path / "table.jsonl", ON_TABLE), model)
    assert unknown_segments(res, rules, model=model) == []
    explained = unknown_segments(res, rules, model=model, explained=True)
    assert [u.effect["effect"] for u in explained] == ["rests"]
    assert explained[0].why.startswith("explained:")


def test_an_activity_that_declares_the_effect_explains_it(tmp_path, stacked):
    """Once the rules say an activity produces on_top_of, the set-down is explained: the criterion
    is the rules', not the code's."""
    res, _ = stacked
    d = tmp_path / "user"
    d.mkdir()
    src = (ROOT / "rules" / "activities.yaml").read_text()
    (d / "activities.yaml").write_text(src.replace("produces: [rests]", "produces: [rests, on_top_of]"))
    for name in ("attributes.yaml", "plans.yaml", "unknown.yaml"):
        (d / name).write_text((ROOT / "rules" / name).read_text())
    mine = load_rules([d], packaged=False)
    assert unknown_segments(res, mine) == []


def test_an_attribute_pattern_no_definition_covers_is_reported_with_it(tmp_path, model, rules):
    res = reason(blocks_recording(tmp_path / "fist.jsonl", ON_TABLE, air_grip=True), model)
    unknown = unknown_segments(res, rules, model=model)
    assert [u.pattern is not None for u in unknown] == [True], [u.why for u in unknown]
    u = unknown[0]
    assert u.channel == "right" and u.effect is None and u.activity is None
    assert u.pattern == {"Moving": "Move", "ObjectInHand": "Null", "ObjectActedOn": "Null", "HandState": "Close"}
    labels = res.labels("right")
    assert all(x is None for x in labels[u.start:u.end + 1])
    assert u.t_end - u.t_start >= rules.unknown.min_duration - 1 / RATE
    assert "Moving=Move" in u.why
    # the combination is no definition's and the model has learnt no activity there
    assert model.classify("hand", u.pattern) is None


def test_a_user_definition_of_the_pattern_makes_it_known(tmp_path):
    d = tmp_path / "user"
    d.mkdir()
    (d / "fist.yaml").write_text("activities:\n  - name: ShakeFist\n    scope: hand\n"
                                 "    when: {Moving: Move, ObjectInHand: 'Null', ObjectActedOn: 'Null', "
                                 "HandState: Close}\n")
    mine = load_rules([d])
    m = train_model(mine)
    res = reason(blocks_recording(tmp_path / "fist.jsonl", ON_TABLE, air_grip=True), m)
    assert "ShakeFist" in {s.activity for s in res.segments}
    assert unknown_segments(res, mine, model=m) == []


def test_a_not_new_entry_of_the_rules_explains_a_pattern(tmp_path, model):
    d = tmp_path / "user"
    d.mkdir()
    (d / "unknown.yaml").write_text(
        "unknown:\n  patterns:\n    not_new:\n      - scope: hand\n"
        "        when: {ObjectInHand: 'Null', HandState: Close}\n"
        "        why: an empty fist does nothing with the parts\n")
    mine = load_rules([d])
    res = reason(blocks_recording(tmp_path / "fist.jsonl", ON_TABLE, air_grip=True), model)
    assert unknown_segments(res, mine, model=model) == []
    assert len(mine.unknown.not_new) == 2


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name.split(".")[0])
def test_no_segment_of_the_shipped_examples_is_unknown(path, model, rules):
    res = reason(path, model)
    assert unknown_segments(res, rules, model=model) == []
    # every release of the examples is explained: a join by PinInHole, a put-down by the hand's activity
    effects = {u.effect["effect"] for u in unknown_segments(res, rules, model=model, explained=True)}
    assert effects <= {"joined", "rests"} and effects


def test_the_relation_on_top_of(rules):
    top = rules.unknown.on_top_of
    below = (0.0, 0.0, 0.025)
    assert on_top_gap((0, 0, 0.075), UP, BLOCK, below, UP, BLOCK, top) == pytest.approx(0.0)
    assert on_top_gap((0.02, 0.02, 0.08), UP, BLOCK, below, UP, BLOCK, top) == pytest.approx(0.005)
    assert on_top_gap((0, 0, 0.09), UP, BLOCK, below, UP, BLOCK, top) is None          # 15 mm above
    assert on_top_gap((0.03, 0, 0.075), UP, BLOCK, below, UP, BLOCK, top) is None      # centre past the edge
    assert on_top_gap(below, UP, BLOCK, (0, 0, 0.075), UP, BLOCK, top) is None         # below, not on top
    # a rod lying across a block (turned 90 degrees about z): its long box still counts
    yaw = (0.0, 0.0, float(np.sin(np.pi / 4)), float(np.cos(np.pi / 4)))
    assert on_top_gap((0, 0, 0.06), yaw, (0.3, 0.02, 0.02), below, UP, BLOCK, top) == pytest.approx(0.0)
    # a block tilted 30 degrees about x: its upward face is no top face
    tilt = (float(np.sin(np.pi / 12)), 0.0, 0.0, float(np.cos(np.pi / 12)))
    assert on_top_gap((0, 0, 0.09), UP, BLOCK, below, tilt, BLOCK, top) is None


def test_the_criteria_are_the_rules(rules):
    u = rules.unknown
    assert [e.name for e in u.effects] == ["joined", "on_top_of", "rests"]
    assert rules.activity("PinInHole").produces == ("joined",)
    assert rules.activity("PutSomethingSomewhere").produces == ("rests",)
    assert rules.activity("Reach").produces == ()
    assert u.min_duration == 0.4 and u.on_top_of.gap_max == 0.01
    assert u.on_top_of.approach_height == 1.0 and u.on_top_of.approach_inset == 0.015
    # the two-hand carry far apart is left undefined on purpose; the still hover is not
    assert {tuple(v.items()) for v in uncovered_codes("both", rules).values()}.isdisjoint(
        {(("Moving", "Move"), ("ObjectDistance", "far"), ("CollideFlag", "False"), ("ConnectFlag", "False"))})
    hover = {"Moving": "NotMove", "ObjectInHand": "Something", "ObjectActedOn": "Something", "HandState": "Close"}
    assert hover in uncovered_codes("hand", rules).values()


def _bad(tmp_path, text):
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(RulesError) as e:
        load_rules([tmp_path])
    assert "bad.yaml" in str(e.value) and "\n" not in str(e.value)
    return str(e.value)


def test_bad_unknown_sections_are_refused(tmp_path):
    assert "Vanish" in _bad(tmp_path, "activities:\n  - {name: X, scope: hand, when: {Moving: Move, "
                                      "ObjectInHand: 'Null', ObjectActedOn: 'Null', HandState: Close}, "
                                      "produces: [Vanish]}\n")
    assert "gap_min" in _bad(tmp_path, "unknown:\n  relations:\n    on_top_of: {gap_min: 0.02}\n")
    assert "approach_height" in _bad(tmp_path, "unknown:\n  relations:\n    on_top_of: {approach_height: 0}\n")
    assert "colour" in _bad(tmp_path, "unknown:\n  colour: red\n")
    assert "why" in _bad(tmp_path, "unknown:\n  patterns:\n    not_new:\n      - scope: hand\n"
                                   "        when: {Moving: Move}\n")
    assert "otherwise" in _bad(tmp_path, "unknown:\n  effects:\n    - {name: joined, holds: snap}\n")
