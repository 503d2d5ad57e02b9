import numpy as np
import pytest

from builders import NODE, ROD, chunk_from_arrays, header_record, split_chunk, yaw_quat
from vrdemo.reasoner.attributes import (StreamingAttributes, compute_attributes, frame_inputs,
                                        stack_frames)
from vrdemo.reasoner.geometry import quat_rotate
from vrdemo.reasoner.rules import load_rules

TH = load_rules().thresholds


def times(n, rate=90.0, seed=3):
    """Jittered frame times; each call draws from its own seeded generator (no state shared by tests)."""
    return np.cumsum(np.random.default_rng(seed).uniform(0.6, 1.4, n) / rate)


def scene(n, hand_pos, hand_quat=None, grip=None, obj_pos=None, obj_quat=None, **kw):
    hq = hand_quat if hand_quat is not None else np.tile([0, 0, 0, 1.0], (n, 2, 1))
    g = grip if grip is not None else np.zeros((n, 2), int)
    op = obj_pos if obj_pos is not None else np.tile([[0.5, 0.0, 0.8], [0.5, 0.4, 0.8]], (n, 1, 1))
    oq = obj_quat if obj_quat is not None else np.tile([0, 0, 0, 1.0], (n, 2, 1))
    return chunk_from_arrays(times(n), hand_pos, hq, g, op, oq, **kw)


KEYS = ["moving", "in_hand", "acted_on", "closed", "speed", "angular", "both_valid", "both_moving", "close",
        "collide", "connect", "distance", "t", "line", "held_given", "collide_given", "connect_given",
        "edge_speed", "edge_angular"]


def batch(c, size=4096, header=None):
    parts = list(compute_attributes(header or header_record(), split_chunk(c, size), TH))
    return {k: np.concatenate([getattr(p, k) for p in parts]) for k in KEYS}


def streaming(c, header=None):
    s = StreamingAttributes(header or header_record(), TH)
    out = []
    for f in frame_inputs(c):
        out += s.push(f)
    out += s.flush()
    a = stack_frames(out)
    return {k: getattr(a, k) for k in KEYS}


def min_jerk(p0, p1, n):
    s = np.linspace(0, 1, n)
    f = 10 * s**3 - 15 * s**4 + 6 * s**5
    return p0 + (p1 - p0) * f[:, None]


def test_still_hand_with_jitter_never_moves():
    n = 400
    rng = np.random.default_rng(3)
    hp = np.tile([[0.0, 0.0, 1.0], [0.3, 0.0, 1.0]], (n, 1, 1)) + rng.normal(0, 0.0015, (n, 2, 3))
    a = batch(scene(n, hp))
    assert not a["moving"].any()
    assert (a["acted_on"] == -1).all()


def test_a_hand_turning_in_place_is_moving():
    n = 300
    hp = np.tile([[0.0, 0.0, 1.0], [0.3, 0.0, 1.0]], (n, 1, 1))
    c = scene(n, hp)
    hq = np.tile([0, 0, 0, 1.0], (n, 2, 1))
    hq[:, 0] = [yaw_quat(1.5 * t) for t in c.t]          # 1.5 rad/s, no translation
    c.hand_quat[:] = hq
    a = batch(c)
    assert a["moving"][20:-20, 0].all()
    assert not a["moving"][:, 1].any()
    assert np.allclose(a["angular"][20:-20, 0], 1.5, rtol=0.02)


def test_reach_acts_on_the_target_and_grip_derives_held():
    n = 120
    hp = np.zeros((n, 2, 3))
    hp[:, 1] = [0.3, -0.3, 1.0]
    top = np.array([0.5, 0.0, 0.965])          # 1.5 cm above the upright rod's top end
    hp[:90, 0] = min_jerk(top + [0, 0, 0.3], top, 90)
    hp[90:, 0] = top
    grip = np.zeros((n, 2), int)
    grip[100:, 0] = 1
    a = batch(scene(n, hp, grip=grip))
    # during the reach the hand moves and acts on the rod (object 0), not the node
    mid = slice(15, 80)
    assert a["moving"][mid, 0].all()
    assert (a["acted_on"][mid, 0] == 0).all()
    # before the grip closes nothing is held; afterwards the rod is, and is no longer acted on
    assert (a["in_hand"][:100, 0] == -1).all()
    assert (a["in_hand"][100:, 0] == 0).all()
    assert (a["acted_on"][101:, 0] == -1).all()
    assert a["closed"][100:, 0].all() and not a["closed"][:100, 0].any()


