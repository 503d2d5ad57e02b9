"""The robot follows a live demonstration: each plan step performed once the person has finished it.

While a person demonstrates, recognition makes plan steps final one after the
other. :class:`RobotFollower` is given each batch of newly final steps
(:meth:`RobotFollower.offer`, from the recogniser's thread; it returns at
once) and the simulated UR5, in its own thread with its own PyBullet world
(:class:`~vrdemo.sim.robot.world.RobotWorld`, created, used and closed in that
thread), performs every step that is safe to perform; when the demonstration
ends, :meth:`RobotFollower.finish` performs what is left and judges the end
state exactly as ``vrdemo execute`` does (:func:`~vrdemo.sim.robot.executor.judge`:
``person_end_state`` and ``compare``).

The performing code is the executor's: the plan's robot steps
(``check_plan``), their primitive calls (``step_calls``), the robot's
knowledge (``context``: the scene's parts as specified, perception and
gripper only, never the simulator's true poses) and ``run_calls`` /
``run_call`` (time limit, postcondition, one retry).

Which step, and when (:func:`next_step`)
    ``vrdemo execute`` performs the final plan's robot steps in
    ``one_arm_order(check_plan(final))``. The follower performs exactly that
    order, step by step, as soon as the steps known so far decide it: the
    next pick of ``one_arm_order``'s rule (a ready step that goes on with the
    part the arm took last, else the first ready step in the plan's order)
    is the same whatever steps are still to come. Steps still to come start
    at or after the *settled time* (``settled_until`` of :meth:`offer`: the
    demonstration time before which every step that starts is already final;
    without it, the earliest of the hands' last final step ends, which is
    safe but slow when a hand is idle for long), so a pick is decided when

    * the step is final, its dependencies are all final, and it starts
      before the settled time (no step to come comes before it in the plan's
      order);
    * what the step is for the robot is decided: a carry (``move``/``place``)
      is left out when the step after it on its part brings it to its mate
      (``carries_into_joins``), so that next step must be known and start
      before the settled time; an ``align`` takes its pair's next join, which
      must be known likewise; no undecided step is ready beside it;
    * when the arm goes on with a part (it took it) and the step does not, no
      hand is free, that is, each hand's last step before the settled time is
      not performed yet (a step to come of a free hand could go on with the
      part and would come first).

    Steps become final in each hand's time order (the plan's dependencies
    chain each hand's steps), and step ids stay the same from one offer to the
    next: the follower relies on both. :meth:`finish` checks the order
    performed against ``one_arm_order(check_plan(final_plan))`` and says so
    (:attr:`FollowReport.same_order`); what is left is performed in that order.

Where the parts end (``Context.targets``)
    ``vrdemo execute`` gives the robot every part's end pose from the whole
    plan (``plan_targets``: the last put-down of its assembly, through the
    joins); the grasp is chosen for it, the part carried and set down at it
    (:data:`TARGET_PRIMITIVES`), and a later carry with no take before it
    only checks the part is there. So a step that reads its part's end pose
    waits until the plan known so far settles it: a put-down of the part's
    sub-assembly that the one arm performs (a ``place`` that is no carry left
    out) is final and decided, and no put-down of it is undecided. The end
    poses are then :func:`live_targets`' (those put-downs only), which are the
    final plan's when an assembly's last put-down is one the arm performs
    (every shipped example; a later one the follower notes at the end). In the
    shipped recordings the person builds the truss in the air and puts it down
    at the end: the robot then follows the order live but waits for that
    put-down before its first step; a person who puts the base part down
    where the assembly ends first is followed step by step.

Events (``publish``): ``{"event": "robot", "session", "wall", "step", "status",
"delay_s", "detail"}`` with status ``started``, ``done`` or ``failed`` (``detail``:
the call lines), and one ``{"event": "robot", "status": "finished", "step": None,
"ok", "detail": report text}`` at the end. After each step a PNG of the robot's
table goes to ``snapshot(session, png_bytes)`` (``Hub.put_image``), if given.
"""
from __future__ import annotations

import copy
import io
import math
import threading
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..reasoner.taskgraph.robot_steps import (PlanError, Step, carries_into_joins, holding_after, one_arm_pick,
                                              order, plan_joins, plan_steps, step_calls, without)

__all__ = ["FollowOptions", "FollowReport", "StepRow", "RobotFollower", "next_step", "settled_time",
           "live_targets"]

CARRIES = ("move", "place")


