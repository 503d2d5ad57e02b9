"""The simulator's truth: the script's phases for the hands, table 4 over the world's state for two."""
import numpy as np
import pytest

from vrdemo.reasoner.rules import load_rules
from vrdemo.sim.humans import demonstrate
from vrdemo.sim.humans.motion import sample_segments
from vrdemo.sim.humans.truth import BOTH_PHASES, truth_at
from vrdemo.sim.poses import angle_between
from vrdemo.sim.record import frames_for, record
from vrdemo.sim.scene import load_scene
from vrdemo.sim.thresholds import load_thresholds

RATE = 360.0     # samples a second of the noise-free plan


def _runs(seq):
    """(label, i0, i1) of each run of one value."""
    out, i0 = [], 0
    for i in range(1, len(seq) + 1):
        if i == len(seq) or seq[i] != seq[i - 1]:
            out.append((seq[i0], i0, i))
            i0 = i
    return out


@pytest.fixture(scope="module", params=[("truss_small", 1), ("truss_small", 3), ("screw", 6)])
def scripted(request):
    """A demonstration's plan sampled densely: times, truth, noise-free hand poses, grips."""
    scene, person = request.param
    demo = demonstrate(load_scene(scene), person, 5)
    plan = demo.plan
    t = np.arange(0.0, demo.duration, 1.0 / RATE)
    truth = truth_at(plan, t, demo.hands)
    pose = {h: sample_segments(plan.segs[h], t) for h in demo.hands}
    grip = {}
    for h in demo.hands:
        et = np.array([e[0] for e in plan.grips[h]])
        grip[h] = np.array([e[1] for e in plan.grips[h]])[np.searchsorted(et, t, side="right") - 1]
    return demo, t, truth, pose, grip


def _speed(pose, i0, i1):
    p = pose[0][i0:i1]
    return np.linalg.norm(np.diff(p, axis=0), axis=1) * RATE if i1 - i0 > 1 else np.zeros(1)


def _events(plan, h, v):
    return np.array([e[0] for e in plan.grips[h] if e[1] == v])


def test_the_hands_truth_does_not_change_with_the_worlds_thresholds_the_pairs_follows_its_state(tmp_path):
    (tmp_path / "attributes.yaml").write_text(
        "thresholds: {epsilon_d: 0.035, epsilon_cos: 0.25, alpha: 0.2, contact_margin: 0.02}\n")
    altered = load_thresholds(load_rules([tmp_path]))
    assert altered != load_thresholds()
    sc = load_scene("truss_small")
    _, base = frames_for(sc, 2, 3)
    _, other = frames_for(sc, 2, 3, thresholds=altered)
    assert len(base) == len(other)
    # the world does see the other thresholds (its contacts and connectable pairs differ) ...
    assert sum(a["contacts"] != b["contacts"] for a, b in zip(base, other)) > 20
    assert sum(a["connectable"] != b["connectable"] for a, b in zip(base, other)) > 20
    # ... the hands' truth does not: it is the script's
    for h in ("left", "right"):
        assert [f["truth"][h] for f in base] == [f["truth"][h] for f in other]
    # the two hands' truth is table 4 over what the world says: it moves with the thresholds
    assert sum(a["truth"]["both"] != b["truth"]["both"] for a, b in zip(base, other)) > 20
    for frames in (base, other):
        _both_truth_agrees_with_the_flags(frames)


def _both_truth_agrees_with_the_flags(frames):
    """Where both hands hold parts of different sub-assemblies in a join, the truth is PinInHole
    exactly where the world gives connectable pairs, and Revolve where it gives contacts instead."""
    joined = 0
    for f in frames:
        both = f["truth"]["both"]
        if both not in ("Approach", "Revolve", "PinInHole"):
            continue
        joined += 1
        if f["connectable"]:
            assert both == "PinInHole", f["t"]
        elif f["contacts"]:
            assert both == "Revolve", f["t"]
        else:
            assert both == "Approach", f["t"]
    assert joined > 100


@pytest.mark.parametrize("style", ["reference", "gap", "flowing", "continuous"])
def test_every_styles_two_hand_truth_agrees_with_the_flags_it_gives(style):
    _, frames = frames_for(load_scene("truss_small"), 3, 4, style=style)
    _both_truth_agrees_with_the_flags(frames)


def test_the_plan_sees_no_threshold():
    import inspect
    import vrdemo.sim.humans.script as script
    import vrdemo.sim.humans.timeline as timeline
    import vrdemo.sim.humans.truth as truth
    for mod in (script, timeline, truth):
        code = "\n".join(l for l in inspect.getsource(mod).splitlines() if not l.lstrip().startswith(("#", '"')))
        for word in ("thr[", "thresholds", "connectable_pairs", "contact_margin", "epsilon"):
            assert word not in code.split('"""', 2)[-1], (mod.__name__, word)