def test_grip_closing_far_from_everything_holds_nothing():
    n = 60
    hp = np.tile([[0.0, 0.0, 1.5], [0.3, 0.0, 1.5]], (n, 1, 1))
    grip = np.ones((n, 2), int)
    a = batch(scene(n, hp, grip=grip))
    assert (a["in_hand"] == -1).all()


def two_hand_scene(n, aligned=True):
    """Left holds the node, right brings the rod's end a into the node's socket c0."""
    node = np.array([0.4, 0.0, 1.0])
    socket = node + [0, 0, 0.025]
    # rod_1.a (forward +z) must align with node_1.c0 (forward -z in the node frame):
    # flip the node upside down (180 deg about x) so c0 points up into it... keep simple:
    node_q = np.array([0, 1.0, 0, 0]) if aligned else np.array([0, 0, 0, 1.0])
    socket = node + [0, 0, -0.025]
    rod_end_start = socket + [0, 0, -0.20]
    ends = min_jerk(rod_end_start, socket, n)
    rod_centre = ends - [0, 0, 0.15]
    op = np.zeros((n, 2, 3))
    op[:, 0] = rod_centre
    op[:, 1] = node
    oq = np.tile([0, 0, 0, 1.0], (n, 2, 1))
    oq[:, 1] = node_q
    hp = np.zeros((n, 2, 3))
    hp[:, 0] = node + [0.0, 0.03, 0.0]
    hp[:, 1] = rod_centre + [0.0, 0.0, 0.0]
    grip = np.ones((n, 2), int)
    held = [(1, 0)] * n
    return scene(n, hp, grip=grip, obj_pos=op, obj_quat=oq, held=held)


def test_two_hands_distance_collide_connect():
    a = batch(two_hand_scene(150, aligned=True))
    assert a["both_valid"].all()
    assert not a["close"][0] and a["close"][-1]
    assert a["connect"][-1] and not a["connect"][0]
    assert a["collide"][-1] and not a["collide"][0]
    assert a["distance"][-1] < 0.005
    b = batch(two_hand_scene(150, aligned=False))
    assert not b["connect"].any()          # aligned in position but not in orientation


def test_snap_joins_parts_and_ends_two_hand_attributes():
    c = two_hand_scene(100)
    c.events[60] = [{"type": "snap", "connectors": ["rod_1.a", "node_1.c0"]}]
    a = batch(c)
    assert a["both_valid"][:61].all() and not a["both_valid"][61:].any()


