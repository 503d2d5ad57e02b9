"""A plan as a BehaviorTree.CPP (version 4) XML tree: ``write_task_graph(G, "plan.xml")``.

The layout (docs/behaviour-trees.md says it all, with how a ROS 2 stack
loads it)::

    <root BTCPP_format="4" main_tree_to_execute="plan_truss_p1">
      <BehaviorTree ID="plan_truss_p1">
        <Sequence name="plan truss_p1">                   the plan's tree (.plan_tree)
          <Parallel success_count="2" failure_count="1">  independent branches
            <Sequence name="s1 Take rod_1">               one step, named
              <RetryUntilSuccessful num_attempts="2">     a failed call is tried once more
                <Find name="s1 find" step="s1" part="rod_1" time_limit="2" postcondition="located"/>
              ...
      <TreeNodesModel>                                    every action node and its ports
        <Action ID="Find"><input_port name="part" type="std::string">...</input_port>...</Action>

Every step the robot performs is a ``Sequence`` named ``"<id> <activity>
<part>[ to <reference>]"``; its children are its primitive calls from the
rules' plan library (``rules/plans.yaml``), each an action node whose tag is
the primitive's name in CamelCase (``move_to`` is ``MoveTo``), with the
ports :data:`PORTS`: the step, the part, the reference part and the two
connectors of a join (and of the alignment before it), the goal pose as the
plan gives it (metres and a unit quaternion ``x;y;z;w``, in the frame
``goal_frame`` names: ``world``, or the reference part's own frame for a
join), the time limit (seconds) and the postcondition checked after it.
Sequences and parallels come from the plan's dependencies
(:mod:`.plan_tree`): a step's nodes come after those of every step it
depends on, and steps no dependency connects are branches of a ``Parallel``
(``success_count`` its number of children: all must succeed;
``failure_count="1"``: the first failure fails it). Where the dependencies
are not series-parallel, the steps concerned are one ``Sequence`` in the
order one arm follows, and the file says so in a comment.

Rendering returns a string (:func:`plan_bt_xml`, :func:`task_graph_bt_xml`);
:func:`~.formats.write_task_graph` writes files.
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import networkx as nx

from ..rules import Rules
from .build import TaskGraphError, packaged_rules
from .plan_json import plan_to_dict
from .plan_tree import Composite, PlanTree, StepNode, plan_tree
from .robot_steps import Call, PlanError

__all__ = ["plan_bt_xml", "task_graph_bt_xml", "action_id", "action_ports", "tree_id", "PORTS",
           "RETRIES", "BUILTIN_NODES"]

#: The ports every action node declares: name, BehaviorTree.CPP type, what it holds.
PORTS = (
    ("step", "std::string", "the id of the plan step this call belongs to"),
    ("part", "std::string", "the part the step acts on (taken, carried, or brought to its reference)"),
    ("reference", "std::string", "the part the held one is joined to (a join, and the alignment before it)"),
    ("connector", "std::string", "the held part's connector, written part.connector"),
    ("reference_connector", "std::string", "the reference part's connector it joins, written part.connector"),
    ("goal_position", "std::vector<double>", "the part's goal position x;y;z in metres, in goal_frame"),
    ("goal_quaternion", "std::vector<double>", "the part's goal orientation, a unit quaternion x;y;z;w, "
                                               "in goal_frame"),
    ("goal_frame", "std::string", "the goal's frame: world (z up, metres), or the reference part's own frame"),
    ("time_limit", "double", "the seconds the primitive may take"),
    ("postcondition", "std::string", "what is checked after the primitive (rules/plans.yaml names it)"),
)
#: How many times a call is tried before it fails (the executor's: a failed call is tried once more).
RETRIES = 2
#: BehaviorTree.CPP's own node and tag names (version 4), which no action node may take.
BUILTIN_NODES = frozenset("""
    AlwaysFailure AlwaysSuccess AsyncFallback AsyncSequence Delay Fallback ForceFailure ForceSuccess
    IfThenElse Inverter KeepRunningUntilFailure LoopBool LoopDouble LoopInt LoopString Parallel ParallelAll
    Precondition ReactiveFallback ReactiveSequence Repeat RetryUntilSuccessful RunOnce Script
    ScriptCondition Sequence SequenceWithMemory SetBlackboard SkipUnlessUpdated Sleep SubTree Switch2
    Switch3 Switch4 Switch5 Switch6 Timeout TryCatch UnsetBlackboard WaitValueUpdate WasEntryUpdated
    WhileDoElse Action Condition Control Decorator BehaviorTree TreeNodesModel include root