@dataclass(frozen=True)
class FollowOptions:
    """How the robot follows.

    ``scene``: a packaged scene's name (None: the packaged scene with the plan's
    parts, ``scene_for_plan``); ``robot_seed``: the robot's table, as
    ``vrdemo execute --seed`` (parts moved up to 3 cm and 15 degrees; 0: the
    person's layout); ``time_scale``: the primitives' time limits scaled (as
    ``run_call``'s); ``snapshot_size``: the snapshot PNG's width and height.
    """
    scene: str | None = None
    robot_seed: int = 1
    time_scale: float = 1.0
    snapshot_size: tuple = (320, 240)


@dataclass(frozen=True)
class StepRow:
    """One robot step: when the person ended it (``ended_wall``, as offered), when the robot started and
    finished it (``time.time()``), whether it succeeded (None: not performed), its call lines."""
    id: str
    activity: str
    ended_wall: float | None
    started_wall: float | None
    done_wall: float | None
    ok: bool | None
    offered_wall: float | None = None
    at_finish: bool = False          # performed by finish() (not while the person demonstrated)
    detail: str = ""

    @property
    def delay_s(self) -> float | None:
        """Seconds from the end of the demonstrated step to the robot's start of it."""
        if self.started_wall is None or self.ended_wall is None:
            return None
        return self.started_wall - self.ended_wall


@dataclass(frozen=True)
class FollowReport:
    """The outcome: ``ok`` (performed and judged a match), the first failure, the verdict, one row per
    robot step (in the order performed, then those not performed), the executor's report
    (:class:`~vrdemo.sim.robot.executor.ExecutionReport`), whether the order performed is
    ``vrdemo execute``'s (``same_order``) and notes."""
    ok: bool
    failure: str | None
    verdict: object
    rows: tuple
    execution: object = None
    same_order: bool | None = None
    notes: tuple = ()

    @property
    def delays(self) -> list[float]:
        return [r.delay_s for r in self.rows if r.delay_s is not None]

    @property
    def text(self) -> str:
        return self.to_text()

    def to_text(self) -> str:
        lines = [("success" if self.ok else "failure") + f": the robot followed {len(self.rows)} steps"]
        d = sorted(self.delays)
        live = [r for r in self.rows if r.started_wall is not None and not r.at_finish]
        if d:
            lines[0] += (f", {len(live)} of them while the person demonstrated; delay from the end of a "
                         f"step to the robot's start: median {d[len(d) // 2]:.2f} s, max {d[-1]:.2f} s")
        if self.failure:
            lines.append(f"failed: {self.failure}")
        if self.same_order is False:
            lines.append("the order performed is not vrdemo execute's")
        lines += list(self.notes)
        for r in self.rows:
            state = "not performed" if r.ok is None else ("ok" if r.ok else "FAILED")
            delay = f"{r.delay_s:6.2f} s" if r.delay_s is not None else "      -"
            lines.append(f"  {r.id:<5} {r.activity:<24} delay {delay}  {state}{' (at the end)' if r.at_finish else ''}")
        if self.execution is not None:
            lines.append(self.execution.to_text())
        return "\n".join(lines)


# --------------------------------------------------------------- which step next (pure)
def _closed(doc: dict, final: set) -> list[dict]:
    """The final steps whose dependencies are all final (and theirs), in the plan's order."""
    keep = {s["id"] for s in doc["steps"] if s["id"] in final}
    by_id = {s["id"]: s for s in doc["steps"]}
    changed = True
    while changed:
        changed = False
        for i in list(keep):
            if any(d not in keep for d in by_id[i].get("depends_on", ())):
                keep.discard(i)
                changed = True
    return [s for s in doc["steps"] if s["id"] in keep]


def _hands(doc: dict) -> list[str]:
    hands = list(doc.get("hands") or [])
    for s in doc["steps"]:
        hands += [h for h in s.get("hands") or () if h not in hands]
    return hands


def settled_time(doc: dict, final, settled_until: float | None = None) -> float:
    """The demonstration time before which every step that starts is final (and its dependencies).

    ``settled_until`` is the recogniser's word for it; without one, the
    earliest of the hands' last final step ends (a hand with no final step
    yet: minus infinity). Lowered to the start of any step the plan has that is
    not final, or whose dependencies are not.
    """
    closed = _closed(doc, set(final))
    ids = {s["id"] for s in closed}
    if settled_until is None:
        ends = []
        for h in _hands(doc):
            t = [s["t_end"] for s in closed if h in (s.get("hands") or ()) and s.get("t_end") is not None]
            ends.append(max(t) if t else -math.inf)
        sigma = min(ends) if ends else -math.inf
    else:
        sigma = float(settled_until)
    for s in doc["steps"]:
        if s["id"] not in ids:
            sigma = min(sigma, s["t_start"] if s.get("t_start") is not None else -math.inf)
    return sigma


