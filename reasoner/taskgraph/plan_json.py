"""A plan as JSON, for a robot executor: ``write_task_graph(G, "plan.json")``.

Schema (``"format": "vrdemo-plan"``, ``"version": 1``)::

    {
      "format": "vrdemo-plan", "version": 1,
      "rec_id": "truss_p1",            # the demonstration, or "merged"
      "demonstrations": 1,             # how many demonstrations the plan comes from
      "hands": ["left", "right"],
      "objects": {"rod_1": "rod", ...},          # part -> type
      "steps": [                        # in an order the dependencies allow (by index)
        {"id": "s0", "index": 0,
         "activity": "Reach",          # a rules activity
         "role": "action",             # or "join": one per snap
         "hand": "left",               # one hand; null for a two-hand step
         "hands": ["left"],            # every hand the step occupies
         "objects": ["rod_1"],         # parts the step needs (held, or reached for)
         "depends_on": ["s3"],         # steps that must be done first; nothing else is ordered
         "t_start": 1.04, "t_end": 2.09,           # seconds in the demonstration (means when merged)
         "demonstrations": 1,          # how many demonstrations showed this step
         "goal": {...}}, ...],
      "snaps": [{"connectors": ["rod_1.a", "node_1.c0"], "parts": ["rod_1", "node_1"],
                 "assemblies": [["rod_1"], ["node_1"]],    # the sub-assemblies joined
                 "step": "s12", "t": 11.11, "frame": 998,
                 "derived": false}, ...],               # true: from the connector mechanism (no snap events)
      "unattached": [ ...snaps as above with "step": null... ]
    }

A pose is ``{"position": [x, y, z], "quaternion": [x, y, z, w]}`` (metres,
right-handed z-up, ``w >= 0``), or ``null`` when the recording's poses were
not read. Goals, by ``"type"``:

``reach``   ``{"object"}``: move the free hand to the part.
``take``    ``{"object", "grasp"}``: grasp the part; ``grasp`` is the hand's
            pose in the part's frame.
``move``    ``{"object", "assembly", "pose"}``: carry the part (and the
            sub-assembly it belongs to) to ``pose``, in the world frame.
``place``   as ``move``, and the hand lets go after it: the assembly's end
            pose on the table. ``move``/``place`` carry ``"grasp"`` too when
            no take step came before.
``align``   ``{"objects": [a, b], "pose"}``: two held parts brought
            together; ``pose`` is ``b`` in ``a``'s frame at the end.
``join``    ``{"moved", "reference", "connectors": [moved's, reference's],
            "pose"}``: insert; ``pose`` is the moved part in the reference
            part's frame at the snap.
``release`` ``{}``: open the hand and withdraw.

A merged plan's goals carry the mean pose and ``"<field>_spread"``:
``{"position_m", "angle_deg", "samples"}`` (the largest distance and angle
from the mean over the demonstrations).
"""
from __future__ import annotations

import json

import networkx as nx

__all__ = ["plan_to_dict", "plan_json_text", "PLAN_FORMAT"]

PLAN_FORMAT = "vrdemo-plan"


def _order(G: nx.DiGraph) -> list:
    """The steps in topological order, earlier index first where free."""
    return list(nx.lexicographical_topological_sort(G, key=lambda n: G.nodes[n].get("index", 0)))


def _snap(e: dict, step) -> dict:
    return {"connectors": list(e.get("connectors", [])), "parts": list(e.get("parts", [])),
            "assemblies": [list(a) for a in e.get("assemblies", [])], "step": step,
            "t": e.get("t"), "frame": e.get("frame"), "derived": bool(e.get("derived"))}


def plan_to_dict(G: nx.DiGraph) -> dict:
    """The plan as the JSON document of this module's schema (a dict).

    >>> from vrdemo.reasoner.records import Segment
    >>> from vrdemo.reasoner.taskgraph import build_plan
    >>> d = plan_to_dict(build_plan([Segment("left", "Reach", 0, 9, 0.0, 0.9, object_acted_on="rod")]))
    >>> d["format"], [(s["id"], s["activity"], s["hand"], s["goal"]) for s in d["steps"]]
    ('vrdemo-plan', [('s0', 'Reach', 'left', {'type': 'reach', 'object': 'rod'})])
    """
    steps, snaps = [], []
    for n in _order(G):
        d = G.nodes[n]
        hands = list(d.get("hands", []))
        steps.append({"id": n, "index": int(d.get("index", 0)), "activity": d["activity"],
                      "role": d.get("role", "action"),
                      "hand": d["channel"] if d.get("channel") in hands and len(hands) == 1 else None,
                      "hands": hands, "objects": list(d.get("needs", d.get("objects", []))),
                      "depends_on": sorted((u for u in G.predecessors(n) if G.edges[u, n].get("depends")),
                                           key=lambda u: G.nodes[u].get("index", 0)),
                      "t_start": d.get("t_start"), "t_end": d.get("t_end"),
                      "demonstrations": int(d.get("demonstrations", 1)), "goal": d.get("goal")})
        snaps += [_snap(e, n) for e in d.get("effects", []) if e.get("type") == "snap"]
    return {"format": PLAN_FORMAT, "version": 1, "rec_id": G.graph.get("rec_id", "demo"),
            "demonstrations": int(G.graph.get("demonstrations", 1)), "hands": list(G.graph.get("hands", [])),
            "objects": dict(G.graph.get("object_types", {})), "steps": steps, "snaps": snaps,
            "unattached": [_snap(e, None) for e in G.graph.get("unattached_effects", [])]}


def plan_json_text(G: nx.DiGraph) -> str:
    """:func:`plan_to_dict` as indented JSON text."""
    return json.dumps(plan_to_dict(G), indent=1) + "\n"
