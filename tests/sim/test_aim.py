"""The person aims a join at where the mate and the part in its hand are seen to be (sim.humans.aim)."""
import numpy as np
import pytest

from vrdemo.sim.humans import demonstrate
from vrdemo.sim.humans.aim import Aim, Aiming, aim_weight, aimed_pose, correction
from vrdemo.sim.poses import axis_angle, compose, inverse, relative
from vrdemo.sim.scene import load_scene
from vrdemo.sim.thresholds import load_thresholds


def _pose(rng, spread=0.3):
    ax = rng.normal(size=3)
    return rng.normal(scale=spread, size=3), axis_angle(ax / np.linalg.norm(ax), float(rng.uniform(0, np.pi)))


def _aim(rng, **kw):
    times = dict(t_watch=1.0, t_look=1.5, t_aimed=2.0, t_release=4.0, t_done=4.6)
    times.update(kw)
    return Aim("right", "rod_1", "node_1", _pose(rng), _pose(rng, 0.05), **times)


def test_the_corrected_hand_puts_the_part_where_the_script_meant_it_relative_to_the_seen_mate():
    rng = np.random.default_rng(0)
    for _ in range(20):
        aim = _aim(rng)
        nudge = (rng.normal(scale=0.005, size=3), axis_angle(np.array([0, 0, 1.0]), 0.01))
        mate_seen = compose(*nudge, *aim.mate_pose)                 # the mate is 5 mm off the belief
        in_hand = compose(*aim.part_offset, rng.normal(scale=0.004, size=3),
                          axis_angle(np.array([1.0, 0, 0]), 0.02))   # the grip closed a little off
        hand = _pose(rng)                                           # the planned hand pose
        meant = relative(*aim.mate_pose, *compose(*hand, *aim.part_offset))
        p, q = aimed_pose(*hand, correction(aim, mate_seen, in_hand), 1.0)
        got = relative(*mate_seen, *compose(p, q, *in_hand))
        np.testing.assert_allclose(got[0], meant[0], atol=1e-9)
        assert abs(abs(float(got[1] @ meant[1])) - 1.0) < 1e-9
        # nothing seen off the belief: no correction
        p0, q0 = aimed_pose(*hand, correction(aim, aim.mate_pose, aim.part_offset), 1.0)
        np.testing.assert_allclose(p0, hand[0], atol=1e-12)


def test_the_correction_ramps_in_over_the_carry_holds_and_ramps_out_over_the_retreat():
    aim = _aim(np.random.default_rng(1))
    ts = np.linspace(0.0, 5.0, 2001)
    w = np.array([aim_weight(aim, t) for t in ts])
    assert np.all(w[ts <= aim.t_look] == 0) and np.all(w[ts >= aim.t_done] == 0)
    assert np.all(w[(ts >= aim.t_aimed) & (ts <= aim.t_release)] == 1)
    ramp_in = w[(ts > aim.t_look) & (ts < aim.t_aimed)]
    ramp_out = w[(ts > aim.t_release) & (ts < aim.t_done)]
    assert np.all(np.diff(ramp_in) > 0) and np.all(np.diff(ramp_out) < 0)
    assert np.max(np.abs(np.diff(w))) < 0.01                       # no jump anywhere
    with pytest.raises(ValueError):
        _aim(np.random.default_rng(2), t_aimed=1.2)                 # aimed before looking


def test_aiming_watches_then_corrects_one_hand_and_leaves_the_other_alone():
    rng = np.random.default_rng(3)
    aim = _aim(rng)
    off = (np.array([0.004, 0.0, 0.0]), np.array([0, 0, 0, 1.0]))
    asked = []

    def seen(a):
        asked.append(a)
        return compose(*off, *a.mate_pose), a.part_offset

    aiming = Aiming([aim], ("left", "right"))
    hp = np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    hq = np.array([[0, 0, 0, 1.0], [0, 0, 0, 1.0]])
    out = {}
    for t in np.arange(0.0, 5.0, 0.01):
        p, q = aiming.hand_poses(float(t), hp, hq, seen)
        out[round(float(t), 2)] = p.copy()
        np.testing.assert_array_equal(p[0], hp[0])                 # the left hand is never touched
    assert 40 <= len(asked) <= 52                                   # watched over the 0.5 s hold, at 100 Hz
    np.testing.assert_array_equal(out[1.2], hp)                     # watching moves nothing
    np.testing.assert_allclose(out[3.0][1], hp[1] + off[0], atol=1e-12)   # the mate seen 4 mm along x
    np.testing.assert_array_equal(out[4.9], hp)                     # let go after the retreat
    np.testing.assert_array_equal(hp, [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])   # inputs unchanged


def test_every_join_of_a_demonstration_has_its_aim_inside_the_join():
    sc = load_scene("truss")
    demo = demonstrate(sc, 3, 4, thresholds=load_thresholds())
    joins = [s for s in sc.steps if s.kind == "join"]
    assert len(demo.aims) == len(joins)
    phases = demo.plan.both
    for aim, step in zip(demo.aims, joins):
        assert (aim.part, aim.mate) == (step.bring.split(".")[0], step.onto.split(".")[0])
        assert aim.hand == demo.person.handedness
        waiting = [t0 for t0, t1, ph in phases if ph == "waiting" and abs(t1 - aim.t_look) < 1e-9]
        inserting = [t1 for t0, t1, ph in phases if ph == "inserting" and t0 > aim.t_look]
        assert waiting and waiting[0] <= aim.t_watch          # watched while held still at the ready pose
        assert inserting and aim.t_release == pytest.approx(inserting[0])   # kept until the grip opens


@pytest.mark.parametrize("person", [2, 7])   # both fail this test without aiming
def test_in_the_pybullet_world_the_turned_part_rests_on_its_mate(person):
    # Without aiming, the part the person turned into line sat up to 4 mm inside or
    # 4 mm off its mate (turn-end pin-to-hole distance 8.6 to 16.6 mm, standard
    # deviation 1.8 mm over 64 joins); aiming at what is seen leaves the tremor.
    from vrdemo.sim.world import play_physics
    from vrdemo.sim.scene.snap import connectable_pairs
    sc = load_scene("truss")
    demo = demonstrate(sc, person, 5, thresholds=load_thresholds())
    frames = play_physics(demo)
    conns = {p.id: p.connectors for p in sc.parts}
    ends = []
    aims = iter(demo.aims)
    for a, b in zip(frames, frames[1:]):
        if a["truth"]["both"] == "Revolve":
            assert a["contacts"], a["t"]                       # the turned part touches its mate
        if a["truth"]["both"] == "Revolve" and b["truth"]["both"] == "PinInHole":
            poses = {o: (np.asarray(v["pos"]), np.asarray(v["quat"])) for o, v in _poses(frames, b).items()}
            aim = next(aims)
            loose = {"epsilon_d": 0.05, "epsilon_cos": 0.5, "ccc_size": 0.2}
            ends.append(connectable_pairs(poses, conns, [aim.part], [aim.mate], loose)[0][0])
    # the script turns the pin into line 0.3 mm off the mate's face, 1.8-3.6 mm to the side:
    # 12.4-12.8 mm from the hole's connector, which sits 12 mm inside the node
    assert len(ends) == 4 and all(11.0e-3 < d < 15.0e-3 for d in ends), ends


def _poses(frames, upto):
    out = {}
    for f in frames:
        out.update(f["objects"])
        if f is upto:
            return out
    return out
