"""The robot performs a plan as a py_trees behaviour tree: ``vrdemo execute PLAN --behaviour-tree``.

The tree is the plan's (``reasoner.taskgraph.plan_tree``, the one the
BehaviorTree.CPP XML of ``--taskgraph plan.xml`` writes): a
``py_trees.composites.Sequence(memory=True)`` where the plan's dependencies
order steps, a ``py_trees.composites.Parallel`` (policy ``SuccessOnAll``,
synchronised: a branch that has succeeded is not ticked again) where they
leave steps free, one ``Sequence`` a step, named as in the XML, and one
:class:`PrimitiveCall` a primitive call of the step (a step the arm does
within a later one is a ``py_trees.behaviours.Success``, as it is an
``AlwaysSuccess`` in the XML). A primitive call runs
through the executor's own :func:`~.executor.run_call` (its time limit, its
postcondition, one retry), prints the executor's line and returns SUCCESS
or FAILURE. The tree is ticked until it returns SUCCESS or FAILURE, and the
end state is judged as ``vrdemo execute`` judges it
(:func:`~.executor.judged`).

One arm (:class:`Arm`). A parallel's branches are free of each other, but
the robot has one arm: a step takes it when its first call is ticked and
keeps it until its last call ends. A call ticked while another step has the
arm asks for it and returns RUNNING; after each tick the arm goes to one of
the steps that asked, by the executor's rule (``one_arm_pick``: the step
that goes on with the part the arm took last, otherwise the first in the
plan's order). Steps ask when the tree reaches them, that is when every
step they depend on is done, so a series-parallel plan runs its calls in
exactly the executor's order. The behaviours are given only the world's
:class:`~.world.Robot` and what the robot knows (:class:`~.knowledge.Context`),
never the simulator's poses.
"""
from __future__ import annotations

from typing import Callable

import py_trees
from py_trees.common import ParallelPolicy, Status

from ...reasoner.taskgraph.plan_tree import Composite, PlanTree, StepNode, plan_tree
from ...reasoner.taskgraph.robot_steps import holding_after, one_arm_pick
from .executor import CallResult, ExecutionReport, call_line, check_plan, context, judged, run_call
from .planner import Call, Step, order

__all__ = ["Arm", "PrimitiveCall", "Run", "behaviour_tree", "tick_until_done", "perform_tree", "execute_tree"]


class Arm:
    """The one arm the steps of a tree share: which step has it, which asked for it, what it holds."""

    def __init__(self, steps):
        self.rank = {s.id: i for i, s in enumerate(order(steps))}     # the plan's order
        self.owner: str | None = None
        self.current: str | None = None          # the part the arm goes on with (one_arm_order's)
        self.asking: dict[str, Step] = {}

    def ask(self, step: Step) -> None:
        self.asking[step.id] = step

    def free(self, step: Step) -> None:
        if self.owner == step.id:
            self.owner = None

    def grant(self) -> bool:
        """After a tick: a free arm goes to one of the steps that asked (the executor's rule).
        Whether it went to one."""
        granted = False
        if self.owner is None and self.asking:
            pick = one_arm_pick(sorted(self.asking.values(), key=lambda s: self.rank[s.id]), self.current)
            self.owner, self.current, granted = pick.id, holding_after(pick, self.current), True
        self.asking.clear()
        return granted


class Run:
    """What a run has done: each call's result in the order they ran, the first failure, the printing."""

    def __init__(self, ctx, n_calls: int, out: Callable[[str], None], time_scale: float):
        self.ctx, self.n, self.out, self.time_scale = ctx, n_calls, out, time_scale
        self.results: list[CallResult] = []
        self.failure: str | None = None

    def call(self, call: Call) -> CallResult:
        res = run_call(self.ctx, call, self.time_scale)
        self.results.append(res)
        self.out(call_line(len(self.results), self.n, res))
        if not res.ok and self.failure is None:
            self.failure = f"{call.label}: {res.reason}"
        return res


