"""The map file of ``vrdemo import``: which frames and topics of a bag are the hands, the parts and the grips.

A lab's rig names its tf frames and topics its own way; the map file says
what each is. It is YAML, read with the safe loader and validated here;
every problem is one line, ``RigError("FILE: ENTRY: what")``. The parts'
types, sizes and connectors come from the scene file the map names (a
shipped scene's name, or a path relative to the map file). docs/interop.md
lists every key.

>>> rig = parse_rig({"scene": "truss_small", "table_frame": "table",
...                  "hands": {"left": {"frame": "hand_l", "grip": {"topic": "/grip_l"}}},
...                  "parts": {"rod_1": "tracker_3"}}, "rig.yaml")
>>> rig.hands[0].pose.frame, rig.hands[0].grip.threshold, rig.parts[0].pose.frame, rig.rate_hz
('hand_l', 0.5, 'tracker_3', 90.0)
>>> parse_rig({"scene": "truss_small", "table_frame": "table", "hands": {"left": {"frame": "h"}},
...            "parts": {}}, "rig.yaml")
Traceback (most recent call last):
...
vrdemo.interop.rig.RigError: rig.yaml: hands.left: no grip (give grip: {topic: ...})
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import yaml

from vrdemo.reasoner.errors import VrdemoError
from vrdemo.reasoner.text_files import read_text_file

__all__ = ["RigError", "PoseSource", "GripSource", "HandMap", "PartMap", "Rig", "load_rig", "parse_rig",
           "HAND_NAMES", "DEFAULT_RATE_HZ", "DEFAULT_MAX_GAP", "DEFAULT_THRESHOLD"]

#: The hands a recording can have (docs/recording-format.md).
HAND_NAMES = ("left", "right")
DEFAULT_RATE_HZ = 90.0
DEFAULT_MAX_GAP = 0.1
DEFAULT_THRESHOLD = 0.5
#: The keys of each level of the map file.
TOP_KEYS = ("scene", "table_frame", "rate_hz", "max_gap", "hands", "parts", "source", "task")
HAND_KEYS = ("frame", "topic", "grip")
PART_KEYS = ("frame", "topic")
GRIP_KEYS = ("topic", "joint", "threshold")


class RigError(VrdemoError, ValueError):
    """A map file that cannot be used; the message is one line naming the file and the entry."""


@dataclass(frozen=True)
class PoseSource:
    """Where a hand's or a part's pose comes from: a tf ``frame`` (from /tf and /tf_static), or a
    ``topic`` of geometry_msgs/PoseStamped; ``entry`` is its place in the map (``hands.left``)."""
    entry: str
    frame: str = ""
    topic: str = ""

    @property
    def what(self) -> str:
        """``frame NAME`` or ``topic NAME``, as messages name it."""
        return f"frame {self.frame}" if self.frame else f"topic {self.topic}"


@dataclass(frozen=True)
class GripSource:
    """A hand's grip: a ``topic`` of sensor_msgs/JointState (the ``joint``'s position), std_msgs
    Float32 or Float64 (closed above ``threshold``), or std_msgs/Bool (closed when true)."""
    entry: str
    topic: str
    joint: str = ""
    threshold: float = DEFAULT_THRESHOLD


@dataclass(frozen=True)
class HandMap:
    name: str
    pose: PoseSource
    grip: GripSource


@dataclass(frozen=True)
class PartMap:
    id: str
    pose: PoseSource


@dataclass(frozen=True)
class Rig:
    """A map file, validated: the scene, the table's frame, the hands and parts, the rate and gap limit."""
    path: str
    scene: object                       # vrdemo.sim.scene.Scene: the parts' types, sizes and connectors
    table_frame: str
    hands: tuple[HandMap, ...]
    parts: tuple[PartMap, ...]
    rate_hz: float = DEFAULT_RATE_HZ
    max_gap: float = DEFAULT_MAX_GAP
    source: str = ""
    task: str = ""

    @property
    def pose_topics(self) -> tuple[str, ...]:
        """The PoseStamped topics the map names."""
        return tuple(s.topic for s in self.pose_sources if s.topic)

    @property
    def pose_sources(self) -> tuple[PoseSource, ...]:
        """Every hand's and part's pose source, hands first."""
        return tuple(h.pose for h in self.hands) + tuple(p.pose for p in self.parts)

    def header(self, source: str = "") -> dict:
        """The recording's header (format v1): the map's hands, and its parts as the scene defines them."""
        objects = []
        for pm in self.parts:
            p = self.scene.part(pm.id)
            o = {"id": p.id, "type": p.type, "size": list(p.size)}
            if p.connectors:
                o["connectors"] = [{"id": c.id, "pos": list(c.pos), "forward": list(c.forward),
                                    "up": list(c.up)} for c in p.connectors]
            objects.append(o)
        return {"format": "vr-demonstration", "version": 1, "rate_hz": self.rate_hz, "axes": "z-up",
                "hands": [h.name for h in self.hands], "objects": objects,
                "task": self.task or self.scene.task, "source": self.source or source}


