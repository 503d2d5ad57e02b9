"""A plan as BehaviorTree.CPP v4 XML (``--taskgraph plan.xml``): strict XML, every step named, every
action node declared with its ports, and the nesting the dependencies ask for."""
import copy
import json
import math
import xml.dom.minidom
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from vrdemo.cli import main
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.taskgraph import TaskGraphError, plan_bt_xml
from vrdemo.reasoner.taskgraph.bt_xml import BUILTIN_NODES, PORTS, action_id
from vrdemo.reasoner.taskgraph.plan_tree import series_parallel
from vrdemo.reasoner.taskgraph.robot_steps import carries_into_joins, plan_steps, step_calls, steps_from_plan

ROOT = Path(__file__).resolve().parent.parent
PLAN = json.loads((ROOT / "tests" / "data" / "plan_truss_minimal_p2.json").read_text())
RULES = load_rules()
CONTROLS = {"Sequence", "Parallel"}
DECORATORS = {"RetryUntilSuccessful"}


def _parse(text):
    xml.dom.minidom.parseString(text.encode("utf-8"))          # well-formed, or it raises
    return ET.fromstring(text.encode("utf-8"))


def _allowed_port_name(name):
    """BehaviorTree.CPP's IsAllowedPortName: a letter first, no reserved name, no forbidden character."""
    return (bool(name) and name[0].isalpha() and name not in ("name", "ID")
            and not any(c in name for c in " \t\n\r<>&\"'/\\:*?|."))


def _step_nodes(root):
    """Step id -> (the element naming the step, its ancestors from the BehaviorTree down)."""
    out = {}

    def walk(el, path):
        name = el.get("name", "")
        if el.tag in ("Sequence", "AlwaysSuccess") and name[:1] == "s" and " " in name:
            sid = name.split(" ", 1)[0]
            if sid[1:].isdigit():
                assert sid not in out, f"step {sid} is named twice"
                out[sid] = (el, path)
                return
        for child in el:
            walk(child, path + [el])
    walk(root.find("BehaviorTree"), [])
    return out


def _closure(doc):
    succ = {s["id"]: set(s.get("depends_on", [])) for s in doc["steps"]}
    before = set()
    for b in succ:
        todo, seen = list(succ[b]), set()
        while todo:
            a = todo.pop()
            if a not in seen:
                seen.add(a)
                todo += succ.get(a, ())
        before |= {(a, b) for a in seen}
    return before


def _meet(nodes, a, b):
    """The innermost element holding both steps, and the indexes of its children that hold each."""
    (ea, pa), (eb, pb) = nodes[a], nodes[b]
    pa, pb = pa + [ea], pb + [eb]
    k = 0
    while k < min(len(pa), len(pb)) and pa[k] is pb[k]:
        k += 1
    meet = pa[k - 1]
    return meet, list(meet).index(pa[k]), list(meet).index(pb[k])


