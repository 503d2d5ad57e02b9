"""The robot follows a live demonstration (vrdemo.live.follow): steps offered as they become final."""
import copy
import time
from pathlib import Path

import pytest

pytest.importorskip("pybullet")

from vrdemo.live.follow import FollowOptions, RobotFollower, next_step, settled_time   # noqa: E402
from vrdemo.reasoner.pipeline import reason                                          # noqa: E402
from vrdemo.reasoner.rules import load_rules                                         # noqa: E402
from vrdemo.reasoner.taskgraph import plan_to_dict, task_graph_from_results           # noqa: E402
from vrdemo.reasoner.taskgraph.robot_steps import holding_after                      # noqa: E402
from vrdemo.reasoner.tree import load_model                                          # noqa: E402
from vrdemo.sim.robot.executor import check_plan, execute, one_arm_order             # noqa: E402
from vrdemo.sim.robot.world import RobotWorld                                        # noqa: E402
from vrdemo.sim.scene import load_scene                                              # noqa: E402

pytestmark = pytest.mark.sim
ROOT = Path(__file__).resolve().parents[1]
RECORDING = ROOT / "sim" / "examples" / "truss_p3.jsonl.gz"      # scene truss_small; vrdemo execute succeeds on it
RULES = load_rules()
SCENE = load_scene("truss_small")
SEED = 1          # the robot's table: parts moved up to 3 cm and 15 degrees (FollowOptions' default)
SPEED = 6.0       # the demonstration replayed this many times faster than it was recorded


@pytest.fixture(scope="module")
def plan():
    """The final plan of the recording, as vrdemo execute makes it (commands.load_plan)."""
    res = reason(str(RECORDING), load_model(None, RULES))
    return plan_to_dict(task_graph_from_results([res], RULES))


def early_put_down(doc):
    """The plan with the person's first carry of node_1 a put-down at its final place (a person who puts
    the base part where the assembly ends first, then builds on it): a plan the robot follows live."""
    d = copy.deepcopy(doc)
    last = [s for s in d["steps"] if (s.get("goal") or {}).get("type") == "place"
            and s["goal"]["object"] == "node_1"][-1]
    first = next(s for s in d["steps"] if (s.get("goal") or {}).get("type") in ("move", "place"))
    assert first["goal"]["object"] == "node_1"
    first["goal"] = dict(first["goal"], type="place", pose=copy.deepcopy(last["goal"]["pose"]))
    return d


def prefix(doc, t):
    """The plan as a recogniser has it at demonstration time ``t``: the steps that ended by then, and the
    settled time (every step that starts before it has ended, but for those in progress)."""
    final = [s["id"] for s in doc["steps"] if s["t_end"] <= t]
    partial = dict(doc, steps=[s for s in doc["steps"] if s["id"] in final],
                   snaps=[sn for sn in doc["snaps"] if sn["step"] in final])
    settled = min([t] + [s["t_start"] for s in doc["steps"] if s["t_end"] > t])
    return partial, final, settled


def follow_live(doc, recording=None, speed=SPEED, **kw):
    """Offer the plan's steps as they end (the demonstration replayed ``speed`` times faster), then finish."""
    events = []
    f = RobotFollower(RULES, FollowOptions(scene="truss_small", robot_seed=SEED), publish=events.append,
                      session="t", **kw)
    t0 = time.time()
    for t in sorted({s["t_end"] for s in doc["steps"]}):
        time.sleep(max(0.0, t0 + t / speed - time.time()))
        partial, final, settled = prefix(doc, t)
        now = time.time()
        f.offer(partial, final, {i: now for i in final}, settled_until=settled)
    return f.finish(doc, recording=recording, timeout_s=240), events


def offline(doc, recording=None):
    w = RobotWorld(SCENE, seed=SEED)
    try:
        return execute(doc, w, RULES, out=lambda line: None, recording=recording)
    finally:
        w.close()


def check_rows(rep, doc):
    """Every step started after it was offered and after the steps it needs were done; delays >= 0."""
    steps = {s.id: s for s in check_plan(doc, SCENE, RULES)}
    rows = {r.id: r for r in rep.rows}
    assert set(rows) == set(steps)
    for r in rep.rows:
        assert r.started_wall is not None and r.done_wall >= r.started_wall
        assert r.started_wall >= r.offered_wall and r.delay_s is not None and r.delay_s >= 0
        for d in steps[r.id].depends_on:
            assert rows[d].done_wall <= r.started_wall, (r.id, d)


