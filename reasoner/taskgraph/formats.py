"""Writing a task graph to a file: the format follows the extension.

``.ttl`` and ``.nt`` (RDF, :mod:`.rdf`), ``.graphml`` (lists as JSON
strings), ``.dot`` (:mod:`.dot`), ``.json`` (a plan for a robot executor,
:mod:`.plan_json`), ``.xml`` (the plan as a BehaviorTree.CPP v4 behaviour
tree, :mod:`.bt_xml`) or ``.png`` (:mod:`.draw`).
"""
from __future__ import annotations

import json
import os

import networkx as nx

from ..atomic import atomic_path, atomic_write
from ..rules import Rules
from .bt_xml import task_graph_bt_xml
from .build import TaskGraphError
from .dot import task_graph_to_dot
from .draw import draw_task_graph
from .plan_json import plan_json_text
from .rdf import task_graph_rdf_text

__all__ = ["FORMATS", "write_task_graph", "graphml_ready"]


def graphml_ready(G: nx.DiGraph) -> nx.DiGraph:
    """A copy of ``G`` GraphML can hold: lists and dicts as JSON strings, ``None`` left out."""
    def flat(attrs):
        out = {}
        for k, v in attrs.items():
            if v is None:
                continue
            out[k] = v if isinstance(v, (str, int, float, bool)) else json.dumps(v)
        return out
    H = nx.DiGraph()
    H.graph.update(flat(G.graph))
    H.add_nodes_from((n, flat(d)) for n, d in G.nodes(data=True))
    H.add_edges_from((u, v, flat(e)) for u, v, e in G.edges(data=True))
    return H


#: Task graph formats by extension.
FORMATS = (".ttl", ".nt", ".graphml", ".dot", ".json", ".xml", ".png")


def write_task_graph(G: nx.DiGraph, path, rules: Rules | None = None) -> None:
    """Write a task graph; the format follows the extension.

    ``.ttl`` and ``.nt`` (:func:`task_graph_rdf_text`), ``.graphml``
    (lists as JSON strings), ``.dot`` (:func:`task_graph_to_dot`), ``.json``
    (:func:`~.plan_json.plan_json_text`), ``.xml`` (:func:`~.bt_xml.task_graph_bt_xml`: a
    BehaviorTree.CPP v4 tree of the robot's primitive calls) or ``.png``
    (:func:`~.draw.draw_task_graph`: one lane per hand, rows that wrap to fit a screen). The file
    appears whole or not at all (written under a temporary name, renamed).
    ``rules`` give the pictures' colours and the behaviour tree's plan library (the packaged rules
    by default).

    Raises
    ------
    TaskGraphError
        An extension of none of :data:`FORMATS`, or a plan the behaviour tree's plan library cannot
        perform (nothing is written).
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext not in FORMATS:
        raise TaskGraphError(f"{path}: unknown task graph format {ext!r} (use {', '.join(FORMATS[:-1])} "
                             f"or {FORMATS[-1]})")
    if ext == ".png":
        draw_task_graph(G, path, rules)            # save_figure writes through a temporary file
        return
    if ext == ".graphml":
        with atomic_path(path) as tmp:
            nx.write_graphml(graphml_ready(G), tmp)
        return
    if ext in (".ttl", ".nt"):
        text = task_graph_rdf_text(G, fmt=ext[1:])
    elif ext == ".xml":
        text = task_graph_bt_xml(G, rules)
    else:
        text = plan_json_text(G) if ext == ".json" else task_graph_to_dot(G)
    with atomic_write(path) as f:
        f.write(text)
