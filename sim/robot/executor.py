"""The robot performs a plan: steps in an order the dependencies allow, each primitive checked.

:func:`execute` takes a plan (the JSON document of
``reasoner.taskgraph.plan_json``), a :class:`~.world.RobotWorld` and the
rules. It gives the performing part (:func:`perform`) only the world's
:class:`~.world.Robot` (arm, perception, the joined pairs); the world's
true poses are read once, at the end, by the judge
(:meth:`RobotWorld.end_state`, :func:`.check.compare`).

Each primitive call runs within its time limit (simulated seconds), its
postcondition is checked, a failed one is retried once; every call is
printed as it ends (one line, flushed); the first call that fails twice
stops the run with its reason.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..poses import compose, inverse, quat_matrix
from .check import EndState, Verdict, compare
from .planner import PlanError, Step, expand, order
from .postconditions import POSTCONDITIONS, missing_names
from .primitives import PRIMITIVES, Context

__all__ = ["ExecutionReport", "CallResult", "execute", "perform", "steps_from_plan", "one_arm_order",
           "plan_targets", "person_end_state", "check_plan", "PLACE_DROP"]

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


def _pose(d):
    if not d:
        return None
    return (tuple(float(x) for x in d["position"]), tuple(float(x) for x in d["quaternion"]))


def _joins(doc) -> list[dict]:
    return [s for s in doc["steps"] if (s.get("goal") or {}).get("type") == "join"]


def _joins_pair(join: dict, pair: list, groups: dict) -> bool:
    """Whether ``join`` joins the sub-assemblies of the two parts ``pair`` (by membership, as the
    plan's snaps name them; without them, the join's own two parts)."""
    if len(pair) != 2:
        return False
    g = join["goal"]
    sides = groups.get(join["id"]) or [{g["moved"]}, {g["reference"]}]
    if len(sides) != 2:
        return False
    a, b = pair
    return (a in sides[0] and b in sides[1]) or (b in sides[0] and a in sides[1])


def steps_from_plan(doc: dict) -> list[Step]:
    """The plan JSON's steps as :class:`planner.Step` (part, mate, connectors, goal, kind).

    An ``align`` step takes its pair's join (the next join of the two parts'
    sub-assemblies): its moved part, reference, connectors and goal. A ``release``
    acts on what its hand held last.
    """
    joins = _joins(doc)
    groups = {sn["step"]: [set(a) for a in sn.get("assemblies", [])] for sn in doc.get("snaps", []) if sn.get("step")}
    last_of_hand: dict = {}
    out = []
    for s in doc["steps"]:
        g = s.get("goal") or {}
        kind = g.get("type")
        part = mate = conns = goal = None
        if kind in ("reach", "take", "move", "place"):
            part, goal = g.get("object"), _pose(g.get("pose"))
        elif kind == "join":
            part, mate, conns, goal = g["moved"], g["reference"], tuple(g["connectors"]), _pose(g.get("pose"))
        elif kind == "align":
            pair = list(g.get("objects", []))
            j = next((j for j in joins if j["index"] > s["index"] and _joins_pair(j, pair, groups)), None)
            if j is not None:
                jg = j["goal"]
                part, mate, conns, goal = jg["moved"], jg["reference"], tuple(jg["connectors"]), _pose(jg.get("pose"))
            elif len(g.get("objects", [])) == 2:
                mate, part = g["objects"]
        elif kind == "release" or s["activity"] == "Release":
            part = last_of_hand.get(s.get("hand"), last_of_hand.get(None))
        else:
            part = (s.get("objects") or [None])[0]
        if part is not None:
            last_of_hand[s.get("hand")] = part
            last_of_hand[None] = part
        out.append(Step(s["id"], s["activity"], part=part, mate=mate, connectors=conns, goal=goal,
                        depends_on=tuple(s.get("depends_on", ())), kind=kind))
    return _without_carries_into_joins(out)


def _without_carries_into_joins(steps: list[Step]) -> list[Step]:
    """Drop the carries of a part that its next step brings to its mate (an align or join that moves it).

    A person carries a part towards the part it joins before the two-hand
    activity starts; the one arm does that carry in its own way (the align's
    pre-insert pose), so the person's carry poses are no goals for it. The
    steps that depended on a dropped one depend on what it depended on.
    """
    drop: dict[str, tuple] = {}
    for k, s in enumerate(steps):
        if s.kind not in ("move", "place") or s.part is None:
            continue
        nxt = next((t for t in steps[k + 1:] if s.part in (t.part, t.mate) and t.kind not in ("move", "place")),
                   None)
        if nxt is not None and nxt.kind in ("align", "join") and nxt.part == s.part:
            drop[s.id] = s.depends_on

    def resolve(deps):
        out: list[str] = []
        for d in deps:
            for e in (resolve(drop[d]) if d in drop else (d,)):
                if e not in out:
                    out.append(e)
        return tuple(out)
    return [dataclasses.replace(s, depends_on=resolve(s.depends_on)) for s in steps if s.id not in drop]


def one_arm_order(steps: list[Step]) -> list[Step]:
    """An order the dependencies allow that one arm can follow.

    Of the steps that are ready, one that goes on with the part the arm
    took last comes first (the one arm finishes with a part before it takes
    another); otherwise the plan's own order.
    """
    steps = order(steps)
    done, out, pending, current = set(), [], list(steps), None
    while pending:
        ready = [s for s in pending if all(d in done for d in s.depends_on)]
        pick = next((s for s in ready if current and current in (s.part, s.mate)), ready[0])
        if pick.kind == "take":
            current = pick.part
        elif pick.kind in ("move", "place", "release", "join"):
            current = None
        pending.remove(pick)
        done.add(pick.id)
        out.append(pick)
    return out


def _assembly_frames(doc, root: str) -> dict:
    """Each part joined (by the plan's joins) to ``root``: its pose in ``root``'s frame."""
    edges = {}
    for j in _joins(doc):
        g = j["goal"]
        if g.get("pose") is None:
            continue
        p, q = _pose(g["pose"])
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
            targets[g["object"]] = _rest(scene, g["object"], _pose(g["pose"]))
    for s in doc["steps"]:
        g = s.get("goal") or {}
        if g.get("type") == "place" and g.get("pose"):
            base = _rest(scene, g["object"], _pose(g["pose"]))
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


def perform(doc: dict, robot, scene, rules, thresholds: dict, *, out: Callable[[str], None] = print,
            time_scale: float = 1.0) -> tuple[list[CallResult], str | None]:
    """Run the plan's primitive calls with ``robot`` (arm, perception, joined pairs) only."""
    steps = one_arm_order(check_plan(doc, scene, rules))
    calls = expand(steps, rules)
    ctx = Context(robot, {p.id: p for p in scene.parts}, dict(thresholds), plan_targets(doc, scene))
    results: list[CallResult] = []
    n = len(calls)
    for i, call in enumerate(calls, 1):
        prim, post = PRIMITIVES[call.primitive], POSTCONDITIONS[call.postcondition]
        limit = call.time_limit * time_scale
        reason, t_used, first = "", 0.0, ""
        for attempt in (1, 2):
            t0 = robot.arm.sim_time
            ok, reason = prim(ctx, call.step, limit)
            t_used = robot.arm.sim_time - t0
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
        res = CallResult(call.label, ok, reason, t_used, attempt)
        results.append(res)
        out(f"[{i:>3}/{n}] {call.label:<52} {'ok' if ok else 'FAILED'}"
            f"{' (retried)' if attempt > 1 and ok else ''} {t_used:5.2f} s{'  ' + reason if not ok else ''}")
        if not ok:
            return results, f"{call.label}: {reason}"
    return results, None


def execute(doc: dict, world, rules, *, out: Callable[[str], None] | None = None,
            recording=None) -> ExecutionReport:
    """Perform ``doc`` in ``world`` and judge the result against the demonstration's end state."""
    def say(line):
        if out is None:
            print(line, flush=True)
        else:
            out(line)
    t0 = time.perf_counter()
    sim0 = world.arm.sim_time
    calls, failure = perform(doc, world.robot(), world.layout, rules, world.thr, out=say)
    wall = time.perf_counter() - t0
    person = person_end_state(doc, world.layout, recording)
    mine = world.end_state()
    verdict = compare(person, mine) if failure is None else None
    ok = failure is None and verdict.ok
    return ExecutionReport(ok, tuple(calls), failure, verdict, world.arm.sim_time - sim0, wall,
                           tuple(sorted(tuple(sorted(p)) for p in mine.joined)))
