"""Segments become a task graph: the steps a robot executes, their order, effects and goals.

One job a module:

:mod:`.build`
    one demonstration's segments and snaps as a graph of steps, one per
    segment (the log of the demonstration);
:mod:`.consolidate`, :mod:`.plan`
    one demonstration as a plan: fragments joined, two-hand steps
    absorbing one-hand ones, one join step per snap, goals in the parts'
    frames, dependencies only where an effect is needed;
:mod:`.poses`
    poses read from a recording, relative poses, their spread;
:mod:`.merge`, :mod:`.plan_merge`
    several demonstrations' graphs, or plans, as one;
:mod:`.reduce`
    the transitive reduction of a graph;
:mod:`.rdf`, :mod:`.rdf_goals`
    RDF text or an rdflib Graph in the ontology's terms;
:mod:`.dot`, :mod:`.draw`, :mod:`.plan_json`
    Graphviz DOT text, a PNG picture (placed by :mod:`.layout`: hand
    lanes, rows that wrap), the plan as JSON for an executor;
:mod:`.robot_steps`
    a plan as the robot takes it: its steps, their primitive calls from
    the rules' plan library, the order one arm follows;
:mod:`.plan_tree`, :mod:`.bt_xml`
    the plan as a behaviour tree (sequences and parallels from the
    dependencies, one leaf a step), and that tree as BehaviorTree.CPP XML;
:mod:`.formats`
    writing any of these to a file by its extension;
:mod:`.demonstrations`
    the plan of reasoned recordings, as the command line asks for it.

The names below are the package's public interface.
"""
from .build import TaskGraphError, build_task_graph, idle_activities, packaged_rules
from .bt_xml import plan_bt_xml, task_graph_bt_xml
from .consolidate import consolidate_segments
from .demonstrations import plan_of_result, task_graph_from_results
from .dot import step_label, task_graph_to_dot
from .draw import box_colour, draw_task_graph
from .formats import FORMATS, graphml_ready, write_task_graph
from .merge import merge_task_graphs, step_key
from .plan import build_plan, goal_frames, plan_warnings
from .plan_json import PLAN_FORMAT, plan_json_text, plan_to_dict
from .plan_merge import effect_key, merge_plans
from .plan_tree import PlanTree, plan_tree
from .poses import FramePoses, Pose, pose_spread, read_poses, relative_pose
from .rdf import task_graph_rdf_text, task_graph_to_rdf
from .reduce import transitive_reduction

__all__ = ["TaskGraphError", "build_task_graph", "idle_activities", "packaged_rules",
           "consolidate_segments", "plan_of_result", "task_graph_from_results",
           "step_label", "task_graph_to_dot", "box_colour", "draw_task_graph",
           "FORMATS", "graphml_ready", "write_task_graph", "merge_task_graphs", "step_key",
           "build_plan", "goal_frames", "plan_warnings", "PLAN_FORMAT", "plan_json_text", "plan_to_dict",
           "effect_key", "merge_plans", "FramePoses", "Pose", "pose_spread", "read_poses", "relative_pose",
           "task_graph_rdf_text", "task_graph_to_rdf", "transitive_reduction", "plan_bt_xml", "task_graph_bt_xml",
           "PlanTree", "plan_tree"]
