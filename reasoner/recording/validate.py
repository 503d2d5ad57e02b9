"""The careful frame path: one line with :func:`json.loads`, every field checked in Python.

The fast path (:mod:`.fast`) hands a line here whenever it finds anything
wrong with it, and :func:`validate_frame` says precisely what: the field's
dotted path and the reason. It also finds the fields the format does not
know, which the fast decoder then learns to accept.
"""
from __future__ import annotations

import json
from typing import Any

from .errors import BadField
from .names import HeaderNames
from .values import array, mapping, number, quaternion, require, shown, typename, vector

__all__ = ["FRAME_FIELDS", "HAND_FIELDS", "POSE_FIELDS", "validate_frame", "not_json_reason"]

FRAME_FIELDS = ("t", "hands", "objects", "held", "contacts", "connectable", "events", "truth")
HAND_FIELDS = ("pos", "quat", "grip")
POSE_FIELDS = ("pos", "quat")


def not_json_reason(e: Exception) -> str:
    """Why :func:`json.loads` refused a line, in the file's terms (where, not the decoder's words).

    >>> not_json_reason(json.JSONDecodeError("Expecting value", '{"t": ', 6))
    'not valid JSON at column 7'
    """
    if isinstance(e, UnicodeDecodeError):
        return "not valid JSON: not UTF-8 text"
    if isinstance(e, RecursionError):
        return "not valid JSON: nested too deeply to read"
    if isinstance(e, json.JSONDecodeError):
        return f"not valid JSON at column {e.colno}"
    return "not valid JSON"


def validate_frame(raw: bytes, names: HeaderNames) -> tuple[dict, set[str]]:
    """Parse one frame line with :func:`json.loads` and check every field.

    Parameters
    ----------
    raw : bytes
        The line.
    names : HeaderNames
        The header's ids.

    Returns
    -------
    clean : dict
        The frame without its unknown fields (numbers as floats).
    unknown : set of str
        The unknown fields' names (``frame.x``, ``frame.hands.*.x``,
        ``frame.objects.*.x``).

    Raises
    ------
    BadField
        At the first problem; ``not_json`` is set when the line is not JSON
        (its reason is :func:`not_json_reason`'s).
    """
    try:
        obj = json.loads(raw)
    except (ValueError, RecursionError) as e:
        raise BadField("", not_json_reason(e), not_json=True) from None
    if not isinstance(obj, dict):
        raise BadField("", f"frame is not a JSON object (got {typename(obj)})")
    unknown = {f"frame.{k}" for k in obj if k not in FRAME_FIELDS}
    clean: dict[str, Any] = {}
    clean["t"] = number(require(obj, "t", "t"), "t")
    hands = mapping(require(obj, "hands", "hands"), "hands")
    for h in hands:
        names.hand_key(h, "hands")
    ch = {}
    for h in names.hands:
        f = f"hands.{h}"
        if h not in hands:
            raise BadField(f, "missing hand")
        hd = mapping(hands[h], f)
        pos = vector(require(hd, "pos", f + ".pos"), 3, f + ".pos")
        quat = quaternion(require(hd, "quat", f + ".quat"), f + ".quat")
        g = require(hd, "grip", f + ".grip")
        if isinstance(g, bool) or not isinstance(g, (int, float)):
            raise BadField(f + ".grip", f"expected 0 or 1, got {typename(g)}")
        if g not in (0, 1):
            raise BadField(f + ".grip", f"expected 0 or 1, got {shown(g)}")
        unknown.update(f"frame.hands.*.{k}" for k in hd if k not in HAND_FIELDS)
        ch[h] = {"pos": pos, "quat": quat, "grip": g}
    clean["hands"] = ch
    objs = obj.get("objects")
    if objs is not None:
        mapping(objs, "objects")
        co = {}
        for o, pose in objs.items():
            f = f"objects.{o}"
            if o not in names.obj_index:
                raise BadField(f, "unknown object (not in the header)")
            mapping(pose, f)
            pos = vector(require(pose, "pos", f + ".pos"), 3, f + ".pos")
            quat = quaternion(require(pose, "quat", f + ".quat"), f + ".quat")
            unknown.update(f"frame.objects.*.{k}" for k in pose if k not in POSE_FIELDS)
            co[o] = {"pos": pos, "quat": quat}
        clean["objects"] = co
    for key, shape, check in (("held", mapping, names.held), ("contacts", array, names.contacts),
                              ("connectable", array, names.connectable), ("events", array, names.events),
                              ("truth", mapping, names.truth)):
        value = obj.get(key)
        if value is not None:
            check(shape(value, key))
            clean[key] = value
    return clean, unknown
