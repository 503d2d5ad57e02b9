"""The header line: format, version, rate, axes, hands, objects and their connectors.

:func:`parse_header` checks a decoded header line against the format and
builds the :class:`~vrdemo.reasoner.records.Header` the frames are read
with; in Unity axes the connector geometry and box sizes are converted to
z-up here, once.
"""
from __future__ import annotations

import re

from ..geometry import unity_to_flu
from ..records import Connector, Header, ObjectSpec, ReadReport
from .errors import BadField, RecordingError
from .values import array, mapping, number, require, shown, string, typename, unit, vector

__all__ = ["FORMAT", "VERSION", "HAND_NAMES", "AXES", "parse_header"]

FORMAT = "vr-demonstration"
VERSION = 1
HAND_NAMES = ("left", "right")
AXES = ("z-up", "unity")
_ID_RE = re.compile(r"[A-Za-z0-9_-]+\Z")
_ORTHO_TOL = 1e-3         # |forward . up| allowed after normalisation

_HEADER_FIELDS = {"format", "version", "rate_hz", "axes", "hands", "objects", "task", "source"}
_OBJECT_FIELDS = {"id", "type", "size", "connectors"}
_CONNECTOR_FIELDS = {"id", "pos", "forward", "up"}


def parse_header(obj, line: int = 1, *, path: str = "<input>",
                 report: ReadReport | None = None) -> Header:
    """Validate a decoded header line and build a :class:`Header`.

    Parameters
    ----------
    obj : dict
        The header line as decoded by :func:`json.loads`.
    line : int
        Its line number, for messages.
    path : str
        The file name, for messages.
    report : ReadReport, optional
        Unknown fields are added to ``report.unknown_fields`` (as
        ``header.<name>``, ``header.objects[].<name>``,
        ``header.objects[].connectors[].<name>``).

    Returns
    -------
    Header
        With connector geometry (and box sizes) converted to z-up axes when
        ``axes`` is ``"unity"``; unknown top-level fields go to ``extra``.

    Raises
    ------
    RecordingError
        On any break of the header part of the format.
    """
    try:
        return _parse_header(obj, report)
    except BadField as e:
        raise RecordingError(path, line, e.field, e.reason) from None


def _parse_header(obj, report) -> Header:
    unknown: set[str] = set()
    if not isinstance(obj, dict):
        raise BadField("", f"header is not a JSON object (got {typename(obj)})")
    if "format" not in obj:
        raise BadField("format", "missing field (is this a vr-demonstration recording?)")
    if obj["format"] != FORMAT:
        raise BadField("format", f"expected {shown(FORMAT)}, got {shown(obj['format'])}")
    version = require(obj, "version", "version")
    if isinstance(version, bool) or not isinstance(version, int) or version != VERSION:
        raise BadField("version", f"unsupported version {shown(version)} (this vrdemo reads version {VERSION})")
    rate = number(require(obj, "rate_hz", "rate_hz"), "rate_hz")
    if rate <= 0:
        raise BadField("rate_hz", f"must be positive, got {rate:g}")
    axes = obj.get("axes", "z-up")
    if axes not in AXES:
        raise BadField("axes", f'expected "z-up" or "unity", got {shown(axes)}')
    hands = _hands(require(obj, "hands", "hands"))
    objects = []
    seen: set[str] = set()
    for i, o in enumerate(array(require(obj, "objects", "objects"), "objects")):
        objects.append(_object(o, f"objects[{i}]", seen, axes == "unity", unknown))

    task = obj.get("task", "")
    task = "" if task is None else string(task, "task")
    source = obj.get("source", "")
    source = "" if source is None else string(source, "source")
    extra = {k: v for k, v in obj.items() if k not in _HEADER_FIELDS}
    unknown.update(f"header.{k}" for k in extra)
    if report is not None:
        report.unknown_fields |= unknown
    return Header(rate_hz=rate, hands=tuple(hands), objects=tuple(objects), axes=axes,
                  task=task, source=source, extra=extra)


def _hands(hands) -> list:
    hands = array(hands, "hands")
    if not 1 <= len(hands) <= 2:
        raise BadField("hands", f"expected one or two hands, got {len(hands)}")
    for i, h in enumerate(hands):
        if h not in HAND_NAMES:
            raise BadField(f"hands[{i}]", f'expected "left" or "right", got {shown(h)}')
    if len(set(hands)) != len(hands):
        raise BadField("hands", "duplicate hand")
    return hands


def _new_id(d, f: str, kind: str, seen: set, where: str = "") -> str:
    """The ``id`` of the JSON object ``d`` (at ``f``): well formed and not in ``seen`` (then added)."""
    mapping(d, f)
    i = string(require(d, "id", f + ".id"), f + ".id")
    if not _ID_RE.match(i):
        raise BadField(f + ".id", f"malformed {kind} id {shown(i)} (allowed: A-Z a-z 0-9 _ -)")
    if i in seen:
        raise BadField(f + ".id", f"duplicate {kind} id {shown(i)}{where}")
    seen.add(i)
    return i


def _object(o, f: str, seen: set, unity: bool, unknown: set) -> ObjectSpec:
    """One entry of ``objects`` (at ``f``), its id not in ``seen`` (and added to it)."""
    oid = _new_id(o, f, "object", seen)
    otype = string(require(o, "type", f + ".type"), f + ".type")
    if not otype:
        raise BadField(f + ".type", "empty type")
    size = o.get("size")
    if size is not None:
        size = vector(size, 3, f + ".size")
        if any(s < 0 for s in size):
            raise BadField(f + ".size", "negative extent")
        if unity:
            size = tuple(unity_to_flu(size, extents=True).tolist())
    conns = []
    cseen: set[str] = set()
    for j, c in enumerate(array(o.get("connectors", []), f + ".connectors")):
        cf = f"{f}.connectors[{j}]"
        cid = _new_id(c, cf, "connector", cseen, f" in object {shown(oid)}")
        pos = vector(require(c, "pos", cf + ".pos"), 3, cf + ".pos")
        fwd = unit(vector(require(c, "forward", cf + ".forward"), 3, cf + ".forward"), cf + ".forward")
        up = unit(vector(require(c, "up", cf + ".up"), 3, cf + ".up"), cf + ".up")
        if abs(sum(a * b for a, b in zip(fwd, up))) > _ORTHO_TOL:
            raise BadField(cf + ".up", "not perpendicular to forward")
        if unity:
            pos, fwd, up = (tuple(unity_to_flu(v).tolist()) for v in (pos, fwd, up))
        conns.append(Connector(cid, pos, fwd, up))
        unknown.update(f"header.objects[].connectors[].{k}" for k in c if k not in _CONNECTOR_FIELDS)
    unknown.update(f"header.objects[].{k}" for k in o if k not in _OBJECT_FIELDS)
    return ObjectSpec(oid, otype, size, tuple(conns))
