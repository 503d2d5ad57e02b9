"""The robot performs a plan: steps in an order the dependencies allow, each primitive checked.

:func:`execute` takes a plan (the JSON document of
``reasoner.taskgraph.plan_json``), a :class:`~.world.RobotWorld` and the
rules. It gives the performing part (:func:`perform`) only the world's
:class:`~.world.Robot` (arm, perception, the joined pairs); the world's
true poses are read once, at the end, by the judge
(:meth:`RobotWorld.end_state`, :func:`.check.compare`).

Each primitive call runs within its time limit (simulated seconds), its
postcondition is checked, a failed one is retried once (:func:`run_call`);
every call is printed as it ends (one line, flushed); the first call that
fails twice stops the run with its reason. The plan's steps, their calls and
the order one arm follows are the reasoner's
(``reasoner.taskgraph.robot_steps``). :func:`judged` judges any performer
of that signature, such as the behaviour tree's (:mod:`.trees`).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ...reasoner.taskgraph.robot_steps import one_arm_order, plan_joins, plan_pose, steps_from_plan
from ..poses import compose, inverse, quat_matrix
from .check import EndState, Verdict, compare
from .planner import Call, PlanError, Step, expand
from .postconditions import POSTCONDITIONS, missing_names
from .primitives import PRIMITIVES, Context

__all__ = ["ExecutionReport", "CallResult", "execute", "judged", "judge", "perform", "context", "run_call",
           "run_calls", "call_line", "steps_from_plan", "one_arm_order", "plan_targets", "person_end_state",
           "check_plan", "PLACE_DROP"]

PLACE_DROP = 0.002     # m: a part is set down this far above where it rests


@dataclass(frozen=True)
class CallResult:
    label: str
    ok: bool
    reason: str
    sim_time: float
    tries: int


@dataclass(frozen=True)
class ExecutionReport:
    """What happened: every call, the failure (if any), the verdict, the times."""
    ok: bool
    calls: tuple
    failure: str | None
    verdict: Verdict | None
    sim_time: float
    wall_time: float
    joined: tuple = ()

    @property
    def real_time_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf

    def to_text(self) -> str:
        head = ("success" if self.ok else "failure") + f": {len(self.calls)} primitive calls, " \
               f"{self.sim_time:.1f} s simulated in {self.wall_time:.1f} s ({self.real_time_factor:.1f}x real time)"
        lines = [head]
        if self.failure:
            lines.append(f"failed: {self.failure}")
        if self.verdict is not None:
            lines.append(self.verdict.to_text())
        return "\n".join(lines)


def _assembly_frames(doc, root: str) -> dict:
    """Each part joined (by the plan's joins) to ``root``: its pose in ``root``'s frame."""
    edges = {}
    for j in plan_joins(doc):
        g = j["goal"]
        if g.get("pose") is None:
            continue
        p, q = plan_pose(g["pose"])
        edges.setdefault(g["reference"], []).append((g["moved"], (np.asarray(p), np.asarray(q))))
        edges.setdefault(g["moved"], []).append((g["reference"], inverse(np.asarray(p), np.asarray(q))))
    out = {root: (np.zeros(3), np.array([0.0, 0, 0, 1]))}
    todo = [root]
    while todo:
        a = todo.pop()
        for b, t in edges.get(a, []):
            if b not in out:
                out[b] = compose(*out[a], *t)
                todo.append(b)
    return out


def _rest(scene, part, pose):
    """``pose`` moved down or up to where ``part`` rests on the table (orientation kept)."""
    R = quat_matrix(pose[1])
    z = scene.table.top + float(np.abs(R[2]) @ (np.asarray(scene.part(part).size, float) / 2))
    return (np.array([pose[0][0], pose[0][1], z]), np.asarray(pose[1], float))


def plan_targets(doc: dict, scene) -> dict:
    """Part -> its end pose on the table: the place goal of its assembly, through the joins.

    A part moved by a ``move`` step with no place after it: the move's pose
    laid on the table.
    """
    targets = {}
    for s in doc["steps"]:
        g = s.get("goal") or {}
        if g.get("type") == "move" and g.get("pose") and g["object"] not in targets:
            targets[g["object"]] = _rest(scene, g["object"], plan_pose(g["pose"]))
    for s in doc["steps"]:
        g = s.get("goal") or {}
        if g.get("type") == "place" and g.get("pose"):
            base = _rest(scene, g["object"], plan_pose(g["pose"]))
            base = (base[0] + [0, 0, PLACE_DROP], base[1])
            for part, rel in _assembly_frames(doc, g["object"]).items():
                targets[part] = compose(*base, *rel)
    return targets


def person_end_state(doc: dict, scene, recording=None) -> EndState:
    """The demonstration's end state: from the recording (snap events, last poses), else the plan.

    A recording that logs no snap events has its joins from the plan made of it
    (``doc``'s snaps, derived from the connector mechanism by the reasoner).
    """
    if recording is not None:
        from ..physics.replay import read_frames
        _, frames = read_frames(recording)
        poses, joined = {}, set()
        for f in frames:
            for o, d in (f.get("objects") or {}).items():
                poses[o] = (np.asarray(d["pos"], float), np.asarray(d["quat"], float))
            for e in f.get("events") or []:
                if e.get("type") == "snap":
                    joined.add(frozenset(e["connectors"]))
        if not joined:
            joined = {frozenset(s["connectors"]) for s in doc.get("snaps", [])}
        return EndState(joined, poses)
    joined = {frozenset(s["connectors"]) for s in doc.get("snaps", [])}
    targets = plan_targets(doc, scene)
    return EndState(joined, {p: (t[0] - [0, 0, PLACE_DROP], t[1]) for p, t in targets.items()})


def check_plan(doc: dict, scene, rules) -> list[Step]:
    """The plan's steps, refused (PlanError, one line) when the scene or the rules cannot perform it."""
    if doc.get("format") != "vrdemo-plan":
        raise PlanError("plan: not a vrdemo-plan document (format %r)" % doc.get("format"))
    have = {p.id: p.type for p in scene.parts}
    if not isinstance(doc.get("steps"), list):
        raise PlanError("plan: no list of steps")
    try:
        steps = steps_from_plan(doc)
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
        raise PlanError(f"plan: a step is malformed ({type(e).__name__}: {e})") from None
    if not any(s.activity not in rules.with_role("idle") for s in steps):
        raise PlanError("plan: no step for the robot to perform")
    for s in steps:
        if s.goal is not None and (len(s.goal) != 2 or len(s.goal[0]) != 3 or len(s.goal[1]) != 4):
            raise PlanError(f"plan: step {s.id} is malformed: a pose is 3 coordinates and a quaternion of 4")
        for name in (s.part, s.mate):
            if name is not None and name not in have:
                raise PlanError(f"plan: step {s.id} ({s.activity}) names {name}, which scene {scene.name} lacks")
        if s.connectors is not None and (len(s.connectors) != 2 or not all(
                isinstance(ref, str) and "." in ref for ref in s.connectors)):
            raise PlanError(f"plan: step {s.id} needs two connectors written object.connector, "
                            f"got {list(s.connectors)}")
        for ref in s.connectors or ():
            o, c = ref.split(".", 1)
            if o not in have or c not in {k.id for k in scene.part(o).connectors}:
                raise PlanError(f"plan: step {s.id} names connector {ref}, which scene {scene.name} lacks")
    objects = doc.get("objects", {})
    wrong = {o: t for o, t in objects.items() if have.get(o) != t}
    if wrong or set(objects) != set(have):
        raise PlanError(f"plan: from another scene: its parts {sorted(objects.items())} "
                        f"are not scene {scene.name}'s {sorted(have.items())}")
    missing = missing_names(rules)
    if missing:
        raise PlanError("plan library names what the robot cannot do: " + ", ".join(missing))
    expand(steps, rules)            # an activity with no plan, a step with no part: refused here
    return steps


def context(doc: dict, robot, scene, thresholds: dict) -> Context:
    """What the robot knows as it starts to perform ``doc``: the scene's parts as specified, the
    thresholds and each part's end pose on the table; nothing seen yet."""
    return Context(robot, {p.id: p for p in scene.parts}, dict(thresholds), plan_targets(doc, scene))


def run_call(ctx: Context, call: Call, time_scale: float = 1.0) -> CallResult:
    """One primitive call: the primitive within its time limit, then its postcondition; a call that
    fails is tried once more. The result names the reason of a failure (and the first try's)."""
    prim, post = PRIMITIVES[call.primitive], POSTCONDITIONS[call.postcondition]
    limit = call.time_limit * time_scale
    reason, t_used, first = "", 0.0, ""
    for attempt in (1, 2):
        t0 = ctx.arm.sim_time
        ok, reason = prim(ctx, call.step, limit)
        t_used = ctx.arm.sim_time - t0
        if ok and t_used > limit + 1e-6:
            ok, reason = False, f"took {t_used:.2f} s, over its time limit of {limit:.1f} s"
        if ok:
            ok, why = post(ctx, call.step)
            reason = "" if ok else f"postcondition {call.postcondition}: {why}"
        if ok:
            break
        first = first or reason
    if not ok and first and first != reason:
        reason = f"{reason} (first try: {first})"
    return CallResult(call.label, ok, reason, t_used, attempt)


def call_line(i: int, n: int, res: CallResult) -> str:
    """The line printed when the ``i``-th of ``n`` calls ends."""
    return (f"[{i:>3}/{n}] {res.label:<52} {'ok' if res.ok else 'FAILED'}"
            f"{' (retried)' if res.tries > 1 and res.ok else ''} {res.sim_time:5.2f} s"
            f"{'  ' + res.reason if not res.ok else ''}")


def run_calls(ctx: Context, calls, *, out: Callable[[str], None] = print, time_scale: float = 1.0,
              first: int = 1, total: int | None = None) -> tuple[list[CallResult], str | None]:
    """Run ``calls`` in order with :func:`run_call`, printing each one's line (numbered from ``first``
    of ``total``, by default of these calls); the first that fails stops them, its label and reason
    returned as the failure (None when all succeed)."""
    results: list[CallResult] = []
    n = len(calls) if total is None else total
    for i, call in enumerate(calls, first):
        res = run_call(ctx, call, time_scale)
        results.append(res)
        out(call_line(i, n, res))
        if not res.ok:
            return results, f"{call.label}: {res.reason}"
    return results, None


def perform(doc: dict, robot, scene, rules, thresholds: dict, *, out: Callable[[str], None] = print,
            time_scale: float = 1.0) -> tuple[list[CallResult], str | None]:
    """Run the plan's primitive calls with ``robot`` (arm, perception, joined pairs) only."""
    steps = one_arm_order(check_plan(doc, scene, rules))
    calls = expand(steps, rules)
    ctx = context(doc, robot, scene, thresholds)
    return run_calls(ctx, calls, out=out, time_scale=time_scale)


def execute(doc: dict, world, rules, *, out: Callable[[str], None] | None = None,
            recording=None) -> ExecutionReport:
    """Perform ``doc`` in ``world`` and judge the result against the demonstration's end state."""
    return judged(perform, doc, world, rules, out=out, recording=recording)


def judged(performer, doc: dict, world, rules, *, out: Callable[[str], None] | None = None,
           recording=None) -> ExecutionReport:
    """``performer`` (:func:`perform`, or one of its signature) performs ``doc`` with the world's robot
    only; the world's end state is then judged against the demonstration's (``recording``'s, else the
    plan's)."""
    def say(line):
        if out is None:
            print(line, flush=True)
        else:
            out(line)
    t0 = time.perf_counter()
    sim0 = world.arm.sim_time
    calls, failure = performer(doc, world.robot(), world.layout, rules, world.thr, out=say)
    return judge(doc, world, calls, failure, sim_time=world.arm.sim_time - sim0,
                 wall_time=time.perf_counter() - t0, recording=recording)


def judge(doc: dict, world, calls, failure: str | None, *, sim_time: float, wall_time: float,
          recording=None) -> ExecutionReport:
    """The report of a performance of ``doc`` that made ``calls`` and ended with ``failure`` (None: none):
    the world's end state judged against the demonstration's (``recording``'s, else the plan's), as
    :func:`judged` judges it (no verdict after a failure)."""
    person = person_end_state(doc, world.layout, recording)
    mine = world.end_state()
    verdict = compare(person, mine) if failure is None else None
    ok = failure is None and verdict.ok
    return ExecutionReport(ok, tuple(calls), failure, verdict, sim_time, wall_time,
                           tuple(sorted(tuple(sorted(p)) for p in mine.joined)))