# ------------------------------------------------------------------ which step when (no robot)
def test_the_steps_decided_while_the_plan_grows_are_vrdemo_executes_order(plan):
    for doc in (plan, early_put_down(plan)):
        expect = [s.id for s in one_arm_order(check_plan(doc, SCENE, RULES))]
        done, current = [], None
        for t in sorted({s["t_end"] for s in doc["steps"]}):
            partial, final, settled = prefix(doc, t)
            while True:
                step, why = next_step(partial, final, done, current, settled)
                if step is None:
                    assert why
                    break
                assert step.id in final
                done.append(step.id)
                current = holding_after(step, current)
        assert done == expect


def test_without_a_settled_time_the_hands_last_final_steps_bound_it(plan):
    partial, final, _ = prefix(plan, 6.0)
    last = {h: max(s["t_end"] for s in partial["steps"] if h in s["hands"]) for h in ("left", "right")
            if any(h in s["hands"] for s in partial["steps"])}
    assert settled_time(partial, final) == (min(last.values()) if len(last) == 2 else float("-inf"))
    assert settled_time(partial, final, 5.0) == 5.0


def test_a_step_needing_an_end_pose_waits_for_its_assemblys_put_down(plan):
    partial, final, settled = prefix(plan, 20.0)         # node_1 is put down only at the end
    step, why = next_step(partial, final, [], None, settled, rules=RULES)
    assert step is None and "end pose of node_1" in why
    early = early_put_down(plan)
    partial, final, settled = prefix(early, 20.0)
    step, why = next_step(partial, final, [], None, settled, rules=RULES)
    assert step is not None and step.id == "s0", why


# ------------------------------------------------------------------ the robot
def test_following_the_recording_ends_as_vrdemo_execute_does(plan):
    off = offline(plan, str(RECORDING))
    assert off.ok
    rep, events = follow_live(plan, str(RECORDING))
    assert rep.ok and rep.failure is None and rep.same_order, rep.to_text()
    assert rep.verdict.ok == off.verdict.ok and set(rep.verdict.errors) == set(off.verdict.errors)
    assert rep.execution.joined == off.joined
    check_rows(rep, plan)
    # the plan says where node_1's assembly ends only at its last put-down: the robot waits for it
    assert all(r.started_wall >= min(x.offered_wall for x in rep.rows if x.id == "s18") for r in rep.rows)
    started = [e for e in events if e.get("status") == "started"]
    assert [e["step"] for e in started] == [r.id for r in rep.rows]
    assert all(e["event"] == "robot" and e["session"] == "t" and e["delay_s"] >= 0 for e in started)
    assert events[-1]["status"] == "finished" and events[-1]["ok"] is True


def test_the_robot_follows_a_demonstration_that_puts_the_base_down_first(plan):
    doc = early_put_down(plan)
    off = offline(doc)
    assert off.ok, off.to_text()
    pictures = []
    rep, events = follow_live(doc, speed=3.0, snapshot=lambda session, png: pictures.append((session, png)))
    assert rep.ok and rep.same_order and not rep.notes, rep.to_text()
    assert rep.execution.joined == off.joined
    check_rows(rep, doc)
    live = [r for r in rep.rows if not r.at_finish]
    # node_1's put-down is decided with the first join (14.9 s), rod_2's grasp waits for its join (28.1 s,
    # where it ends): the steps up to the first join's release are free to go while the person demonstrates
    expect = [s.id for s in one_arm_order(check_plan(doc, SCENE, RULES))]
    assert len(live) >= 5 and [r.id for r in live] == expect[:len(live)], rep.to_text()
    done = [e for e in events if e.get("status") == "done"]
    assert len(done) == len(rep.rows) and all("ok" in e["detail"] for e in done)
    assert len(pictures) == len(rep.rows) and all(s == "t" and png[:8] == b"\x89PNG\r\n\x1a\n"
                                                  for s, png in pictures)
    assert "delay from the end of a step" in rep.text


def test_a_failing_plan_is_reported_with_the_failing_calls_reason(plan):
    doc = early_put_down(plan)
    for s in doc["steps"]:                 # node_1's put-downs out of the arm's reach
        if (s.get("goal") or {}).get("type") == "place" and s["goal"]["object"] == "node_1":
            s["goal"]["pose"] = {"position": [-0.45, 0.1, 1.1], "quaternion": [0, 0, 0, 1]}
    off = offline(doc)
    assert not off.ok and "node_1" in off.failure
    rep, events = follow_live(doc, speed=12.0)
    assert not rep.ok and rep.verdict is None
    assert rep.failure.split(":")[:2] == off.failure.split(":")[:2], (rep.failure, off.failure)
    failed = [r for r in rep.rows if r.ok is False]
    assert len(failed) == 1 and rep.failure.startswith(failed[0].id + " ")
    assert all(r.ok is None and r.started_wall is None for r in rep.rows[rep.rows.index(failed[0]) + 1:])
    assert any(e.get("status") == "failed" and e["step"] == failed[0].id and rep.failure in e["detail"]
               for e in events)
