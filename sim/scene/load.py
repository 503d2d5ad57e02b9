"""Scene files: YAML read with the safe loader and validated.

A scene is a YAML file (``sim/scenes/*.yaml``, or any path); every problem is
one line, ``SceneError("FILE: ENTRY: what")``. The records it builds are in
:mod:`.spec`.
"""
from __future__ import annotations

import math
import os
import re
from pathlib import Path

import yaml

from ...reasoner.errors import VrdemoError
from ...reasoner.records import Connector
from .spec import CONNECTOR_KINDS, MATCHES, PartSpec, Scene, Step, Table

__all__ = ["SceneError", "load_scene", "scene_path", "scene_names", "SCENES_DIR"]

#: The shipped scenes (``truss``, ``truss_small``, ``screw``, ...).
SCENES_DIR = Path(__file__).parent.parent / "scenes"
_ID = re.compile(r"^[A-Za-z0-9_-]+$")


class SceneError(VrdemoError, ValueError):
    """A scene file that cannot be used; the message is one line naming file and entry."""


def scene_names() -> list[str]:
    """Names of the shipped scenes, sorted."""
    return sorted(p.stem for p in SCENES_DIR.glob("*.yaml"))


def scene_path(name_or_path: str | os.PathLike) -> Path:
    """A scene by name (``truss``) from ``sim/scenes`` or by file path."""
    s = str(name_or_path)
    if os.sep in s or s.endswith((".yaml", ".yml")):
        return Path(s)
    return SCENES_DIR / f"{s}.yaml"


def _vec(path, entry, v, n, what="numbers"):
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise SceneError(f"{path}: {entry}: expected a list of {n} {what}, got {v!r}")
    out = []
    for x in v:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise SceneError(f"{path}: {entry}: not a finite number: {x!r}")
        out.append(float(x))
    return tuple(out)


def _unit(path, entry, v):
    t = _vec(path, entry, v, 3)
    n = math.sqrt(sum(x * x for x in t))
    if n < 1e-9:
        raise SceneError(f"{path}: {entry}: zero vector")
    return tuple(x / n for x in t)