""".split())


def action_id(primitive: str) -> str:
    """The action node's type name of a primitive: its name in CamelCase.

    >>> action_id("align_connectors"), action_id("find")
    ('AlignConnectors', 'Find')
    """
    name = "".join(w[:1].upper() + w[1:] for w in re.split(r"[^0-9A-Za-z]+", primitive) if w)
    if not name or not name[0].isalpha():
        raise TaskGraphError(f"primitive {primitive!r}: no name a behaviour tree node can have")
    if name in BUILTIN_NODES:
        raise TaskGraphError(f"primitive {primitive!r}: its node name {name} is one of BehaviorTree.CPP's own")
    return name


def tree_id(rec_id: str) -> str:
    """The BehaviorTree ID of a plan (letters, digits, ``_`` and ``-`` only, as BehaviorTree.CPP wants).

    >>> tree_id("truss p1.v2")
    'plan_truss_p1_v2'
    """
    return "plan_" + (re.sub(r"[^0-9A-Za-z_-]+", "_", str(rec_id)).strip("_") or "demo")


def _comment(text: str) -> ET.Element:
    """An XML comment of ``text`` (which a comment may not hold ``--`` in, nor end with ``-``)."""
    while "--" in text:
        text = text.replace("--", "- -")
    return ET.Comment(f" {text.rstrip('-')} ")


def _num(x) -> str:
    return repr(float(x)).replace("inf", "Infinity")


def action_ports(call: Call) -> dict[str, str]:
    """The ports of one call's action node, as the XML writes them (only those the step has)."""
    s = call.step
    ports = {"step": s.id}
    if s.part:
        ports["part"] = s.part
    if s.mate:
        ports["reference"] = s.mate
    if s.connectors:
        ports["connector"], ports["reference_connector"] = s.connectors
    if s.goal is not None:
        ports["goal_position"] = ";".join(_num(v) for v in s.goal[0])
        ports["goal_quaternion"] = ";".join(_num(v) for v in s.goal[1])
        ports["goal_frame"] = s.mate if s.mate and s.kind in ("align", "join") else "world"
    ports["time_limit"] = f"{float(call.time_limit):g}"
    ports["postcondition"] = call.postcondition
    return ports


def _element(node, parent: ET.Element) -> None:
    if isinstance(node, StepNode) and not node.calls:
        ET.SubElement(parent, "AlwaysSuccess", name=node.name)
        return
    if isinstance(node, StepNode):
        seq = ET.SubElement(parent, "Sequence", name=node.name)
        for call in node.calls:
            retry = ET.SubElement(seq, "RetryUntilSuccessful", num_attempts=str(RETRIES))
            ET.SubElement(retry, action_id(call.primitive), name=f"{call.step.id} {call.primitive}",
                          **action_ports(call))
        return
    assert isinstance(node, Composite)
    if node.kind == "parallel":
        el = ET.SubElement(parent, "Parallel", success_count=str(len(node.children)), failure_count="1")
    else:
        el = ET.SubElement(parent, "Sequence")
    for child in node.children:
        _element(child, el)


def _models(tree: PlanTree, rules: Rules, parent: ET.Element) -> None:
    models = ET.SubElement(parent, "TreeNodesModel")
    seen: dict[str, str] = {}
    for leaf in tree.leaves():
        for call in leaf.calls:
            seen.setdefault(action_id(call.primitive), call.primitive)
    for node_id, primitive in sorted(seen.items()):
        does = getattr(rules.primitives.get(primitive), "does", "") or ""
        if does:
            models.append(_comment(f"{node_id}: the primitive {primitive}: {does}"))
        action = ET.SubElement(models, "Action", ID=node_id)
        for name, kind, text in PORTS:
            port = ET.SubElement(action, "input_port", name=name, type=kind)
            port.text = text


def plan_bt_xml(doc: dict, rules: Rules | None = None) -> str:
    """The plan document (:mod:`.plan_json`) as BehaviorTree.CPP v4 XML text.

    ``rules`` give the plan library (the packaged rules by default). A step
    the plan library cannot perform (an activity with no plan, no part to
    act on) is a :class:`~.build.TaskGraphError` naming the step.

    >>> from vrdemo.reasoner.records import Segment
    >>> from vrdemo.reasoner.taskgraph import build_plan
    >>> text = plan_bt_xml(plan_to_dict(build_plan([Segment("left", "Take", 0, 9, 0.0, 0.9,
    ...                                                      object_in_hand="rod_1")])))
    >>> print(text[text.index("<BehaviorTree"):text.index("</BehaviorTree>")])  # doctest: +ELLIPSIS
    <BehaviorTree ID="plan_demo">
        <Sequence name="s0 Take rod_1">
          <RetryUntilSuccessful num_attempts="2">
            <Find name="s0 find" step="s0" part="rod_1" time_limit="2" postcondition="located" />
          </RetryUntilSuccessful>
    ...
    """
    rules = packaged_rules() if rules is None else rules
    try:
        tree = plan_tree(doc, rules)
    except PlanError as e:
        raise TaskGraphError(f"cannot write the plan as a behaviour tree: {e}") from None
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
        raise TaskGraphError(f"cannot write the plan as a behaviour tree: a step is malformed "
                             f"({type(e).__name__}: {e})") from None
    rec = str(doc.get("rec_id", "demo"))
    main = tree_id(rec)
    root = ET.Element("root", BTCPP_format="4", main_tree_to_execute=main)
    demos, doing = int(doc.get("demonstrations", 1)), len(tree.steps)
    root.append(_comment(
        f"vrdemo plan {rec} (from {demos} demonstration{'s' if demos != 1 else ''}): "
        f"{doing} step{'s' if doing != 1 else ''} the robot performs. "
        f"Positions in metres, quaternions x;y;z;w, time limits in seconds. "
        + ("Sequences and parallels are the plan's dependencies exactly." if tree.exact else
           "The dependencies are not series-parallel: some steps are in a sequence they do not need.")))
    bt = ET.SubElement(root, "BehaviorTree", ID=main)
    if tree.root is None:
        ET.SubElement(bt, "AlwaysSuccess", name="nothing for the robot to do")
    elif isinstance(tree.root, Composite) and tree.root.kind == "sequence":
        top = ET.SubElement(bt, "Sequence", name=f"plan {rec}")
        for child in tree.root.children:
            _element(child, top)
    else:
        _element(tree.root, bt)
    _models(tree, rules, root)
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def task_graph_bt_xml(G: nx.DiGraph, rules: Rules | None = None) -> str:
    """The plan ``G`` as BehaviorTree.CPP v4 XML text (:func:`plan_bt_xml` of its JSON document)."""
    return plan_bt_xml(plan_to_dict(G), rules)