def test_hand_reach_ends_when_the_grip_closes_release_is_the_move_away_after_it_opens(scripted):
    # table 2: Release moves (Move, nothing held or acted on, Open); the still frames between the
    # grip opening and the hand moving away are Idle
    demo, t, truth, pose, grip = scripted
    for h in demo.hands:
        runs = _runs([x[h] for x in truth])
        closes, opens = _events(demo.plan, h, 1), _events(demo.plan, h, 0)
        for (a, _, i1), (b, _, _) in zip(runs, runs[1:]):
            if a == "Reach":
                assert b == "Take" and np.min(np.abs(closes - t[i1])) < 2 / RATE
        for k, (lab, i0, i1) in enumerate(runs):
            if lab == "Reach":
                assert not grip[h][i0:i1].any()
            if lab == "Release":
                before, j0, j1 = runs[k - 1]
                assert before == "Idle" and _speed(pose[h], j0, j1).max() < 1e-6     # still, open
                assert np.min(np.abs(opens - t[j0])) < 2 / RATE and not grip[h][i0:i1].any()
                assert _speed(pose[h], i0, i1).max() > 0.05
        assert {"Reach", "Take", "Release", "Idle", "PutSomethingSomewhere"} <= {r[0] for r in runs}


def test_hand_take_and_idle_are_still_carrying_moves_with_the_grip_closed(scripted):
    demo, t, truth, pose, grip = scripted
    for h in demo.hands:
        for lab, i0, i1 in _runs([x[h] for x in truth]):
            v = _speed(pose[h], i0, i1)
            if lab == "Take":
                assert grip[h][i0:i1].all() and v.max() < 1e-6
            elif lab == "Idle":
                assert not grip[h][i0:i1].any() and v.max() < 1e-6
            elif lab == "PutSomethingSomewhere":
                assert grip[h][i0:i1].all() and v.max() > 0.01     # moves (a short carry can be slow)


def _both_runs(demo, truth):
    B = demo.person.handedness
    return B, [r for r in _runs([x["both"] for x in truth]) if r[0] is not None]


def test_both_labels_are_the_join_scripts_phases_in_order(scripted):
    demo, t, truth, pose, grip = scripted
    B, runs = _both_runs(demo, truth)
    A = demo.plan.other(B)
    seq = [r[0] for r in runs]
    joins = sum(1 for s in demo.scene.steps if s.kind == "join")
    # per join: a wait after each grasp of X (a re-grasp grasps twice), one at the ready pose,
    # then the approach, the turn and the push
    per_join = " ".join(seq).replace("Idle Approach", "Idle|Approach").split("PinInHole")[:-1]
    assert len(per_join) == joins and seq[-1] == "PinInHole"
    for j in per_join:
        waits, rest = j.strip().split("|")
        assert set(waits.split()) == {"Idle"} and len(waits.split()) >= 2
        assert rest.split() == ["Approach", "Revolve"]
    assert set(seq) == set(BOTH_PHASES.values())
    for lab, i0, i1 in runs:      # only while both hands hold; the holder keeps still
        assert grip[A][i0:i1].all() and grip[B][i0:i1].all()
        assert _speed(pose[A], i0, i1).max() < 1e-6


def test_both_hands_holding_their_parts_still_is_two_hand_idle_or_a_join(scripted):
    # table 4's Idle is both hands holding parts still, far apart: every such hold of the
    # script (a re-grasp's first hold too) is a two-hand phase
    demo, t, truth, pose, grip = scripted
    held = [k for k, x in enumerate(truth) if x["left"] == x["right"] == "Take"
            and grip["left"][k] and grip["right"][k]]
    assert held and all(truth[k]["both"] is not None for k in held)