def _quat_from(path, entry, d):
    if "quat" in d:
        q = _vec(path, f"{entry}.quat", d["quat"], 4)
        n = math.sqrt(sum(x * x for x in q))
        if n < 1e-9:
            raise SceneError(f"{path}: {entry}.quat: zero quaternion")
        return tuple(x / n for x in q)
    r, p, y = (math.radians(a) for a in _vec(path, f"{entry}.rpy_deg", d.get("rpy_deg", [0, 0, 0]), 3))
    # z-y-x (yaw, pitch, roll) as in PyBullet's getQuaternionFromEuler
    cr, sr = math.cos(r / 2), math.sin(r / 2)
    cp, sp = math.cos(p / 2), math.sin(p / 2)
    cy, sy = math.cos(y / 2), math.sin(y / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def _connector(path, entry, c):
    if not isinstance(c, dict):
        raise SceneError(f"{path}: {entry}: expected a mapping")
    for k in ("id", "pos", "forward", "up"):
        if k not in c:
            raise SceneError(f"{path}: {entry}: missing '{k}'")
    cid = str(c["id"])
    if not _ID.match(cid):
        raise SceneError(f"{path}: {entry}.id: bad id {cid!r}")
    fwd = _unit(path, f"{entry}.forward", c["forward"])
    up = _unit(path, f"{entry}.up", c["up"])
    if abs(sum(a * b for a, b in zip(fwd, up))) > 1e-6:
        raise SceneError(f"{path}: {entry}: 'up' must be perpendicular to 'forward'")
    kind = str(c.get("kind", "pin"))
    if kind not in CONNECTOR_KINDS:
        raise SceneError(f"{path}: {entry}.kind: unknown kind {kind!r}")
    return Connector(cid, _vec(path, f"{entry}.pos", c["pos"], 3), fwd, up, kind)


def load_scene(name_or_path: str | os.PathLike) -> Scene:
    """Read and validate a scene file (by name or path)."""
    path = scene_path(name_or_path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise SceneError(f"{path}: cannot read: {e.strerror or e}") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "yaml"
        raise SceneError(f"{path}: {where}: not valid YAML: {getattr(e, 'problem', e)}") from None
    if not isinstance(doc, dict):
        raise SceneError(f"{path}: top level: expected a mapping")
    known = {"name", "task", "table", "types", "objects", "steps", "person_x", "meet_height",
             "ccc_size"}
    for k in doc:
        if k not in known:
            raise SceneError(f"{path}: {k}: unknown entry")
    tab = doc.get("table", {}) or {}
    if not isinstance(tab, dict):
        raise SceneError(f"{path}: table: expected a mapping")
    table = Table(_vec(path, "table.centre", tab.get("centre", [0, 0]), 2),
                  _vec(path, "table.size", tab.get("size", [1.2, 0.8]), 2),
                  _vec(path, "table.top", [tab.get("top", 0.75)], 1)[0])
    types = doc.get("types", {}) or {}
    if not isinstance(types, dict):
        raise SceneError(f"{path}: types: expected a mapping")
    objs = doc.get("objects")
    if not isinstance(objs, list) or not objs:
        raise SceneError(f"{path}: objects: expected a non-empty list")
    parts: list[PartSpec] = []
    seen: set[str] = set()
    for i, o in enumerate(objs):
        entry = f"objects[{i}]"
        if not isinstance(o, dict) or "id" not in o:
            raise SceneError(f"{path}: {entry}: expected a mapping with an 'id'")
        oid = str(o["id"])
        entry = f"objects[{i}] ({oid})"
        if not _ID.match(oid):
            raise SceneError(f"{path}: {entry}.id: bad id")
        if oid in seen:
            raise SceneError(f"{path}: {entry}.id: duplicate id")
        seen.add(oid)
        typ = str(o.get("type", ""))
        if not typ:
            raise SceneError(f"{path}: {entry}.type: missing")
        base = types.get(typ, {}) or {}
        if not isinstance(base, dict):
            raise SceneError(f"{path}: types.{typ}: expected a mapping")
        d = {**base, **o}
        if "size" not in d:
            raise SceneError(f"{path}: {entry}.size: missing")
        size = _vec(path, f"{entry}.size", d["size"], 3)
        if min(size) <= 0:
            raise SceneError(f"{path}: {entry}.size: extents must be positive")
        mass = _vec(path, f"{entry}.mass", [d.get("mass", 0.1)], 1)[0]
        if mass <= 0:
            raise SceneError(f"{path}: {entry}.mass: must be positive")
        if "pos" not in d:
            raise SceneError(f"{path}: {entry}.pos: missing")
        conns_raw = d.get("connectors", []) or []
        if not isinstance(conns_raw, list):
            raise SceneError(f"{path}: {entry}.connectors: expected a list")
        conns = tuple(_connector(path, f"{entry}.connectors[{j}]", c) for j, c in enumerate(conns_raw))
        if len({c.id for c in conns}) != len(conns):
            raise SceneError(f"{path}: {entry}.connectors: duplicate connector id")
        color = _vec(path, f"{entry}.color", d.get("color", [0.7, 0.7, 0.7, 1.0]), 4)
        parts.append(PartSpec(oid, typ, size, mass, _vec(path, f"{entry}.pos", d["pos"], 3),
                              _quat_from(path, entry, d), conns, color))
    by_id = {p.id: p for p in parts}

    def ref(entry, s):
        if not isinstance(s, str) or s.count(".") != 1:
            raise SceneError(f"{path}: {entry}: expected 'object.connector', got {s!r}")
        o, c = s.split(".")
        if o not in by_id:
            raise SceneError(f"{path}: {entry}: unknown object {o!r}")
        if c not in {k.id for k in by_id[o].connectors}:
            raise SceneError(f"{path}: {entry}: object {o!r} has no connector {c!r}")
        return by_id[o].connector(c)

    steps = []
    for i, s in enumerate(doc.get("steps", []) or []):
        entry = f"steps[{i}]"
        if not isinstance(s, dict) or len(s) != 1:
            raise SceneError(f"{path}: {entry}: expected one of 'join', 'put_down', 'stack'")
        (kind, val), = s.items()
        if kind == "join":
            if not isinstance(val, dict) or set(val) != {"bring", "onto"}:
                raise SceneError(f"{path}: {entry}.join: expected 'bring' and 'onto'")
            a, b = ref(f"{entry}.join.bring", val["bring"]), ref(f"{entry}.join.onto", val["onto"])
            if (a.kind, b.kind) not in MATCHES:
                raise SceneError(f"{path}: {entry}.join: connectors {val['bring']} and "
                                 f"{val['onto']} do not match ({a.kind}, {b.kind})")
            if val["bring"].split(".")[0] == val["onto"].split(".")[0]:
                raise SceneError(f"{path}: {entry}.join: an object cannot join itself")
            steps.append(Step("join", bring=val["bring"], onto=val["onto"]))
        elif kind == "put_down":
            at = val.get("at") if isinstance(val, dict) else None
            yaw = val.get("yaw_deg", 0.0) if isinstance(val, dict) else 0.0
            steps.append(Step("put_down", at=_vec(path, f"{entry}.put_down.at", at, 2),
                              yaw_deg=_vec(path, f"{entry}.put_down.yaw_deg", [yaw], 1)[0]))
        elif kind == "stack":
            if not isinstance(val, dict) or not set(val) <= {"blocks", "height"} or "blocks" not in val:
                raise SceneError(f"{path}: {entry}.stack: expected 'blocks' (and 'height')")
            blocks = val["blocks"]
            if not isinstance(blocks, list) or len(blocks) < 2 or len(set(map(str, blocks))) != len(blocks):
                raise SceneError(f"{path}: {entry}.stack.blocks: expected a list of 2 or more distinct objects")
            for b in blocks:
                if str(b) not in by_id:
                    raise SceneError(f"{path}: {entry}.stack.blocks: unknown object {b!r}")
            height = val.get("height", len(blocks))
            if isinstance(height, bool) or not isinstance(height, int) or not 2 <= height <= len(blocks):
                raise SceneError(f"{path}: {entry}.stack.height: expected an integer from 2 to {len(blocks)}")
            steps.append(Step("stack", blocks=tuple(str(b) for b in blocks), height=int(height)))
        else:
            raise SceneError(f"{path}: {entry}: unknown step {kind!r}")
    return Scene(name=str(doc.get("name", path.stem)), path=str(path), task=str(doc.get("task", "")),
                 table=table, parts=tuple(parts), steps=tuple(steps),
                 person_x=_vec(path, "person_x", [doc.get("person_x", -0.55)], 1)[0],
                 meet_height=_vec(path, "meet_height", [doc.get("meet_height", 0.40)], 1)[0],
                 ccc_size=_vec(path, "ccc_size", [doc.get("ccc_size", 0.02)], 1)[0])