def _fail(path, entry, what):
    raise RigError(f"{path}: {entry}: {what}" if entry else f"{path}: {what}")


def _shown(v) -> str:
    """A YAML value as a message says it, in YAML's words, not Python's: ``"high"``, ``a list of 2``.

    >>> _shown("high"), _shown([1, 2]), _shown({"a": 1}), _shown(None), _shown(True), _shown(0.5)
    ('"high"', 'a list of 2 items', 'a mapping', 'nothing', 'true', '0.5')
    """
    if v is None:
        return "nothing"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return f"{v:g}" if isinstance(v, float) else str(v)
    if isinstance(v, str):
        text = " ".join(v.split()) if v.strip() else v
        return f'"{text}"' if len(text) <= 30 else f'"{text[:27]}..."'
    if isinstance(v, (list, tuple)):
        return f"a list of {len(v)} item{'' if len(v) == 1 else 's'}"
    if isinstance(v, dict):
        return "a mapping"
    return "a value of another kind"


def _kind(v) -> str:
    """What a YAML document is, when it is not a mapping: ``text``, ``a list of 2 items``."""
    if isinstance(v, str):
        return "text"
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return "a number"
    return _shown(v)


def _name(path, entry, v) -> str:
    if not isinstance(v, str) or not v.strip() or v != v.strip():
        _fail(path, entry, f"expected a name (text without spaces at its ends), got {_shown(v)}")
    return v


def _topic(path, entry, v) -> str:
    v = _name(path, entry, v)
    if not v.startswith("/"):
        _fail(path, entry, f"a topic starts with /, got {_shown(v)}")
    return v