def check_tree(text, doc, rules=RULES):
    """Every check of a plan's XML; returns the parsed root."""
    root = _parse(text)
    # the layout BehaviorTree.CPP v4 reads
    assert root.tag == "root" and root.get("BTCPP_format") == "4"
    trees = root.findall("BehaviorTree")
    assert len(trees) == 1 and trees[0].get("ID") == root.get("main_tree_to_execute")
    assert all(c not in trees[0].get("ID") for c in " .") and trees[0].get("ID").lower() != "root"
    assert [c.tag for c in root] == ["BehaviorTree", "TreeNodesModel"]
    models = {m.get("ID"): m for m in root.find("TreeNodesModel")}
    assert all(m.tag == "Action" for m in root.find("TreeNodesModel"))
    for node_id, m in models.items():
        assert node_id not in BUILTIN_NODES
        names = [p.get("name") for p in m]
        assert all(p.tag == "input_port" and p.get("type") and p.text for p in m)
        assert names == [n for n, _, _ in PORTS] and all(_allowed_port_name(n) for n in names)

    # the rules of BehaviorTree.CPP's loader (VerifyXML): children counts, every node known
    def verify(el):
        n = len(el)
        if el.tag == "BehaviorTree":
            assert n == 1
        elif el.tag in CONTROLS:
            assert n >= 1, el.attrib
        elif el.tag in DECORATORS:
            assert n == 1 and el.get("num_attempts") == "2"
        elif el.tag == "AlwaysSuccess":
            assert n == 0
        else:
            assert el.tag in models, f"<{el.tag}> is no builtin node and is not declared"
            assert n == 0
            ports = {p.get("name") for p in models[el.tag]}
            assert set(el.attrib) - {"name"} <= ports, set(el.attrib) - ports
        if el.tag == "Parallel":
            assert el.get("success_count") == str(n) and el.get("failure_count") == "1"
        for c in el:
            verify(c)
    verify(trees[0])

    # every step named; a performed step's actions are its primitive calls with their ports
    nodes = _step_nodes(root)
    assert set(nodes) == {s["id"] for s in doc["steps"]}
    robot = {s.id: s for s in steps_from_plan(doc)}
    left_out = carries_into_joins(plan_steps(doc))
    for sid, (el, _) in nodes.items():
        if sid in left_out:
            assert el.tag == "AlwaysSuccess" and f"in {left_out[sid]}" in el.get("name")
            continue
        step = robot[sid]
        calls = step_calls(step, rules)
        assert el.tag == "Sequence" and [r.tag for r in el] == ["RetryUntilSuccessful"] * len(calls)
        for retry, call in zip(el, calls):
            (action,) = list(retry)
            assert action.tag == action_id(call.primitive)
            assert action.get("step") == sid and action.get("part") == step.part
            assert float(action.get("time_limit")) == call.time_limit
            assert action.get("postcondition") == call.postcondition
            if step.connectors:
                assert (action.get("connector"), action.get("reference_connector")) == step.connectors
                assert action.get("reference") == step.mate
            if step.goal is not None:
                pos = [float(v) for v in action.get("goal_position").split(";")]
                quat = [float(v) for v in action.get("goal_quaternion").split(";")]
                assert pos == list(step.goal[0]) and quat == list(step.goal[1])
                assert abs(math.hypot(*quat) - 1) < 1e-3
                assert action.get("goal_frame") == (step.mate if step.kind in ("align", "join") else "world")
            else:
                assert action.get("goal_position") is None

    # the nesting follows the dependencies: before in a shared sequence, never in one parallel
    before = _closure(doc)
    for s in doc["steps"]:
        for a in s.get("depends_on", []):
            meet, ia, ib = _meet(nodes, a, s["id"])
            assert meet.tag == "Sequence" and ia < ib, (a, s["id"], meet.tag)
    return root, nodes, before


def test_the_fixture_plan_is_a_strict_bt_cpp_v4_tree_of_its_steps_and_calls():
    text = plan_bt_xml(PLAN, RULES)
    root, nodes, before = check_tree(text, PLAN)
    assert root.get("main_tree_to_execute") == "plan_truss_minimal_p2"
    assert "dependencies exactly" in text
    # exact: two steps in one sequence, one before the other, only when the one depends on the other
    ids = [s["id"] for s in PLAN["steps"]]
    for i, a in enumerate(ids):
        for b in ids[i + 1:]:
            meet, ia, ib = _meet(nodes, a, b)
            if meet.tag == "Parallel":
                assert (a, b) not in before and (b, a) not in before
            else:
                assert ((a, b) in before) == (ia < ib) and ((b, a) in before) == (ib < ia)
    # the two rods' takes are independent of the node's: branches of a parallel
    meet, _, _ = _meet(nodes, "s1", "s4")
    assert meet.tag == "Parallel" and meet.get("success_count") == "2"
    assert nodes["s8"][0].get("name") == "s8 PinInHole rod_1 to node_1"
    join = nodes["s8"][0].find("./RetryUntilSuccessful/Insert")
    assert join.attrib == {"name": "s8 insert", "step": "s8", "part": "rod_1", "reference": "node_1",
                           "connector": "rod_1.a", "reference_connector": "node_1.c0",
                           "goal_position": "0.163001;2e-06;1e-06", "goal_quaternion": "0.5;-0.500007;-0.5;0.499993",
                           "goal_frame": "node_1", "time_limit": "6", "postcondition": "connectable"}
    assert set(root.find("TreeNodesModel")[0].attrib) == {"ID"}
    assert {m.get("ID") for m in root.find("TreeNodesModel")} == {
        "Find", "Approach", "Grasp", "Lift", "MoveTo", "Place", "FindMate", "AlignConnectors", "Insert",
        "Release", "Retreat"}


def _doc(deps: dict, activity="Take"):
    """A plan of takes, one of a part each, with the dependencies given."""
    steps = [{"id": sid, "index": i, "activity": activity, "role": "action", "hand": "left", "hands": ["left"],
              "objects": [f"p{i}"], "depends_on": list(d), "goal": {"type": "take", "object": f"p{i}"}}
             for i, (sid, d) in enumerate(deps.items())]
    return {"format": "vrdemo-plan", "version": 1, "rec_id": "t", "demonstrations": 1, "hands": ["left"],
            "objects": {f"p{i}": "rod" for i in range(len(steps))}, "steps": steps, "snaps": [], "unattached": []}


