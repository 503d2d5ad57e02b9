"""The simulated UR5 performs a demonstrated plan."""
import copy
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pybullet")

from vrdemo.reasoner.rules import load_rules                     # noqa: E402
from vrdemo.sim.robot.executor import check_plan, execute, steps_from_plan   # noqa: E402
from vrdemo.sim.robot.planner import PlanError                    # noqa: E402
from vrdemo.sim.robot.postconditions import POSTCONDITIONS, missing_names   # noqa: E402
from vrdemo.sim.robot.primitives import PRIMITIVES   # noqa: E402
from vrdemo.sim.robot.world import RobotWorld, start_poses        # noqa: E402
from vrdemo.sim.scene import load_scene                           # noqa: E402

pytestmark = pytest.mark.sim
ROOT = Path(__file__).resolve().parents[2]
PLAN = json.loads((ROOT / "tests" / "data" / "plan_truss_minimal_p2.json").read_text())
RULES = load_rules()
SCENE = load_scene("truss_small")


def test_every_primitive_and_postcondition_of_the_plan_library_is_registered():
    assert set(RULES.primitives) <= set(PRIMITIVES)
    assert {p.postcondition for p in RULES.primitives.values()} <= set(POSTCONDITIONS)
    assert missing_names(RULES) == []


def test_a_plan_library_naming_an_unknown_primitive_is_refused(tmp_path):
    (tmp_path / "mine.yaml").write_text("primitives:\n  wiggle: {postcondition: wobbly, time_limit: 2}\n")
    rules = load_rules([tmp_path])
    with pytest.raises(PlanError, match="plan library names what the robot cannot do: primitive 'wiggle'"):
        check_plan(PLAN, SCENE, rules)


def test_start_poses_are_seeded_and_seed_0_is_the_layout():
    assert all(np.allclose(p, SCENE.part(o).pos) for o, (p, q) in start_poses(SCENE, 0).items())
    a, b = start_poses(SCENE, 7), start_poses(SCENE, 7)
    assert all(np.array_equal(a[o][0], b[o][0]) and np.array_equal(a[o][1], b[o][1]) for o in a)
    moved = [np.linalg.norm(a[o][0][:2] - np.asarray(SCENE.part(o).pos)[:2]) for o in a]
    assert 0 < max(moved) <= 0.03 * 2 ** 0.5 + 1e-9


def test_the_same_seed_gives_the_same_start_state():
    w1, w2 = RobotWorld(SCENE, seed=5), RobotWorld(SCENE, seed=5)
    try:
        s1, s2 = w1.end_state(), w2.end_state()
        assert all(np.allclose(s1.poses[o][0], s2.poses[o][0], atol=1e-9) for o in s1.poses)
    finally:
        w1.close()
        w2.close()


def test_plan_steps_take_their_pairs_join_and_releases_their_hands_part():
    steps = {s.id: s for s in steps_from_plan(PLAN)}
    assert (steps["s8"].part, steps["s8"].mate, steps["s8"].connectors) == ("rod_1", "node_1", ("rod_1.a", "node_1.c0"))
    assert steps["s9"].part == "rod_1" and steps["s19"].part == "node_1"


def test_an_align_step_takes_the_join_of_its_parts_sub_assemblies():
    pose = {"position": [0.163, 0, 0], "quaternion": [0, 0, 0, 1]}
    doc = {"steps": [
        {"id": "a", "index": 0, "activity": "Approach", "goal": {"type": "align", "objects": ["node_1", "node_2"]}},
        {"id": "j", "index": 1, "activity": "PinInHole", "goal": {
            "type": "join", "moved": "node_2", "reference": "rod_1", "connectors": ["node_2.c2", "rod_1.b"],
            "pose": pose}}],
        "snaps": [{"step": "j", "assemblies": [["node_2"], ["node_1", "rod_1"]]}]}
    align = steps_from_plan(doc)[0]
    assert (align.part, align.mate, align.connectors) == ("node_2", "rod_1", ("node_2.c2", "rod_1.b"))


def _bad(change):
    doc = copy.deepcopy(PLAN)
    change(doc)
    return doc


@pytest.mark.parametrize("doc, message", [
    (_bad(lambda d: d["steps"][3]["goal"].update(object="rod_9")), "step s3 .Reach. names rod_9, which scene truss_small lacks"),
    (_bad(lambda d: d["objects"].update(node_2="node")), "from another scene"),
    (_bad(lambda d: d["steps"][0].update(activity="Hover")), "step s0 .Hover.: rules: activity 'Hover' has no plan"),
    (_bad(lambda d: d.update(steps=[], snaps=[])), "no step for the robot to perform"),
    (_bad(lambda d: d.pop("steps")), "no list of steps"),
    (_bad(lambda d: d["steps"][0].pop("id")), "a step is malformed .KeyError"),
    (_bad(lambda d: [s["goal"].update(connectors=["rod_1a", "node_1.c0"]) for s in d["steps"]
                     if (s.get("goal") or {}).get("type") == "join"]), "needs two connectors written object.connector"),
    (_bad(lambda d: [s["goal"].update(connectors=["rod_9.a", "node_1.c0"]) for s in d["steps"]
                     if (s.get("goal") or {}).get("type") == "join"]), "names connector rod_9.a, which scene"),
    (_bad(lambda d: [s["goal"].update(pose={"position": [0, 0], "quaternion": [0, 0, 0, 1]}) for s in d["steps"]
                     if (s.get("goal") or {}).get("type") == "join"]), "a pose is 3 coordinates and a quaternion of 4"),
])
def test_bad_plans_are_refused_in_one_line(doc, message):
    with pytest.raises(PlanError, match=message) as e:
        check_plan(doc, SCENE, RULES)
    assert "\n" not in str(e.value)


