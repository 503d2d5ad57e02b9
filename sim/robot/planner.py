"""From a plan's steps to the robot's primitive calls (a functional core: no pybullet).

A plan is a list of :class:`Step`: what the person did, in the parts' own
frames, with the steps each depends on. The rules' plan library
(``rules/plans.yaml``) says which primitives achieve each activity, the
postcondition checked after each and its time limit. :func:`expand` walks
the steps in an order their dependencies allow and returns the primitive
calls, in order; the executor runs them.

The code is the reasoner's (``reasoner.taskgraph.robot_steps``), which also
writes a plan's behaviour tree from the same calls; the names are here for
the robot's modules.

>>> from vrdemo.reasoner.rules import load_rules
>>> steps = [Step("s2", "PutSomethingSomewhere", part="rod", depends_on=("s1",)),
...          Step("s1", "Take", part="rod")]
>>> [(c.step.id, c.primitive) for c in expand(steps, load_rules())][:3]
[('s1', 'find'), ('s1', 'approach'), ('s1', 'grasp')]
"""
from __future__ import annotations

from ...reasoner.taskgraph.robot_steps import Call, PlanError, Step, expand, order, step_calls

__all__ = ["Step", "Call", "PlanError", "order", "step_calls", "expand"]