def test_independent_steps_are_a_parallel_and_a_chain_a_sequence():
    root, nodes, _ = check_tree(plan_bt_xml(_doc({"s0": [], "s1": [], "s2": ["s0", "s1"]})),
                                _doc({"s0": [], "s1": [], "s2": ["s0", "s1"]}))
    top = root.find("BehaviorTree")[0]
    assert top.tag == "Sequence" and [c.tag for c in top] == ["Parallel", "Sequence"]
    assert top[0].get("success_count") == "2" and [c.get("name") for c in top[0]] == ["s0 Take p0", "s1 Take p1"]


def test_dependencies_that_are_not_series_parallel_become_one_sequence_and_the_file_says_so():
    deps = {"s0": [], "s1": [], "s2": ["s0", "s1"], "s3": ["s1"]}           # an N: s0 -> s2 <- s1 -> s3
    text = plan_bt_xml(_doc(deps))
    root, nodes, _ = check_tree(text, _doc(deps))
    assert "not series-parallel" in text and "Parallel" not in text
    assert [c.get("name").split()[0] for c in root.find("BehaviorTree")[0]] == ["s0", "s1", "s2", "s3"]
    assert series_parallel("abcd", {("a", "c"), ("b", "c"), ("b", "d")}) == ("sequence", tuple("abcd"))
    assert series_parallel("abcde", {("a", "b"), ("c", "d")}) == (
        "parallel", (("sequence", ("a", "b")), ("sequence", ("c", "d")), "e"))


def test_a_plan_the_plan_library_cannot_perform_is_refused_in_one_line():
    doc = copy.deepcopy(PLAN)
    doc["steps"][1]["activity"] = "Hover"
    with pytest.raises(TaskGraphError, match=r"step s1 \(Hover\): rules: activity 'Hover' has no plan") as e:
        plan_bt_xml(doc, RULES)
    assert "\n" not in str(e.value)
    with pytest.raises(TaskGraphError, match="BehaviorTree.CPP's own"):
        action_id("sequence")


def test_reason_writes_the_plan_as_xml_and_refuses_a_plan_library_bt_cpp_cannot_name(tmp_path, capsys):
    out, plan = tmp_path / "plan.xml", tmp_path / "plan.json"
    for path in (out, plan):
        assert main(["reason", "--example", "truss_minimal_p2", "--taskgraph", str(path), "-q"]) == 0
    capsys.readouterr()
    doc = json.loads(plan.read_text(encoding="utf-8"))
    root, nodes, _ = check_tree(out.read_text(encoding="utf-8"), doc)
    assert len(nodes) == len(doc["steps"]) > 10
    rules = tmp_path / "rules"
    rules.mkdir()
    (rules / "mine.yaml").write_text("primitives:\n  sequence: {postcondition: located, time_limit: 2}\n"
                                     "plans:\n  - {activity: Take, do: [sequence]}\n")
    bad = tmp_path / "bad.xml"
    code = main(["reason", "--example", "truss_minimal_p2", "--rules", str(rules), "--taskgraph", str(bad), "-q"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "BehaviorTree.CPP's own" in err, err
    assert not bad.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["plan.json", "plan.xml", "rules"]


def test_write_task_graph_writes_xml_whole_or_not_at_all(tmp_path, monkeypatch):
    from vrdemo.reasoner import atomic
    from vrdemo.reasoner.records import Segment
    from vrdemo.reasoner.taskgraph import build_plan, plan_to_dict, task_graph_bt_xml, write_task_graph
    G = build_plan([Segment("left", "Take", 0, 9, 0.0, 0.9, object_in_hand="rod_1"),
                    Segment("right", "Take", 0, 9, 0.0, 0.9, object_in_hand="rod_2")])
    path = tmp_path / "g.xml"
    write_task_graph(G, path, RULES)
    assert path.read_text(encoding="utf-8") == task_graph_bt_xml(G, RULES)
    root, nodes, _ = check_tree(path.read_text(encoding="utf-8"), plan_to_dict(G))
    assert root.find("BehaviorTree")[0].tag == "Parallel" and set(nodes) == {"s0", "s1"}
    path.write_text("old")

    def no_rename(src, dst):
        raise OSError("disk full")
    monkeypatch.setattr(atomic.os, "replace", no_rename)
    with pytest.raises(OSError, match="disk full"):
        write_task_graph(G, path, RULES)
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["g.xml"]


def test_names_that_would_break_a_comment_or_an_attribute_stay_well_formed():
    doc = _doc({"s0": []})
    doc["rec_id"] = 'a--b <"x"> & -'
    root, _, _ = check_tree(plan_bt_xml(doc), doc)
    assert root.get("main_tree_to_execute") == "plan_a--b_x_-"
