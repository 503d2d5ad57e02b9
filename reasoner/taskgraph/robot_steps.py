"""A plan as the robot takes it: its steps, their primitive calls, the order one arm follows (pure).

A plan (the JSON document of :mod:`.plan_json`) becomes a list of
:class:`Step` (:func:`steps_from_plan`): what the person did, in the parts'
own frames, with the steps each depends on. The rules' plan library
(``rules/plans.yaml``) says which primitives achieve each activity, the
postcondition checked after each and its time limit: :func:`expand` walks
the steps in an order their dependencies allow and returns the primitive
calls, in order. :func:`one_arm_order` is the order one arm follows. The
simulated robot (``sim.robot``) runs the calls; the behaviour tree of a plan
(:mod:`.plan_tree`) is made of the same steps and calls.

>>> from vrdemo.reasoner.rules import load_rules
>>> steps = [Step("s2", "PutSomethingSomewhere", part="rod", depends_on=("s1",)),
...          Step("s1", "Take", part="rod")]
>>> [(c.step.id, c.primitive) for c in expand(steps, load_rules())][:3]
[('s1', 'find'), ('s1', 'approach'), ('s1', 'grasp')]
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Sequence

from ..errors import VrdemoError

__all__ = ["Step", "Call", "PlanError", "order", "step_calls", "expand", "plan_steps", "steps_from_plan",
           "carries_into_joins", "without", "plan_pose", "plan_joins", "one_arm_order", "one_arm_pick",
           "holding_after"]


class PlanError(VrdemoError, ValueError):
    """A plan the robot cannot follow: the message names the step."""


@dataclass(frozen=True)
class Step:
    """One step of a plan, as the robot needs it.

    ``part`` is the part the step acts on (taken, carried, or brought to its
    mate); ``mate`` and ``connectors`` (the held part's connector, the mate's)
    are a join's; ``goal`` is a pose ``(position, quaternion xyzw)``: for a
    join, the held part in its mate's frame at the snap; for a put-down, the
    part on the table, in the world; for a take, the grasp (the hand in the
    part's frame), which a robot may use or not. ``kind`` is the plan JSON's
    goal type (``reach``, ``take``, ``move``, ``place``, ``align``, ``join``,
    ``release``; see :mod:`.plan_json`).
    """
    id: str
    activity: str
    part: str | None = None
    mate: str | None = None
    connectors: tuple[str, str] | None = None
    goal: tuple[tuple[float, float, float], tuple[float, float, float, float]] | None = None
    depends_on: tuple[str, ...] = ()
    kind: str | None = None


@dataclass(frozen=True)
class Call:
    """One primitive to run: which, for which step, what is checked after it, and its time limit (s)."""
    step: Step
    primitive: str
    postcondition: str
    time_limit: float

    @property
    def label(self) -> str:
        what = self.step.part or ""
        if self.step.mate:
            what += f" -> {self.step.mate}"
        return f"{self.step.id} {self.step.activity}: {self.primitive}({what})"


def order(steps: Sequence[Step]) -> list[Step]:
    """The steps in an order their dependencies allow, otherwise in the order given.

    Raises :class:`PlanError` for a dependency on a step that does not exist,
    or a cycle.

    >>> [s.id for s in order([Step("b", "Take", depends_on=("a",)), Step("a", "Take")])]
    ['a', 'b']
    """
    by_id = {}
    for s in steps:
        if s.id in by_id:
            raise PlanError(f"plan: step {s.id} appears twice")
        by_id[s.id] = s
    for s in steps:
        for d in s.depends_on:
            if d not in by_id:
                raise PlanError(f"plan: step {s.id} depends on {d}, which is not in the plan")
    done: set[str] = set()
    out: list[Step] = []
    pending = list(steps)
    while pending:
        ready = next((s for s in pending if all(d in done for d in s.depends_on)), None)
        if ready is None:
            raise PlanError(f"plan: steps {', '.join(s.id for s in pending)} depend on each other in a cycle")
        pending.remove(ready)
        done.add(ready.id)
        out.append(ready)
    return out


def step_calls(step: Step, rules) -> list[Call]:
    """The primitive calls of one step (none for an idle one), from the rules' plan library.

    A step whose activity has no plan, or that names no part, is a
    :class:`PlanError` naming the step.
    """
    if step.activity in rules.with_role("idle"):
        return []
    try:
        plan = rules.plan_for(step.activity)
    except VrdemoError as e:
        raise PlanError(f"plan: step {step.id} ({step.activity}): {e}") from None
    if step.part is None:
        raise PlanError(f"plan: step {step.id} ({step.activity}) names no part to act on")
    return [Call(step, primitive, post, rules.primitives[primitive].time_limit) for primitive, post in plan.steps]


def expand(steps: Sequence[Step], rules) -> list[Call]:
    """The primitive calls that perform ``steps``, from the rules' plan library.

    Idle steps need nothing. A step whose activity has no plan is a
    :class:`PlanError` naming the step, before anything runs.
    """
    return [c for step in order(steps) for c in step_calls(step, rules)]


# --------------------------------------------------------------- the plan JSON's steps
def plan_pose(d):
    """A plan JSON pose ``{"position", "quaternion"}`` as ``(position, quaternion)`` tuples (None for none)."""
    if not d:
        return None
    return (tuple(float(x) for x in d["position"]), tuple(float(x) for x in d["quaternion"]))


def plan_joins(doc) -> list[dict]:
    """The plan JSON's join steps, in its order."""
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


def plan_steps(doc: dict) -> list[Step]:
    """Every step of the plan JSON as a :class:`Step` (part, mate, connectors, goal, kind), with its
    dependencies as the plan gives them (:func:`steps_from_plan` leaves some out).

    An ``align`` step takes its pair's join (the next join of the two parts'
    sub-assemblies): its moved part, reference, connectors and goal. A ``release``
    acts on what its hand held last.
    """
    joins = plan_joins(doc)
    groups = {sn["step"]: [set(a) for a in sn.get("assemblies", [])] for sn in doc.get("snaps", []) if sn.get("step")}
    last_of_hand: dict = {}
    out = []
    for s in doc["steps"]:
        g = s.get("goal") or {}
        kind = g.get("type")
        part = mate = conns = goal = None
        if kind in ("reach", "take", "move", "place"):
            part, goal = g.get("object"), plan_pose(g.get("pose"))
        elif kind == "join":
            part, mate, conns, goal = g["moved"], g["reference"], tuple(g["connectors"]), plan_pose(g.get("pose"))
        elif kind == "align":
            pair = list(g.get("objects", []))
            j = next((j for j in joins if j["index"] > s["index"] and _joins_pair(j, pair, groups)), None)
            if j is not None:
                jg = j["goal"]
                part, mate, conns, goal = jg["moved"], jg["reference"], tuple(jg["connectors"]), plan_pose(jg.get("pose"))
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
    return out


def steps_from_plan(doc: dict) -> list[Step]:
    """The plan JSON's steps the robot performs (:func:`plan_steps`), without the carries the one arm
    does in a later step (:func:`carries_into_joins`); a step that depended on one of those depends on
    what it depended on."""
    steps = plan_steps(doc)
    return without(steps, carries_into_joins(steps))


def carries_into_joins(steps: Sequence[Step]) -> dict[str, str]:
    """The carries of a part that its next step brings to its mate (an align or join that moves it):
    each one's id -> that next step's id.

    A person carries a part towards the part it joins before the two-hand
    activity starts; the one arm does that carry in its own way (the align's
    pre-insert pose), so the person's carry poses are no goals for it.
    """
    into: dict[str, str] = {}
    for k, s in enumerate(steps):
        if s.kind not in ("move", "place") or s.part is None:
            continue
        nxt = next((t for t in steps[k + 1:] if s.part in (t.part, t.mate) and t.kind not in ("move", "place")),
                   None)
        if nxt is not None and nxt.kind in ("align", "join") and nxt.part == s.part:
            into[s.id] = nxt.id
    return into


def without(steps: Sequence[Step], leave_out) -> list[Step]:
    """``steps`` without those whose ids are in ``leave_out``; the steps that depended on one left out
    depend on what it depended on (through any chain of them)."""
    drop = {s.id: s.depends_on for s in steps if s.id in leave_out}

    def resolve(deps):
        out: list[str] = []
        for d in deps:
            for e in (resolve(drop[d]) if d in drop else (d,)):
                if e not in out:
                    out.append(e)
        return tuple(out)
    return [dataclasses.replace(s, depends_on=resolve(s.depends_on)) for s in steps if s.id not in drop]


# --------------------------------------------------------------- one arm
def one_arm_pick(ready: Sequence[Step], current: str | None) -> Step:
    """Of the ``ready`` steps (in the plan's order), the one the arm does next: the first that goes on
    with ``current``, the part the arm took last; otherwise the first.

    >>> one_arm_pick([Step("a", "Take", part="x"), Step("b", "Release", part="y")], "y").id
    'b'
    """
    return next((s for s in ready if current and current in (s.part, s.mate)), ready[0])


def holding_after(step: Step, current: str | None) -> str | None:
    """The part the arm goes on with after ``step``: a take's part; none after a carry, a put-down,
    a release or a join; otherwise still ``current``."""
    if step.kind == "take":
        return step.part
    if step.kind in ("move", "place", "release", "join"):
        return None
    return current


def one_arm_order(steps: list[Step]) -> list[Step]:
    """An order the dependencies allow that one arm can follow.

    Of the steps that are ready, one that goes on with the part the arm
    took last comes first (the one arm finishes with a part before it takes
    another); otherwise the plan's own order (:func:`one_arm_pick`).

    >>> [s.id for s in one_arm_order([Step("a", "Take", part="x", kind="take"), Step("b", "Take", part="y", kind="take"),
    ...                               Step("c", "Release", part="x", kind="release", depends_on=("a",))])]
    ['a', 'c', 'b']
    """
    steps = order(steps)
    done, out, pending, current = set(), [], list(steps), None
    while pending:
        ready = [s for s in pending if all(d in done for d in s.depends_on)]
        pick = one_arm_pick(ready, current)
        current = holding_after(pick, current)
        pending.remove(pick)
        done.add(pick.id)
        out.append(pick)
    return out