#: The primitives that read a part's end pose (``Context.targets``): the grasp is chosen for it, the part
#: turned over for it, carried and set down at it.
TARGET_PRIMITIVES = frozenset({"approach", "lift", "move_to", "place"})


def _members(doc: dict) -> Callable[[str], set]:
    """part -> the parts of its sub-assembly by the plan's joins (those with a goal pose, as ``plan_targets``)."""
    root: dict = {}

    def find(a):
        while root.get(a, a) != a:
            a = root[a]
        return a
    for j in plan_joins(doc):
        g = j["goal"]
        if g.get("pose") is not None:
            root[find(g["moved"])] = find(g["reference"])
    parts = set(doc.get("objects", {})) | set(root) | set(root.values())
    return lambda p: {q for q in parts | {p} if find(q) == find(p)}


class _Known:
    """The plan known so far, as :func:`next_step` reads it: the final steps whose dependencies are final
    (``closed``, and as a plan ``sub``), the settled time, their robot steps (``plan_steps``), the steps
    not decided yet and the carries left out (``into``, ``carries_into_joins``)."""

    def __init__(self, doc: dict, final, settled_until: float | None):
        self.closed = _closed(doc, set(final))
        ids = {s["id"] for s in self.closed}
        self.sub = dict(doc, steps=self.closed, snaps=[sn for sn in doc.get("snaps", ()) if sn.get("step") in ids])
        self.sigma = settled_time(doc, final, settled_until)
        self.start = {s["id"]: s.get("t_start") for s in self.closed}
        self.steps = steps = plan_steps(self.sub) if self.closed else []
        self.undecided = undecided = set()
        for k, s in enumerate(steps):
            if s.kind == "align":
                j = next((t for t in steps[k + 1:] if t.kind == "join" and s.connectors is not None
                          and (t.part, t.mate, t.connectors) == (s.part, s.mate, s.connectors)), None)
                if j is None or not self.early(j.id):
                    undecided.add(s.id)
        for k, s in enumerate(steps):
            if s.kind in CARRIES and s.part is not None:
                nxt = next((t for t in steps[k + 1:] if s.part in (t.part, t.mate) and t.kind not in CARRIES), None)
                if nxt is None or not self.early(nxt.id) or nxt.id in undecided:
                    undecided.add(s.id)
        self.into = carries_into_joins(steps)

    def early(self, i) -> bool:
        """Whether step ``i`` starts before the settled time (no step to come comes before it)."""
        t = self.start.get(i)
        return t is not None and t < self.sigma


def next_step(doc: dict, final, done, current: str | None, settled_until: float | None = None, *, rules=None):
    """The robot step to perform next, when the steps known so far decide it; else None.

    ``doc``: the plan JSON of the steps known so far; ``final``: the ids final;
    ``done``: the ids of the robot steps performed (in the order performed);
    ``current``: the part the arm goes on with (``holding_after`` of the steps
    performed). Returns ``(step, why)``: the :class:`Step` (as
    ``check_plan`` of the final plan will have it) and "", or None and why
    the robot waits. The module's docstring gives the rule; with ``rules``, a step whose primitives read
    its part's end pose (:data:`TARGET_PRIMITIVES`) waits, besides, until that pose is settled: a put-down
    of the part's sub-assembly that the one arm performs is final, decided and before the settled time.
    """
    k = _Known(doc, final, settled_until)
    if not k.closed:
        return None, "no final step whose dependencies are final"
    closed, sigma, steps, undecided, early = k.closed, k.sigma, k.steps, k.undecided, k.early
    hands_of = {s["id"]: tuple(s.get("hands") or ()) for s in closed}
    into = k.into
    dropped = {i for i in into if i not in undecided}
    maybe = {s.id for s in steps if s.kind in CARRIES and s.id in undecided}
    done = list(done)
    done_set = set(done)
    picks = []
    for leave_out in (dropped, dropped | maybe):
        variant = without(steps, leave_out)
        ready = [s for s in order(variant) if s.id not in done_set and all(d in done_set for d in s.depends_on)]
        if not ready:
            return None, "no final step is ready"
        if any(s.id in undecided for s in ready):
            return None, "a ready step is not decided yet (the steps after it are not final)"
        picks.append(one_arm_pick(ready, current))
    p = picks[0]
    if any(q != p for q in picks[1:]):
        return None, "the next step depends on steps not final yet"
    if not early(p.id):
        return None, f"step {p.id} starts after the settled time {sigma:.2f} s: a step to come may come first"
    if rules is not None and p.part is not None and any(c.primitive in TARGET_PRIMITIVES for c in step_calls(p, rules)):
        members = _members(k.sub)(p.part)
        mine = [s for s in steps if s.kind in CARRIES and s.part in members]
        if any(s.id in undecided and s.kind == "place" for s in mine):
            return None, f"step {p.id} needs the end pose of {p.part}: a put-down of its assembly is not decided yet"
        if not any(s.kind == "place" and s.goal is not None and s.id not in into and early(s.id) for s in mine):
            return None, f"step {p.id} needs the end pose of {p.part}: no put-down of its assembly is final yet"
    if current and current not in (p.part, p.mate):
        # a step still to come of a free hand could go on with the part the arm took last
        def performed(i):
            if i in done_set:
                return True
            return i in dropped and into.get(i) in done_set
        for h in _hands(doc):
            mine = [s["id"] for s in closed if h in hands_of[s["id"]] and early(s["id"])]
            if not mine or performed(mine[-1]):
                return None, f"the arm goes on with {current}; a step to come of the {h} hand may too"
    return p, ""