def test_a_lift_and_carry_to_the_ready_pose_is_one_movement(scripted):
    # the hand that lifts X from the table to the ready pose never stops on the way
    demo, t, truth, pose, grip = scripted
    B, runs = _both_runs(demo, truth)
    lab = [x[B] for x in truth]
    lifts = 0
    for k, (both, i0, i1) in enumerate(runs):
        if both == "Idle" and runs[k + 1][0] == "Approach":       # the hold at the ready pose
            j = i0
            while lab[j - 1] == "PutSomethingSomewhere":
                j -= 1
            v = _speed(pose[B], j, i0)
            n = len(v)
            assert v[n // 10: n - n // 10].min() > 0.02               # m/s: no stop on the way
            lifts += 1
    assert lifts == sum(1 for s in demo.scene.steps if s.kind == "join")


def test_idle_both_holds_still_approach_moves_in_to_where_the_turn_starts(scripted):
    demo, t, truth, pose, grip = scripted
    B, runs = _both_runs(demo, truth)
    both = [x["both"] for x in truth]
    for k, (lab, i0, i1) in enumerate(runs):
        if lab == "Idle":
            assert _speed(pose[B], i0, i1).max() < 1e-6
        if lab == "Approach":
            assert runs[k + 1][0] == "Revolve" and runs[k + 1][1] == i1
            d = np.linalg.norm(pose[B][0][i0:i1] - pose[B][0][i1 - 1], axis=1)
            # the carry from the ready pose (17-22 cm out) is no two-hand activity until
            # the part is within aligning reach (7-11 cm): then the hand, already moving,
            # is some centimetres from the touching pose, and always closer
            assert runs[k - 1][0] == "Idle" and both[i0 - 1] is None
            assert _speed(pose[B], i0 - 2, i0).min() > 0.01
            assert 0.03 < d[0] < 0.13 and np.all(np.diff(d) <= 1e-9)
            assert _speed(pose[B], i0, i1).max() > 0.1


def test_revolve_is_the_turn_into_line_pin_in_hole_the_push_after_it(scripted):
    demo, t, truth, pose, grip = scripted
    B, runs = _both_runs(demo, truth)
    opens = _events(demo.plan, B, 0)
    for k, (lab, i0, i1) in enumerate(runs):
        q = pose[B][1]
        if lab == "Revolve":
            pin_end = runs[k + 1][2] - 1
            out = np.array([angle_between(q[i], q[pin_end]) for i in range(i0, i1)])
            assert 0.40 < out[0] < 0.70 and out[-1] < 0.01     # 26-40 degrees out of line, turned in
            assert np.all(np.diff(out) <= 1e-6)
            before = angle_between(q[i0 - 1], q[pin_end])      # the turn starts where Revolve starts
            assert abs(before - out[0]) < 0.01
        if lab == "PinInHole":
            assert max(angle_between(q[i], q[i1 - 1]) for i in range(i0, i1)) < 1e-6   # no more turning
            moved = np.linalg.norm(pose[B][0][i0] - pose[B][0][i1 - 1])
            assert 0.003 < moved < 0.04                 # the pin goes in by millimetres to centimetres
            assert np.min(np.abs(opens - t[i1])) < 2 / RATE    # until the grip opens


def test_same_scene_person_seed_same_bytes(tmp_path):
    a = record("truss_small", 4, 9, tmp_path / "a.jsonl.gz", physics=False, precision=5)
    b = record("truss_small", 4, 9, tmp_path / "b.jsonl.gz", physics=False, precision=5)
    c = record("truss_small", 4, 10, tmp_path / "c.jsonl.gz", physics=False, precision=5)
    assert a.read_bytes() == b.read_bytes() != c.read_bytes()


def test_a_shipped_example_is_what_make_examples_writes(tmp_path):
    from vrdemo.sim.examples import EXAMPLES_DIR
    out = record("truss_small", 3, 0, tmp_path / "truss_p3.jsonl.gz", physics=False, precision=5)
    assert out.read_bytes() == (EXAMPLES_DIR / "truss_p3.jsonl.gz").read_bytes()


@pytest.mark.parametrize("scene", ["truss", "truss_small", "screw"])
def test_the_task_uses_every_part_the_scene_lays_out(scene):
    sc = load_scene(scene)
    used = {x.split(".")[0] for s in sc.steps if s.kind == "join" for x in (s.bring, s.onto)}
    assert used == {p.id for p in sc.parts}


@pytest.mark.parametrize("t2,d2", [(0.3, 1.2), (0.36, 0.05)])
def test_a_blended_movement_starts_and_ends_at_rest_on_its_poses_and_never_stops_between(t2, d2):
    from vrdemo.sim.humans.motion import blend_duration, blend_motion
    p0, pv, p1 = np.array([0.0, 0, 0.8]), np.array([0.0, 0, 0.9]), np.array([0.3, 0.1, 1.0])
    q0 = q1 = np.array([0, 0, 0, 1.0])
    fn = blend_motion(p0, q0, pv, p1, q1, 0.45, t2, d2)
    D = blend_duration(0.45, t2, d2)
    assert D == pytest.approx(max(0.45, t2 + d2))            # both movements have ended
    tau = np.linspace(0, 1, 2001)
    p, q = fn(tau)
    assert np.allclose(p[0], p0) and np.allclose(p[-1], p1) and np.allclose(q[-1], q1)
    v = np.linalg.norm(np.diff(p, axis=0), axis=1) / (D / 2000)
    assert max(v[0], v[-1]) < 0.01 * v.max()                   # from rest, to rest
    dips = [i for i in range(1, len(v) - 1) if v[i] < v[i - 1] and v[i] <= v[i + 1]]
    assert all(v[i] > 0.02 for i in dips)                      # m/s: it may slow down on the way, not stop
    assert np.linalg.norm(p - pv, axis=1).min() < 0.05         # it passes near the via point
