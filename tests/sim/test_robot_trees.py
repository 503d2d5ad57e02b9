"""The plan performed as a py_trees behaviour tree (``vrdemo execute --behaviour-tree``): the same
calls in the same order as ``vrdemo execute``, the same verdict, the same end state (two seeded
scenes, one of them through the command line)."""
import json
import re
from pathlib import Path

import pytest

pytest.importorskip("pybullet")
pytest.importorskip("py_trees")

from py_trees.common import Status                                    # noqa: E402

from vrdemo.cli import main                                            # noqa: E402
from vrdemo.reasoner.rules import load_rules                          # noqa: E402
from vrdemo.reasoner.taskgraph.plan_tree import plan_tree             # noqa: E402
from vrdemo.sim.robot.check import compare                            # noqa: E402
from vrdemo.sim.robot.executor import CallResult, execute, one_arm_order, steps_from_plan   # noqa: E402
from vrdemo.sim.robot.planner import expand                           # noqa: E402
from vrdemo.sim.robot.trees import execute_tree, tick_until_done      # noqa: E402
from vrdemo.sim.robot.world import RobotWorld                         # noqa: E402
from vrdemo.sim.scene import load_scene                               # noqa: E402

pytestmark = pytest.mark.sim
ROOT = Path(__file__).resolve().parents[2]
PLAN_PATH = ROOT / "tests" / "data" / "plan_truss_minimal_p2.json"
PLAN = json.loads(PLAN_PATH.read_text())
RULES = load_rules()
SCENE = load_scene("truss_small")


class Recorder:
    """Stands for the robot: records each call it is asked to run; fails the one named ``fail``."""

    def __init__(self, fail=None):
        self.results, self.fail = [], fail

    def call(self, call):
        ok = call.label != self.fail
        res = CallResult(call.label, ok, "" if ok else "told to fail", 0.0, 1 if ok else 2)
        self.results.append(res)
        return res


def _takes(deps, kinds):
    """A plan of steps each on its own part, a take or a release (of what the hand took)."""
    steps = []
    for i, (sid, d) in enumerate(deps.items()):
        part = f"p{kinds[sid][1]}"
        goal = {"type": "take", "object": part} if kinds[sid][0] == "take" else {"type": "release"}
        steps.append({"id": sid, "index": i, "activity": "Take" if goal["type"] == "take" else "Release",
                      "hand": kinds[sid][2], "objects": [part], "depends_on": list(d), "goal": goal})
    return {"format": "vrdemo-plan", "version": 1, "rec_id": "t", "steps": steps, "snaps": []}


@pytest.mark.parametrize("doc", [
    PLAN,
    # the arm goes on with the part it took: s0, then s2 (it releases p0), then s1
    _takes({"s0": [], "s1": [], "s2": ["s0"]},
           {"s0": ("take", 0, "left"), "s1": ("take", 1, "right"), "s2": ("release", 0, "left")}),
], ids=["fixture", "one-arm"])
def test_the_tree_runs_the_executors_calls_in_the_executors_order(doc):
    steps = steps_from_plan(doc)
    rec = Recorder()
    assert tick_until_done(plan_tree(doc, RULES), steps, rec) == Status.SUCCESS
    assert [r.label for r in rec.results] == [c.label for c in expand(one_arm_order(steps), RULES)]


def test_the_tree_stops_at_the_first_call_that_fails():
    steps = steps_from_plan(PLAN)
    calls = [c.label for c in expand(one_arm_order(steps), RULES)]
    rec = Recorder(fail=calls[20])
    assert tick_until_done(plan_tree(PLAN, RULES), steps, rec) == Status.FAILURE
    assert [r.label for r in rec.results] == calls[:21]


def _run(form, seed):
    world = RobotWorld(SCENE, seed=seed)
    try:
        lines = []
        report = form(PLAN, world, RULES, out=lines.append)
        return report, world.end_state(), lines
    finally:
        world.close()


@pytest.fixture(scope="module")
def executed():
    """``vrdemo execute``'s run of the fixture plan in a seeded scene: (report, end state, printed lines)."""
    runs = {}

    def get(seed):
        if seed not in runs:
            runs[seed] = _run(execute, seed)
        return runs[seed]
    return get


def test_the_tree_and_execute_build_the_same_assembly_in_a_seeded_scene(executed):
    (a, end_a, lines_a), (b, end_b, lines_b) = executed(5), _run(execute_tree, 5)
    assert a.ok and b.ok and a.failure is None and b.failure is None
    assert lines_a == lines_b and len(lines_a) == 48                   # the same calls, the same times
    assert end_a.joined == end_b.joined and len(end_a.joined) == 2
    assert compare(end_a, end_b, sorted(end_a.poses)).ok               # every part within 1 cm, 5 degrees
    assert b.verdict.ok and b.verdict.errors.keys() == a.verdict.errors.keys()


def _report(lines):
    """The report's lines without the wall-clock times."""
    return [re.sub(r" in [\d.]+ s \([\d.]+x real time\)", "", line) for line in lines]


def test_execute_with_behaviour_tree_prints_the_same_report_as_execute(executed, capsys):
    a, _, lines_a = executed(2)
    assert main(["execute", str(PLAN_PATH), "--seed", "2", "--behaviour-tree"]) == 0
    tree = capsys.readouterr()
    assert tree.err == ""
    assert _report(tree.out.splitlines()) == _report(lines_a + a.to_text().splitlines())
    assert a.ok and "success: the robot's assembly matches the demonstration" in tree.out