@pytest.mark.parametrize("size", [1, 7, 4096])
def test_batch_and_streaming_are_identical(size, monkeypatch):
    # a tiny ring makes the streaming form drop old frames and grow while it runs
    monkeypatch.setattr(StreamingAttributes, "_CAP", 4 if size == 1 else 1024)
    n = 500
    rng = np.random.default_rng(4)
    hp = np.cumsum(rng.normal(0, 0.004, (n, 2, 3)), 0) + [[0.45, 0.0, 0.9], [0.45, 0.3, 0.9]]
    hq = np.tile([0, 0, 0, 1.0], (n, 2, 1)) + rng.normal(0, 0.02, (n, 2, 4))
    hq /= np.linalg.norm(hq, axis=-1, keepdims=True)
    grip = np.repeat((rng.uniform(size=(n // 50 + 1, 2)) < 0.6).astype(int), 50, axis=0)[:n]
    c1 = scene(n, hp, hand_quat=hq, grip=grip)
    c2 = two_hand_scene(n)
    c2.events[300] = [{"type": "snap", "connectors": ["rod_1.a", "node_1.c0"]}]
    for c in (c1, c2):
        a, s = batch(c, size), streaming(c)
        for k in a:
            assert np.array_equal(a[k], s[k], equal_nan=True), k


def test_a_long_reach_acts_on_its_target_from_the_start():
    # an arm's length (0.9 m) from the part, the hand sets off towards it
    n = 150
    top = np.array([0.5, 0.0, 0.965])
    hp = np.zeros((n, 2, 3))
    hp[:, 1] = [0.3, -0.6, 1.0]
    hp[:120, 0] = min_jerk(top + [-0.9, 0.0, 0.0], top, 120)
    hp[120:, 0] = top
    a = batch(scene(n, hp))
    moving = np.flatnonzero(a["moving"][:, 0])
    assert len(moving) > 60
    assert (a["acted_on"][moving, 0] == 0).all()


def test_a_hand_passing_a_part_does_not_act_on_it():
    # the hand sweeps 0.55 m along the table's edge, past part 0 (45 cm to the side of its path),
    # towards part 1 straight ahead: it heads for part 1 only, in both forms
    n = 160
    hp = np.zeros((n, 2, 3))
    hp[:, 1] = [0.3, -0.6, 1.0]
    hp[:130, 0] = min_jerk(np.array([0.2, 0.0, 1.0]), np.array([0.2, 0.55, 0.9]), 130)
    hp[130:, 0] = [0.2, 0.55, 0.9]
    c = scene(n, hp, obj_pos=np.tile([[0.65, 0.2, 0.95], [0.2, 0.65, 0.9]], (n, 1, 1)))
    for a in (batch(c), streaming(c)):
        moving = np.flatnonzero(a["moving"][:, 0])
        assert len(moving) > 60
        assert not (a["acted_on"][:, 0] == 0).any()
        assert (a["acted_on"][moving[10:-10], 0] == 1).all()


def test_box_overlap_kernel_agrees_with_the_plain_numpy_test():
    # kernels.box_pair_overlap (every Collide-flag) against geometry.boxes_overlap,
    # the readable reference, on random boxes near each other
    from vrdemo.reasoner.attributes import kernels
    from vrdemo.reasoner.geometry import boxes_overlap, quat_rotate
    rng = np.random.default_rng(7)
    eye = np.eye(3)
    hits = 0
    for _ in range(400):
        q = rng.normal(size=(2, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        p = rng.uniform(-0.3, 0.3, size=(2, 3))
        h = rng.uniform(0.02, 0.2, size=(2, 3))
        A = [np.ascontiguousarray(quat_rotate(np.broadcast_to(qi, (3, 4)), eye)) for qi in q]
        want = boxes_overlap(p[0], q[0], h[0], p[1], q[1], h[1], 0.01)
        assert kernels.box_pair_overlap(p[0], A[0], h[0], p[1], A[1], h[1], 0.01) == want
        hits += want
    assert 50 < hits < 350                # both answers are exercised


@pytest.mark.parametrize("size", [1, 64])
def test_two_hand_sets_given_on_some_frames_are_the_same_in_both_forms(size):
    # the pair stage mixes derived and given Collide/Connect within one run of frames
    n = 200
    c = two_hand_scene(n)
    rng = np.random.default_rng(11)
    given = rng.uniform(size=n) < 0.5
    c.contacts = [frozenset({(0, 1)}) if g and k % 3 else (frozenset() if g else None)
                  for k, g in enumerate(given)]
    c.connectable = [None if g else (frozenset({((0, 0), (1, 0))}) if k % 2 else frozenset())
                     for k, g in enumerate(given)]
    a, s = batch(c, size), streaming(c)
    for k in a:
        assert np.array_equal(a[k], s[k], equal_nan=True), k
    ct = np.array([x is not None and len(x) > 0 for x in c.contacts])
    assert (a["collide"][given] == ct[given]).all()        # given sets are taken as they are
    cn = np.array([x is not None and len(x) > 0 for x in c.connectable])
    assert (a["connect"][~given] == cn[~given]).all()
    assert a["collide"][~given].any() and a["connect"][given].any()   # and derived where absent


def test_parts_without_connectors_are_as_far_apart_as_their_centres():
    bare = [{"id": "box_a", "type": "box", "size": [0.05, 0.05, 0.05]},
            {"id": "box_b", "type": "box", "size": [0.05, 0.05, 0.05]}]
    header = header_record(objects=bare)
    c = two_hand_scene(120)
    a, s = batch(c, 50, header=header), streaming(c, header=header)
    want = np.linalg.norm(c.obj_pos[:, 0] - c.obj_pos[:, 1], axis=1)
    assert np.allclose(a["distance"], want, rtol=0, atol=1e-12)
    assert not a["connect"].any()
    for k in a:
        assert np.array_equal(a[k], s[k], equal_nan=True), k


@pytest.mark.parametrize("gap,touch", [(0.004, True), (0.006, False), (-0.001, True)])
def test_derived_collide_flag_is_boxes_nearer_than_contact_margin(gap, touch):
    # the rod (0.02 x 0.02 x 0.30) stands under the node (0.05 cube) with `gap` metres between
    # their faces; no `contacts` field, so the Collide-flag is derived with contact_margin
    assert TH.contact_margin == pytest.approx(0.005)
    n = 3
    node = np.array([0.4, 0.0, 1.0])
    op = np.zeros((n, 2, 3))
    op[:, 1] = node
    op[:, 0] = node - [0, 0, 0.025 + gap + 0.15]
    hp = np.zeros((n, 2, 3))
    hp[:, 0], hp[:, 1] = op[:, 0], node + [0.0, 0.03, 0.0]
    a = batch(scene(n, hp, grip=np.ones((n, 2), int), obj_pos=op, held=[(1, 0)] * n))
    assert a["both_valid"].all() and (a["collide"] == touch).all()


@pytest.mark.parametrize("rod_quat,ends,off,want,close", [
    ([0, 0, 0, 1.0], "ab", [0, 0, -0.06], 0.06, True),     # end a faces the socket, 6 cm out on its axis: close
    ([0, 0, 0, 1.0], "ab", [0.06, 0, 0], 0.06, False),     # 6 cm beside the socket, facing it: passing, far
    ([0, 0, 0, 1.0], "ab", [0.03, 0, -0.052], 0.06, True),  # 30 degrees off the axis: within 60, close
    ([1.0, 0, 0, 0], "ab", [0.06, 0, 0], 0.306, False),    # end a 6 cm away but pointing away: end b counts
    ([1.0, 0, 0, 0], "a", [0.06, 0, 0], np.nan, False),    # a rod with end a only: no pair faces, far
])
def test_object_distance_is_between_connectors_that_face_each_other(rod_quat, ends, off, want, close):
    # a rod end that swings past a free hole, pointing across or away from it, is not
    # near it in table 3's sense: only connector pairs whose forward axes are less than
    # 90 degrees apart (d_forward < facing_cos) are measured; and a pair that lies beside
    # its mate, more than acos(approach_heading) off the pair's axis, is passing it, not
    # coming together
    assert TH.facing_cos == pytest.approx(1.0) and TH.approach_heading == pytest.approx(0.5)
    n = 30
    node = np.array([0.4, 0.0, 1.0])
    socket = node + [0, 0, -0.025]                   # node_1.c0, forward +z with the node flipped
    q = np.asarray(rod_quat, float)
    end_a = quat_rotate(q, np.array([0, 0, 0.15]))
    op = np.zeros((n, 2, 3))
    op[:, 1] = node
    op[:, 0] = socket + off - end_a
    oq = np.tile([0, 0, 0, 1.0], (n, 2, 1))
    oq[:, 0] = q
    oq[:, 1] = [0, 1.0, 0, 0]
    hp = np.zeros((n, 2, 3))
    hp[:, 0], hp[:, 1] = node + [0.0, 0.03, 0.0], op[:, 0]
    c = scene(n, hp, grip=np.ones((n, 2), int), obj_pos=op, obj_quat=oq, held=[(1, 0)] * n)
    rod = dict(ROD, connectors=[k for k in ROD["connectors"] if k["id"] in ends])
    header = header_record(objects=(rod, NODE))
    a, s = batch(c, header=header), streaming(c, header=header)
    assert a["both_valid"].all()
    if np.isnan(want):
        assert np.isnan(a["distance"]).all()
    else:
        assert np.allclose(a["distance"], want, atol=1e-3)
    assert (a["close"] == close).all()
    for k in a:
        assert np.array_equal(a[k], s[k], equal_nan=True), k


def _pin_on_axis(n, s_of_k, up_turn=0.0):
    """The rod (right hand) with end a on the node's socket axis, ``s_of_k`` (n,) metres out, its up
    axis turned ``up_turn`` radians (n,) about the axis; the node in the left hand."""
    node = np.array([0.4, 0.0, 1.0])
    socket = node + [0, 0, -0.025]
    op = np.zeros((n, 2, 3))
    op[:, 1] = node
    oq = np.tile([0, 0, 0, 1.0], (n, 2, 1))
    oq[:, 1] = [0, 1.0, 0, 0]
    turn = np.broadcast_to(np.asarray(up_turn, float), (n,))
    oq[:, 0] = np.stack([np.zeros(n), np.zeros(n), np.sin(turn / 2), np.cos(turn / 2)], axis=1)
    end_a = np.array([0, 0, 0.15])
    op[:, 0] = socket + np.outer(-np.asarray(s_of_k, float), [0, 0, 1]) - end_a
    hp = np.zeros((n, 2, 3))
    hp[:, 0], hp[:, 1] = node + [0.0, 0.03, 0.0], op[:, 0]
    return hp, op, oq


def test_a_pair_moving_apart_on_its_axis_is_not_close():
    # distance -> 0 is what approaching means (table 1's ObjectActedOn, table 3's
    # ObjectDistance): a pin drawn back out along the socket's axis within alpha, faster
    # than recede_speed, is not being brought to it
    n = 180
    s = np.concatenate([np.full(60, 0.03), np.linspace(0.03, 0.09, 60), np.full(60, 0.09)])
    hp, op, oq = _pin_on_axis(n, s)
    c = scene(n, hp, grip=np.ones((n, 2), int), obj_pos=op, obj_quat=oq, held=[(1, 0)] * n)
    a, st = batch(c), streaming(c)
    speed = 0.06 / (c.t[119] - c.t[60])
    assert speed > TH.recede_speed
    assert a["close"][:45].all() and a["close"][140:].all()      # still, on the axis, within alpha: close
    assert not a["close"][80:100].any()              # drawn back: not close, though within alpha
    assert (a["distance"][80:100] < TH.alpha).all()
    for k in a:
        assert np.array_equal(a[k], st[k], equal_nan=True), k


def test_a_derived_connect_flag_stays_on_within_the_looser_bounds():
    # hysteresis: the pin turned into line becomes connectable at epsilon_cos, and tracking
    # noise that turns it back a little (still within epsilon_cos_keep) does not switch it off
    n = 120
    th_in = np.arccos(1 - TH.epsilon_cos / 2)        # d_up alone at the threshold
    turn = np.concatenate([np.linspace(0.6, 0.0, 40), np.zeros(20),
                           np.full(20, 1.5 * th_in), np.zeros(20), np.full(20, 0.6)])
    hp, op, oq = _pin_on_axis(n, np.full(n, 0.005), turn)
    c = scene(n, hp, grip=np.ones((n, 2), int), obj_pos=op, obj_quat=oq, held=[(1, 0)] * n)
    a, st = batch(c), streaming(c)
    assert not a["connect"][:20].any()
    assert a["connect"][45:100].all()                 # on, and kept through the turn back to 1.5x
    assert not a["connect"][102:].any()               # 0.6 rad out: beyond epsilon_cos_keep
    assert not a["connect_given"].any()
    # the same poses with the turn back first: 1.5x the threshold never switches it on
    fresh = np.concatenate([np.full(60, 1.5 * th_in), np.zeros(60)])
    hp, op, oq = _pin_on_axis(n, np.full(n, 0.005), fresh)
    b = batch(scene(n, hp, grip=np.ones((n, 2), int), obj_pos=op, obj_quat=oq, held=[(1, 0)] * n))
    assert not b["connect"][:60].any() and b["connect"][60:].all()
    for k in a:
        assert np.array_equal(a[k], st[k], equal_nan=True), k


def test_given_flags_are_written_as_given_and_said_to_be():
    n = 60
    hp, op, oq = _pin_on_axis(n, np.full(n, 0.005), np.full(n, 0.6))      # not connectable by geometry
    given = [frozenset({((1, 0), (0, 0))})] * 30 + [None] * 30             # given, then left out
    touching = [frozenset()] * 30 + [None] * 30
    c = scene(n, hp, grip=np.ones((n, 2), int), obj_pos=op, obj_quat=oq, held=[(1, 0)] * 30 + [None] * 30,
              connectable=given, contacts=touching)
    a, st = batch(c), streaming(c)
    assert a["connect"][:30].all() and a["connect_given"][:30].all()
    assert not a["collide"][:30].any() and a["collide_given"][:30].all()   # given: apart, as given
    assert not a["connect_given"][30:].any() and not a["collide_given"][30:].any()
    assert a["held_given"][:30].all() and not a["held_given"][30:].any()
    for k in a:
        assert np.array_equal(a[k], st[k], equal_nan=True), k


def test_a_connectable_or_touching_pair_is_close_however_it_moves():
    # a pin pushed on past a connector that marks the hole's mouth moves away from it along the axis;
    # connectable (given here), the pair is together, so close
    n = 120
    s = np.concatenate([np.full(40, 0.001), np.linspace(0.001, -0.04, 40), np.full(40, -0.04)])
    hp, op, oq = _pin_on_axis(n, s)
    given = [frozenset({((1, 0), (0, 0))})] * n
    c = scene(n, hp, grip=np.ones((n, 2), int), obj_pos=op, obj_quat=oq, held=[(1, 0)] * n, connectable=given)
    a = batch(c)
    assert a["connect"].all() and a["close"].all()
    # the same motion with nothing given or derived connectable: moving apart, not close
    b = batch(scene(n, hp, grip=np.ones((n, 2), int), obj_pos=op, obj_quat=oq, held=[(1, 0)] * n,
                    connectable=[frozenset()] * n, contacts=[frozenset()] * n))
    assert not b["close"][55:70].any()