def test_the_cli_refuses_a_plan_from_another_scene_with_exit_2_and_writes_nothing(tmp_path, capsys):
    from vrdemo.cli import main
    p = tmp_path / "plan.json"
    p.write_text(json.dumps(PLAN))
    snap = tmp_path / "end.png"
    assert main(["execute", str(p), "--scene", "truss", "--snapshot", str(snap)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "from another scene" in err[0]
    assert not snap.exists()


def test_an_unreachable_goal_is_a_reported_failed_step():
    doc = _bad(lambda d: [s["goal"]["pose"].update(position=[-0.45, 0.1, 1.1]) for s in d["steps"]
                          if s["goal"].get("type") in ("move", "place")])
    w = RobotWorld(SCENE, seed=0)
    try:
        rep = execute(doc, w, RULES, out=lambda line: None)
    finally:
        w.close()
    assert not rep.ok and rep.failure and "node_1" in rep.failure


REC = ROOT / "sim" / "examples" / "truss_minimal_p2.jsonl.gz"


@pytest.mark.parametrize("seed", [0, 3, 11])
def test_the_demonstrated_truss_is_built_and_matches_the_demonstration(seed):
    lines = []
    w = RobotWorld(SCENE, seed=seed)
    try:
        rep = execute(PLAN, w, RULES, out=lines.append, recording=REC)
    finally:
        w.close()
    assert rep.ok, rep.to_text()
    assert {frozenset(p) for p in rep.joined} == {frozenset({"rod_1.a", "node_1.c0"}), frozenset({"rod_2.a", "node_1.c1"})}
    assert rep.verdict.ok and max(d for d, _ in rep.verdict.errors.values()) < 0.01
    assert len(lines) == len(rep.calls) == 48 and all(" ok " in line for line in lines)
    assert rep.sim_time > 30


class _Guard:
    """A client that refuses to read a part's pose unless the world marks the call its own."""

    def __init__(self, client):
        self._c, self.trusted, self.parts = client, 0, set()

    def __getattr__(self, name):
        attr = getattr(self._c, name)
        if name != "getBasePositionAndOrientation":
            return attr

        def guarded(body, *a, **kw):
            if body in self.parts and not self.trusted:
                raise AssertionError(f"true pose of body {body} read outside the world's snap and judge")
            return attr(body, *a, **kw)
        return guarded


def test_the_executor_never_reads_true_poses_and_joins_the_first_rod():
    from vrdemo.sim.world import bullet_client
    guard = _Guard(bullet_client())
    w = RobotWorld(SCENE, seed=0, client=guard)
    guard.parts = set(w.world.body.values())
    close = w.arm.close_gripper

    def closing(*a, **kw):                  # the grasp constraint (simulated physics) reads once
        guard.trusted += 1
        try:
            return close(*a, **kw)
        finally:
            guard.trusted -= 1
    w.arm.close_gripper = closing
    try:
        rep = execute(PLAN, w, RULES, out=lambda line: None)
    finally:
        w.close()
    assert frozenset({"rod_1.a", "node_1.c0"}) in {frozenset(p) for p in rep.joined}
    assert frozenset({"rod_2.a", "node_1.c1"}) in {frozenset(p) for p in rep.joined}
    assert rep.real_time_factor > 0


def test_a_negative_seed_is_refused_by_the_parser(capsys):
    from vrdemo.cli import main
    with pytest.raises(SystemExit) as e:
        main(["execute", "plan.json", "--seed", "-1"])
    assert e.value.code == 2 and "--seed: must be an integer 0..4294967295, got -1" in capsys.readouterr().err


def test_the_judge_refuses_to_call_nothing_a_match():
    from vrdemo.sim.robot.check import EndState, compare
    v = compare(EndState(set(), {}), EndState(set(), {}))
    assert not v.ok and v.reasons == ["nothing to compare: the demonstration joined no parts"]


def test_the_demonstrations_joins_come_from_the_plan_when_the_recording_logs_no_snaps(tmp_path):
    import gzip
    from vrdemo.sim.robot.executor import person_end_state
    lines = gzip.open(REC, "rt").read().splitlines()
    given = {frozenset(e["connectors"]) for ln in lines[1:] for e in json.loads(ln).get("events", [])
             if e.get("type") == "snap"}
    assert len(given) == 2
    bare = tmp_path / "bare.jsonl.gz"
    with gzip.open(bare, "wt") as f:
        for ln in lines:
            d = json.loads(ln)
            d.pop("events", None)
            f.write(json.dumps(d) + "\n")
    doc = {"snaps": [{"connectors": sorted(p), "derived": True} for p in given]}
    scene = load_scene("truss_small")
    assert person_end_state(doc, scene, bare).joined == given
    # a recording's own snap events decide over the plan's
    assert person_end_state({"snaps": []}, scene, REC).joined == given
    assert person_end_state({"snaps": []}, scene, bare).joined == set()