# --------------------------------------------------------------- where parts go, while the plan grows
def live_targets(doc: dict, layout, final=None, settled_until: float | None = None) -> dict:
    """The parts' end poses as far as the plan known so far says them (``final``: the ids final, by
    default all): ``plan_targets`` of the put-downs the one arm performs only (no ``move`` goals: the
    person still holds the part; no carries the one arm leaves out, ``carries_into_joins``, the person
    lets go of those in mid-air at a join; none not decided yet). Of the final plan these are
    ``plan_targets``' when its last put-down of each assembly is one the arm performs (as in every
    shipped example)."""
    from ..sim.robot.executor import plan_targets
    if final is None:
        final, settled_until = [s["id"] for s in doc["steps"]], math.inf
    k = _Known(doc, final, settled_until)
    keep = {s.id for s in k.steps if s.id not in k.into and s.id not in k.undecided and s.kind != "move"}
    return plan_targets(dict(k.sub, steps=[s for s in k.closed if s["id"] in keep]), layout)


def _same_pose(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return bool(np.allclose(a[0], b[0], atol=1e-9) and np.allclose(a[1], b[1], atol=1e-9))


# --------------------------------------------------------------- the robot's thread
class RobotFollower:
    """The simulated UR5 performing a plan's steps while the demonstration goes on.

    Parameters
    ----------
    rules : Rules
        The rules (plan library) the plan was made with.
    options : FollowOptions
        Scene, the robot's table (seed) and the time limits' scale.
    publish : callable, optional
        Receives each event (a dict; see the module's docstring), from the robot's thread.
    session : str
        The session's name, in every event.
    snapshot : callable, optional
        ``snapshot(session, png_bytes)`` after each step (``Hub.put_image``).
    out : callable, optional
        Receives each primitive call's line as it ends (default: nowhere).

    >>> f = RobotFollower(None, FollowOptions(scene="truss_small"))   # doctest: +SKIP
    >>> f.offer(plan, ["s0", "s1"], {"s0": t0, "s1": t1}); ...; report = f.finish(final_plan)  # doctest: +SKIP
    """

    def __init__(self, rules, options: FollowOptions | None = None,
                 publish: Callable[[dict], None] | None = None, session: str = "",
                 snapshot: Callable[[str, bytes], None] | None = None,
                 out: Callable[[str], None] | None = None):
        if rules is None:
            from ..reasoner.rules import load_rules
            rules = load_rules()
        self.rules = rules
        self.options = options or FollowOptions()
        self.session = session
        self._publish = publish
        self._snapshot = snapshot
        self._out = out or (lambda line: None)
        self._cv = threading.Condition()
        self._doc: dict | None = None
        self._final: set = set()
        self._ended: dict = {}
        self._offered: dict = {}
        self._settled: float | None = None
        self._version = 0
        self._finish: tuple | None = None      # (final plan, recording)
        self._stop = False
        self._report: FollowReport | None = None
        self._thread = threading.Thread(target=self._main, name=f"robot-follower-{session}", daemon=True)
        self._thread.start()

    # ---------------------------------------------------------- the recogniser's side
    def offer(self, plan_doc: dict, final_ids, ended_wall: dict, settled_until: float | None = None) -> None:
        """New steps became final. ``plan_doc``: the plan JSON (``plan_to_dict``) of the steps known so
        far; ``final_ids``: ids final (those of earlier offers stay final); ``ended_wall[id]``:
        ``time.time()`` when the step became final; ``settled_until``: the demonstration time (the
        plan's ``t_start`` clock) before which every step that starts is final, if the recogniser
        knows it. Returns at once."""
        now = time.time()
        doc = copy.deepcopy(plan_doc)
        with self._cv:
            self._doc = doc
            for i in final_ids:
                if i not in self._final:
                    self._final.add(i)
                    self._offered.setdefault(i, now)
                    self._ended.setdefault(i, float(ended_wall.get(i, now)))
            if settled_until is not None:
                self._settled = float(settled_until)
            self._version += 1
            self._cv.notify_all()

    def finish(self, final_plan_doc: dict, recording=None, timeout_s: float | None = None) -> FollowReport:
        """The demonstration ended: perform what is left of ``final_plan_doc``, wait, judge the end state
        against the demonstration's (``recording``'s, else the plan's) as ``vrdemo execute`` does.

        Steps of the final plan never offered count as ended now. After ``timeout_s`` seconds (None: no
        limit) the report is a failure saying so, and the robot stops after the step it is in."""
        now = time.time()
        with self._cv:
            for s in final_plan_doc.get("steps", ()):
                self._ended.setdefault(s["id"], now)
                self._offered.setdefault(s["id"], now)
            self._finish = (copy.deepcopy(final_plan_doc), recording)
            self._cv.notify_all()
        self._thread.join(timeout_s)
        if self._thread.is_alive():
            with self._cv:
                self._stop = True
                self._cv.notify_all()
            return FollowReport(False, f"the robot did not finish within {timeout_s} s", None, tuple(self._rows_now()))
        assert self._report is not None
        return self._report

    def close(self) -> None:
        """Stop the robot (after the step it is in) without judging; the world is closed."""
        with self._cv:
            self._stop = True
            self._cv.notify_all()
        self._thread.join()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self._thread.is_alive():
            self.close()
        return False

    # ---------------------------------------------------------- the robot's thread
    def _emit(self, event: dict) -> None:
        if self._publish is None:
            return
        try:
            self._publish({"event": "robot", "session": self.session, "wall": time.time(), **event})
        except Exception:           # a subscriber's failure must not stop the robot
            pass

    def _picture(self, world) -> None:
        if self._snapshot is None:
            return
        try:
            from PIL import Image
            w, h = self.options.snapshot_size
            buf = io.BytesIO()
            Image.fromarray(world.image(int(w), int(h))).save(buf, format="PNG")
            self._snapshot(self.session, buf.getvalue())
        except Exception:
            pass

    def _rows_now(self) -> list:
        return list(getattr(self, "_rows", []))

    def _main(self) -> None:
        world = None
        try:
            world = self._run()
        except BaseException as e:       # noqa: BLE001 - the report says what went wrong
            self._report = FollowReport(False, f"robot thread: {type(e).__name__}: {e}", None,
                                        tuple(self._rows_now()))
            self._emit({"step": None, "status": "finished", "ok": False, "detail": self._report.failure})
        finally:
            if world is not None:
                world.close()

    def _scene_name(self, doc) -> str:
        from ..sim.robot.commands import scene_for_plan
        name = self.options.scene or scene_for_plan(doc)
        if name is None:
            raise PlanError("no packaged scene has the plan's parts; give FollowOptions(scene=...)")
        return name

    def _run(self):
        from ..sim.robot.executor import check_plan, context, judge, one_arm_order, plan_targets, run_calls
        from ..sim.robot.world import RobotWorld
        from ..sim.scene import load_scene

        with self._cv:
            while self._doc is None and self._finish is None and not self._stop:
                self._cv.wait()
            if self._stop:
                return None
            first = self._doc if self._doc is not None else self._finish[0]
        layout = load_scene(self._scene_name(first))
        world = RobotWorld(layout, seed=self.options.robot_seed)
        robot = world.robot()
        t_wall0, sim0 = time.perf_counter(), world.arm.sim_time
        ctx = None
        done: list[str] = []
        performed: dict[str, Step] = {}
        current = None
        calls_all: list = []
        failure: str | None = None
        self._rows: list[StepRow] = []
        notes: list[str] = []
        rules = self.rules
        used_targets: dict = {}             # step id -> the end poses of its parts it was performed with

        def perform(step: Step, doc: dict, at_finish: bool, final=None, settled=None) -> bool:
            nonlocal ctx, current, failure
            if ctx is None:
                ctx = context(doc, robot, layout, world.thr)
            ctx.targets = plan_targets(doc, layout) if at_finish else live_targets(doc, layout, final, settled)
            used_targets[step.id] = {p: ctx.targets.get(p) for p in (step.part, step.mate) if p}
            with self._cv:
                ended, offered = self._ended.get(step.id), self._offered.get(step.id)
            started = time.time()
            delay = None if ended is None else started - ended
            self._emit({"step": step.id, "status": "started", "delay_s": delay, "detail": ""})
            lines: list[str] = []

            def say(line):
                lines.append(line)
                self._out(line)
            calls = step_calls(step, rules)
            results, why = run_calls(ctx, calls, out=say, time_scale=self.options.time_scale,
                                     first=len(calls_all) + 1, total=len(calls_all) + len(calls))
            calls_all.extend(results)
            ok = why is None
            self._rows.append(StepRow(step.id, step.activity, ended, started, time.time(), ok, offered, at_finish,
                                      "\n".join(lines)))
            done.append(step.id)
            performed[step.id] = step
            current = holding_after(step, current)
            if not ok:
                failure = why
                self._emit({"step": step.id, "status": "failed", "delay_s": delay,
                            "detail": "\n".join(lines + [f"failed: {why}"])})
            else:
                self._emit({"step": step.id, "status": "done", "delay_s": delay, "detail": "\n".join(lines)})
            self._picture(world)
            return ok

        seen = -1
        while True:                                     # while the person demonstrates
            with self._cv:
                while (self._version == seen and self._finish is None and not self._stop):
                    self._cv.wait()
                if self._stop:
                    return world
                if self._finish is not None:
                    break
                seen = self._version
                doc, final, settled = self._doc, set(self._final), self._settled
            if failure is not None:
                continue
            while failure is None:
                step, _why = next_step(doc, final, done, current, settled, rules=rules)
                if step is None:
                    break
                sub = dict(doc, steps=_closed(doc, final))
                sub["snaps"] = [sn for sn in doc.get("snaps", ()) if sn.get("step") in {s["id"] for s in sub["steps"]}]
                try:
                    check_plan(sub, layout, rules)
                except PlanError:
                    break                                # refused as it stands: the final plan decides
                perform(step, doc, False, final, settled)
                with self._cv:
                    if self._stop:
                        return world
                    if self._version != seen or self._finish is not None:
                        break                            # newer steps: look again with them
        final_doc, recording = self._finish
        same = None
        try:
            order_final = one_arm_order(check_plan(final_doc, layout, rules))
        except PlanError as e:
            failure = failure or str(e)
            order_final = []
        if order_final:
            expect = [s.id for s in order_final]
            same = expect[:len(done)] == done
            if not same:
                notes.append(f"performed {done}; vrdemo execute's order begins {expect[:len(done)]}")
            changed = [s.id for s in order_final if s.id in performed and performed[s.id] != s]
            if changed:
                notes.append("steps performed before the final plan changed them: " + ", ".join(changed))
            final_targets = plan_targets(final_doc, layout)
            moved = [i for i in done if any(not _same_pose(t, final_targets.get(p))
                                            for p, t in used_targets.get(i, {}).items())]
            if moved:
                notes.append("steps performed with end poses the final plan changed: " + ", ".join(moved))
        if failure is None:
            for step in order_final:
                if step.id in performed:
                    continue
                with self._cv:
                    if self._stop:
                        return world
                if not perform(step, final_doc, True):
                    break
        performed_ids = set(done)
        for step in order_final:
            if step.id not in performed_ids:
                with self._cv:
                    ended, offered = self._ended.get(step.id), self._offered.get(step.id)
                self._rows.append(StepRow(step.id, step.activity, ended, None, None, None, offered))
        execution = judge(final_doc, world, calls_all, failure, sim_time=world.arm.sim_time - sim0,
                          wall_time=time.perf_counter() - t_wall0, recording=recording)
        self._report = FollowReport(execution.ok, execution.failure, execution.verdict, tuple(self._rows),
                                    execution, same, tuple(notes))
        self._emit({"step": None, "status": "finished", "ok": execution.ok, "detail": self._report.to_text()})
        return world
