"""A plan as a behaviour tree: sequences and parallels from its dependencies, one leaf a step (pure).

The robot's steps (:func:`~.robot_steps.steps_from_plan`) that do something
(idle ones need nothing) are ordered by their dependencies: ``a`` before
``b`` when ``b`` depends on ``a``, through any chain of steps, idle ones
included. :func:`series_parallel` writes that order as a tree:

``parallel``
    where the steps fall into groups no dependency connects, one child a
    group: the groups may run in any order, or at once;
``sequence``
    where the steps fall into groups each of which comes wholly before the
    next, one child a group, in that order;
otherwise
    the steps are neither (an "N": a before c, b before c and d, a and b
    free, d free of a), and they are a ``sequence`` in an order the
    dependencies allow (the order one arm follows). This adds order that
    the dependencies do not ask for; :attr:`PlanTree.exact` says whether
    the tree needed it.

A tree made without that fallback says exactly what the dependencies say:
two steps are in one sequence, the one before the other, if and only if the
one depends on the other; otherwise they are in different branches of a
parallel. This is the decomposition of a series-parallel order (its
comparability graph's modules), the form a behaviour tree can hold.

Each leaf is a :class:`StepNode`: a step of the plan and its primitive calls
from the rules' plan library (:func:`~.robot_steps.step_calls`); a step the
one arm does within a later one has none, and says so. :mod:`.bt_xml` writes
the tree as BehaviorTree.CPP XML; the simulator runs it with py_trees
(``sim.robot.trees``).

>>> t = series_parallel(["a", "b", "c", "d"], {("a", "c"), ("b", "c"), ("c", "d")})
>>> t
('sequence', (('parallel', ('a', 'b')), 'c', 'd'))
>>> series_parallel(["a", "b", "c", "d"], {("a", "c"), ("b", "c"), ("b", "d")})
('sequence', ('a', 'b', 'c', 'd'))
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

from .robot_steps import Call, Step, carries_into_joins, one_arm_order, order, plan_steps, step_calls, without

__all__ = ["StepNode", "Composite", "PlanTree", "series_parallel", "plan_tree", "step_name"]


def _components(items: list, linked) -> list[list]:
    """The connected components of ``items`` under the symmetric relation ``linked``, each in the order
    of ``items``, the components in the order of their first item."""
    parent = list(range(len(items)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for i in range(len(items)):
        for j in range(i + 1, len(items)):
            if linked(items[i], items[j]):
                parent[root(j)] = root(i)
    groups: dict[int, list] = {}
    for i, x in enumerate(items):
        groups.setdefault(root(i), []).append(x)
    return sorted(groups.values(), key=lambda g: items.index(g[0]))


def _closure(items: Sequence[str], before: Iterable[tuple]) -> set[tuple]:
    """Every pair ``(a, b)`` with a path from ``a`` to ``b`` in ``before``."""
    succ: dict = {x: set() for x in items}
    for a, b in before:
        succ.setdefault(a, set()).add(b)
    out: set[tuple] = set()
    for a in items:
        seen, todo = set(), list(succ.get(a, ()))
        while todo:
            b = todo.pop()
            if b not in seen:
                seen.add(b)
                todo += succ.get(b, ())
        out |= {(a, b) for b in seen}
    return out


def series_parallel(items: Sequence[str], before: Iterable[tuple], *, exact: list | None = None):
    """The order ``before`` (pairs ``(a, b)``: a comes before b, closed under paths here) over ``items``
    (names) as a tree: an item, or ``("sequence" | "parallel", children)``.

    ``items`` are in an order ``before`` allows; sequences keep it where
    they are free to. Where the order is not series-parallel, its items are
    one sequence in the order of ``items``, and ``False`` is appended to
    ``exact`` (when given).
    """
    items = list(items)
    less = _closure(items, before)

    def comparable(a, b):
        return (a, b) in less or (b, a) in less

    def tree(group: list):
        if len(group) == 1:
            return group[0]
        parts = _components(group, comparable)
        if len(parts) > 1:
            return ("parallel", tuple(tree(p) for p in parts))
        parts = _components(group, lambda a, b: not comparable(a, b))
        if len(parts) > 1:
            # each part wholly before the next: in the order of the items (a linear extension)
            return ("sequence", tuple(tree(p) for p in parts))
        if exact is not None:
            exact.append(False)
        return ("sequence", tuple(group))
    return _flatten(tree(items))


def _flatten(t):
    """A sequence directly in a sequence becomes its children (and so for parallels)."""
    if not isinstance(t, tuple) or len(t) != 2 or t[0] not in ("sequence", "parallel"):
        return t
    kind, children = t
    out: list = []
    for c in children:
        c = _flatten(c)
        if isinstance(c, tuple) and len(c) == 2 and c[0] == kind:
            out += list(c[1])
        else:
            out.append(c)
    return (kind, tuple(out))


def step_name(step: Step) -> str:
    """The name of a step in a tree: its id, activity, part and the part it goes to.

    >>> step_name(Step("s8", "PinInHole", part="rod_1", mate="node_1"))
    's8 PinInHole rod_1 to node_1'
    """
    words = [step.id, step.activity] + ([step.part] if step.part else [])
    if step.mate:
        words += ["to", step.mate]
    return " ".join(words)


@dataclass(frozen=True)
class StepNode:
    """A leaf: one step and its primitive calls, in their order. A step with none (one the arm does
    in a later step, or an idle one) says why in ``note``."""
    step: Step
    calls: tuple[Call, ...]
    note: str = ""

    @property
    def name(self) -> str:
        return step_name(self.step) + (f" ({self.note})" if self.note else "")


@dataclass(frozen=True)
class Composite:
    """``kind`` ``"sequence"`` (children one after the other) or ``"parallel"`` (independent children)."""
    kind: str
    children: tuple


@dataclass(frozen=True)
class PlanTree:
    """A plan's tree: ``root`` (a :class:`Composite` or :class:`StepNode`), the steps the robot
    performs in the order one arm follows, and whether the tree orders exactly what the dependencies
    order (``exact``: no sequence was added where the order is not series-parallel)."""
    root: object
    steps: tuple[Step, ...]
    exact: bool

    def leaves(self) -> list[StepNode]:
        """The step nodes, depth first."""
        out, todo = [], [self.root] if self.root is not None else []
        while todo:
            n = todo.pop()
            if isinstance(n, StepNode):
                out.append(n)
            else:
                todo += reversed(n.children)
        return out


def plan_tree(doc: dict, rules) -> PlanTree:
    """The tree of the plan document ``doc`` (:mod:`.plan_json`), with the calls from ``rules``' plan
    library.

    Every step of the plan is a leaf. Those the robot performs
    (:func:`~.robot_steps.steps_from_plan`) have their calls; a carry the
    one arm does in a later step (:func:`~.robot_steps.carries_into_joins`)
    and an idle step have none and a note. The order among steps is their
    dependencies'; sequences follow the order one arm follows
    (:func:`~.robot_steps.one_arm_order`) where they are free to, a step
    without calls coming right after the last step it depends on, and a
    parallel's branches come in the order of their first steps. Raises
    :class:`~.robot_steps.PlanError` as :func:`~.robot_steps.expand` does.
    """
    every = plan_steps(doc)
    done_in = carries_into_joins(every)
    robot = order(without(every, done_in))           # unknown dependencies, cycles: refused here
    calls = {s.id: tuple(step_calls(s, rules)) for s in robot}
    items = [s.id for s in one_arm_order(robot) if calls[s.id]]
    notes = {s.id: f"the arm carries it in {done_in[s.id]}" for s in every if s.id in done_in}
    notes.update({s.id: "idle: nothing to do" for s in robot if not calls[s.id]})
    by_id = {s.id: s for s in every}
    for s in order(every):                              # the steps without calls, placed in the order
        if s.id in notes:
            at = max((items.index(d) + 1 for d in s.depends_on if d in items), default=0)
            items.insert(at, s.id)
    before = {(d, s.id) for s in every for d in s.depends_on}
    inexact: list = []
    shape = series_parallel(items, before, exact=inexact) if items else None

    def build(t):
        if isinstance(t, tuple):
            return Composite(t[0], tuple(build(c) for c in t[1]))
        return StepNode(by_id[t], calls.get(t, ()), notes.get(t, ""))
    doing = tuple(s for s in one_arm_order(robot) if calls[s.id])
    return PlanTree(build(shape) if shape is not None else None, doing, not inexact)
