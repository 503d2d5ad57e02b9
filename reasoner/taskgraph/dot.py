"""A task graph as Graphviz DOT text, and the label each step shows in pictures."""
from __future__ import annotations

import networkx as nx

__all__ = ["step_label", "task_graph_to_dot"]


def step_label(d) -> str:
    """What a picture writes on a step: index, activity (channel), objects, snaps, demonstrations."""
    objs = ", ".join(d.get("objects", []))
    lab = f"{d['index']}: {d['activity']}"
    if d.get("channel") and d.get("channel") != "any":
        lab += f" ({d['channel']})"
    if objs:
        lab += f"\n{objs}"
    if d.get("effects"):
        lab += "\n" + "; ".join("snap " + "+".join(e.get("connectors", []))
                                + (" (derived)" if e.get("derived") else "") for e in d["effects"])
    if d.get("demonstrations", 1) > 1 or "sources" in d:
        lab += f"\nx{d.get('demonstrations', 1)}"
    return lab


def _dot_str(s: str) -> str:
    return '"' + str(s).replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def task_graph_to_dot(G: nx.DiGraph) -> str:
    """DOT text of the task graph: solid edges dependsOn, dashed grey edges next only.

    >>> print(task_graph_to_dot(nx.DiGraph()).splitlines()[0])
    digraph taskgraph {
    """
    lines = ["digraph taskgraph {", "  rankdir=LR;", '  node [shape=box, fontname="Helvetica"];']
    for n, d in sorted(G.nodes(data=True), key=lambda nd: nd[1].get("index", 0)):
        lines.append(f"  {_dot_str(n)} [label={_dot_str(step_label(d))}];")
    for u, v, e in G.edges(data=True):
        if e.get("depends"):
            attrs = f'label={_dot_str(",".join(e.get("reasons", [])))}'
            if e.get("next"):
                attrs += ", penwidth=2"
        else:
            attrs = 'style=dashed, color="grey50"'
        lines.append(f"  {_dot_str(u)} -> {_dot_str(v)} [{attrs}];")
    lines.append("}")
    return "\n".join(lines) + "\n"