def _number(path, entry, v, *, positive: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        _fail(path, entry, f"expected a number, got {_shown(v)}")
    if positive and v <= 0:
        _fail(path, entry, f"must be more than 0, got {v}")
    return float(v)


def _mapping(path, entry, v, keys) -> dict:
    if not isinstance(v, dict):
        _fail(path, entry, f"expected a mapping of {', '.join(keys)}, got {_shown(v)}")
    for k in v:
        if k not in keys:
            _fail(path, f"{entry}.{k}" if entry else str(k), f"unknown key (known: {', '.join(keys)})")
    return v


def _pose_source(path, entry, v, keys) -> PoseSource:
    if isinstance(v, str):                      # shorthand: the tf frame's name
        return PoseSource(entry, frame=_name(path, entry, v))
    d = _mapping(path, entry, v, keys)
    if ("frame" in d) == ("topic" in d):
        _fail(path, entry, "give either frame (a tf frame) or topic (a PoseStamped topic), one of them")
    if "frame" in d:
        return PoseSource(entry, frame=_name(path, f"{entry}.frame", d["frame"]))
    return PoseSource(entry, topic=_topic(path, f"{entry}.topic", d["topic"]))


def _grip(path, entry, v) -> GripSource:
    if isinstance(v, str):                      # shorthand: the topic
        return GripSource(entry, _topic(path, entry, v))
    d = _mapping(path, entry, v, GRIP_KEYS)
    if "topic" not in d:
        _fail(path, entry, "no topic (the grip's JointState, Float32, Float64 or Bool topic)")
    joint = _name(path, f"{entry}.joint", d["joint"]) if "joint" in d else ""
    threshold = _number(path, f"{entry}.threshold", d["threshold"]) if "threshold" in d else DEFAULT_THRESHOLD
    return GripSource(entry, _topic(path, f"{entry}.topic", d["topic"]), joint, threshold)


def _scene(path, base: Path | None, v):
    from vrdemo.sim.scene import SceneError, load_scene, scene_names
    name = _name(path, "scene", v)
    if os.sep in name or "/" in name or name.endswith((".yaml", ".yml")):
        if base is not None and not os.path.isabs(name):
            name = str(base / name)              # a scene file is found beside the map file
        if not Path(name).is_file():
            _fail(path, "scene", f"{name}: no such scene file")
    elif name not in scene_names():
        _fail(path, "scene", f"no shipped scene {name} (shipped: {', '.join(scene_names())}; or give a scene file)")
    try:
        return load_scene(name)
    except SceneError as e:
        _fail(path, "scene", str(e))


def parse_rig(doc, path: str = "map", base: Path | None = None) -> Rig:
    """A map file's YAML document as a :class:`Rig` (``path`` names it in errors; ``base``: the
    folder a scene file's relative path starts from)."""
    if not isinstance(doc, dict):
        _fail(path, "", f"not a map file; a map file is a YAML mapping that names the scene, the table's frame, "
                        f"the hands and the parts (docs/interop.md), and this one is {_kind(doc)}")
    d = _mapping(path, "", doc, TOP_KEYS)
    for k in ("scene", "table_frame", "hands"):
        if k not in d:
            _fail(path, k, "missing")
    scene = _scene(path, base, d["scene"])
    table = _name(path, "table_frame", d["table_frame"])
    rate = _number(path, "rate_hz", d["rate_hz"], positive=True) if "rate_hz" in d else DEFAULT_RATE_HZ
    gap = _number(path, "max_gap", d["max_gap"], positive=True) if "max_gap" in d else DEFAULT_MAX_GAP
    hands_doc = d["hands"]
    if not isinstance(hands_doc, dict) or not hands_doc:
        _fail(path, "hands", f"expected a mapping of {' and/or '.join(HAND_NAMES)}, got {_shown(hands_doc)}")
    hands = []
    for name in hands_doc:
        entry = f"hands.{name}"
        if name not in HAND_NAMES:
            _fail(path, entry, f"a hand is {' or '.join(HAND_NAMES)}")
        v = _mapping(path, entry, hands_doc[name], HAND_KEYS)
        if "grip" not in v:
            _fail(path, entry, "no grip (give grip: {topic: ...})")
        pose = _pose_source(path, entry, {k: x for k, x in v.items() if k != "grip"}, HAND_KEYS)
        hands.append(HandMap(name, pose, _grip(path, f"{entry}.grip", v["grip"])))
    hands.sort(key=lambda h: HAND_NAMES.index(h.name))
    parts_doc = d.get("parts") or {}
    if not isinstance(parts_doc, dict):
        _fail(path, "parts", f"expected a mapping of part id to its frame, got {_shown(parts_doc)}")
    parts = []
    for pid in parts_doc:
        entry = f"parts.{pid}"
        if str(pid) not in scene.ids:
            _fail(path, entry, f"no such part in scene {scene.name} (its parts: {', '.join(scene.ids)})")
        parts.append(PartMap(str(pid), _pose_source(path, entry, parts_doc[pid], PART_KEYS)))
    parts.sort(key=lambda p: scene.ids.index(p.id))     # the scene's order, as vrdemo record writes them
    used: dict = {}
    for s in [h.pose for h in hands] + [p.pose for p in parts]:
        key = s.what
        if key in used:
            _fail(path, s.entry, f"{key} is {used[key]}'s already")
        used[key] = s.entry
    if any(s.frame == table for s in [h.pose for h in hands] + [p.pose for p in parts]):
        _fail(path, "table_frame", f"{table} is a tracked frame too; the table's frame is the one poses are "
                                   f"written in")
    text = {}
    for k in ("source", "task"):
        if k in d:
            if not isinstance(d[k], str):
                _fail(path, k, f"expected text, got {_shown(d[k])}")
            text[k] = d[k]
    return Rig(str(path), scene, table, tuple(hands), tuple(parts), rate, gap, text.get("source", ""),
               text.get("task", ""))


def load_rig(path) -> Rig:
    """Read and validate a map file."""
    text = read_text_file(path, RigError, what="map file")
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        raise RigError(f"{path}: {where}not valid YAML ({getattr(e, 'problem', None) or 'syntax'})") from None
    if doc is None:
        raise RigError(f"{path}: empty file, not a map file (docs/interop.md)")
    return parse_rig(doc, str(path), Path(path).parent)