class PrimitiveCall(py_trees.behaviour.Behaviour):
    """One primitive call of a step: with the arm, it runs the call to its end (the executor's
    :func:`~.executor.run_call`) and returns SUCCESS or FAILURE; without, it asks for the arm and
    returns RUNNING."""

    def __init__(self, call: Call, last: bool, arm: Arm, run: Run):
        super().__init__(name=f"{call.step.id} {call.primitive}")
        self.call, self.last, self.arm, self.run = call, last, arm, run

    def update(self) -> Status:
        step = self.call.step
        if self.arm.owner != step.id:
            self.arm.ask(step)
            return Status.RUNNING
        res = self.run.call(self.call)
        if self.last or not res.ok:
            self.arm.free(step)
        return Status.SUCCESS if res.ok else Status.FAILURE


def behaviour_tree(tree: PlanTree, arm: Arm, run: Run, name: str = "plan") -> py_trees.behaviour.Behaviour:
    """The py_trees behaviours of a plan's tree (:func:`~vrdemo.reasoner.taskgraph.plan_tree.plan_tree`)."""
    def build(node, label=None):
        if isinstance(node, StepNode) and not node.calls:
            return py_trees.behaviours.Success(node.name)
        if isinstance(node, StepNode):
            return py_trees.composites.Sequence(node.name, memory=True, children=[
                PrimitiveCall(c, k == len(node.calls) - 1, arm, run) for k, c in enumerate(node.calls)])
        assert isinstance(node, Composite)
        children = [build(c) for c in node.children]
        if node.kind == "parallel":
            return py_trees.composites.Parallel(label or "parallel", ParallelPolicy.SuccessOnAll(synchronise=True),
                                                children)
        return py_trees.composites.Sequence(label or "sequence", memory=True, children=children)
    return build(tree.root, name)


def tick_until_done(tree: PlanTree, steps, run, name: str = "plan") -> Status:
    """Tick the behaviours of ``tree`` (one arm shared by ``steps``, the robot's steps; ``run`` runs the
    calls, as :class:`Run`) until the root returns SUCCESS or FAILURE; that status."""
    arm = Arm(steps)
    root = behaviour_tree(tree, arm, run, name)
    bt = py_trees.trees.BehaviourTree(root)
    bt.setup()
    idle = 0
    while root.status not in (Status.SUCCESS, Status.FAILURE):
        ran = len(run.results)
        bt.tick()
        idle = 0 if arm.grant() or len(run.results) > ran else idle + 1
        if idle > 1 and root.status not in (Status.SUCCESS, Status.FAILURE):
            raise RuntimeError("behaviour tree: no step has the arm and none asks for it")
    return root.status


def perform_tree(doc: dict, robot, scene, rules, thresholds: dict, *, out: Callable[[str], None] = print,
                 time_scale: float = 1.0) -> tuple[list[CallResult], str | None]:
    """Run the plan as a behaviour tree with ``robot`` (arm, perception, joined pairs) only, ticked
    until it returns SUCCESS or FAILURE: the calls' results and the failure, as :func:`~.executor.perform`."""
    steps = check_plan(doc, scene, rules)
    tree = plan_tree(doc, rules)
    n = sum(len(leaf.calls) for leaf in tree.leaves())
    run = Run(context(doc, robot, scene, thresholds), n, out, time_scale)
    status = tick_until_done(tree, steps, run, f"plan {doc.get('rec_id', 'demo')}")
    if status == Status.FAILURE and run.failure is None:
        run.failure = "the behaviour tree failed"
    return run.results, run.failure


def execute_tree(doc: dict, world, rules, *, out: Callable[[str], None] | None = None,
                 recording=None) -> ExecutionReport:
    """Perform ``doc`` in ``world`` as a behaviour tree and judge the result as
    :func:`~.executor.execute` does."""
    return judged(perform_tree, doc, world, rules, out=out, recording=recording)
