"""The fast frame path: msgspec structs built for the header decode frame lines in C.

The header's hands and objects become struct fields, so unknown ids, missing
hands, wrong types and wrong vector lengths are caught by the decoder.
A block of sound lines is decoded as one JSON array and added to the
:class:`~.chunks.Batch` by columns (:meth:`FrameDecoder.add_block`); a line
that is anything but sound goes through :meth:`FrameDecoder.add`, which
asks the careful path (:func:`~.validate.validate_frame`) what is wrong.
Numbers (finite, quaternions not zero, grip 0 or 1) are checked later, per
chunk, by :class:`~.chunks.ChunkBuilder`.
"""
from __future__ import annotations

import itertools
import re
from typing import Any

import msgspec

from ..records import Header, ReadReport
from .chunks import Batch
from .errors import BadField
from .names import HeaderNames
from .validate import validate_frame

__all__ = ["build_decoders", "field_decoders", "cached", "FrameDecoder"]

_CACHE_MAX = 4096
_WS = b" \t\r\n"
_chain = itertools.chain.from_iterable
_astuple = msgspec.structs.astuple
_UNSET = msgspec.UNSET


def _struct(name: str, fields, extra=(), *, frozen: bool = False, keyed: bool = False):
    """A msgspec Struct type for a JSON object.

    ``fields`` are ``(json name, type[, default])`` in order. The struct's
    attributes carry the JSON names, except with ``keyed`` (the names are a
    header's object ids, which need not be identifiers): then ``k0``,
    ``k1``, ... in order, read by position. ``extra`` names unknown fields
    to accept, unread (raw JSON), as attributes ``x0``, ``x1``, ...
    """
    attrs, rename = [], {}
    for i, (json_name, *rest) in enumerate(fields):
        attr = f"k{i}" if keyed else json_name
        attrs.append((attr, *rest))
        rename[attr] = json_name
    for i, json_name in enumerate(sorted(extra)):
        attrs.append((f"x{i}", msgspec.Raw, None))
        rename[f"x{i}"] = json_name
    return msgspec.defstruct(name, attrs, rename=rename, forbid_unknown_fields=True, gc=False,
                             frozen=frozen)


def build_decoders(names: HeaderNames, extra_frame=(), extra_hand=(), extra_pose=()):
    """The decoders of one frame line and of a block of lines (a JSON array of frames).

    Parameters
    ----------
    names : HeaderNames
    extra_frame, extra_hand, extra_pose : iterable of str
        Unknown fields to accept in a frame, a hand and an object pose.

    Returns
    -------
    line, block : msgspec.json.Decoder
        ``line`` gives a frame's ``objects`` as a struct of the header's
        objects (read by position; a left-out object is ``UNSET``) and its
        ``held``/``truth`` as dicts; ``block`` gives a list of frames whose
        ``objects`` are dicts and whose ``held``, ``contacts``,
        ``connectable`` and ``truth`` are hashable (frozen structs, tuples).
    """
    V3 = tuple[float, float, float]
    V4 = tuple[float, float, float, float]
    Hand = _struct("Hand", [("pos", V3), ("quat", V4), ("grip", float)], extra_hand)
    Pose = _struct("Pose", [("pos", V3), ("quat", V4)], extra_pose)
    Hands = _struct("Hands", [(h, Hand) for h in names.hands])
    Objects = _struct("Objects", [(o, Pose | msgspec.UnsetType, _UNSET) for o in names.obj_ids],
                      keyed=True)

    line = _struct("Frame", [
        ("t", float),
        ("hands", Hands),
        ("objects", Objects | None, None),
        ("held", dict[str, str | None] | None, None),
        ("contacts", list[tuple[str, str]] | None, None),
        ("connectable", list[tuple[str, str]] | None, None),
        ("events", list[dict[str, Any]] | None, None),
        ("truth", dict[str, str | None] | None, None),
    ], extra_frame)
    # A block decodes objects as a dict, which costs only the objects a line
    # gives (ids are checked while the columns are built), and the fields that
    # repeat from frame to frame as hashable values (frozen structs, tuples),
    # so that each frame's converted value is one dictionary lookup.
    Held, Pairs, Truth = _field_types(names)
    block = _struct("Frame", [
        ("t", float),
        ("hands", Hands),
        ("objects", dict[str, Pose] | None, None),
        ("held", Held | None, None),
        ("contacts", Pairs | None, None),
        ("connectable", Pairs | None, None),
        ("events", list[dict[str, Any]] | None, None),
        ("truth", Truth | None, None),
    ], extra_frame)
    return msgspec.json.Decoder(line), msgspec.json.Decoder(list[block])


def _field_types(names: HeaderNames):
    """The block decoder's types of ``held``, ``contacts``/``connectable`` and ``truth``."""
    Held = _struct("Held", [(h, str | None, None) for h in names.hands], frozen=True)
    Truth = _struct("Truth", [(k, str | None | msgspec.UnsetType, _UNSET) for k in (*names.hands, "both")],
                    frozen=True)
    return Held, tuple[tuple[str, str], ...], Truth


def field_decoders(names: HeaderNames) -> dict[str, msgspec.json.Decoder]:
    """Decoders of one value of ``held``, ``contacts``, ``connectable``, ``events`` and ``truth``,
    of the types the block decoder gives them (so that both read a value alike)."""
    Held, Pairs, Truth = _field_types(names)
    return {"held": msgspec.json.Decoder(Held), "contacts": msgspec.json.Decoder(Pairs),
            "connectable": msgspec.json.Decoder(Pairs), "events": msgspec.json.Decoder(list[dict[str, Any]]),
            "truth": msgspec.json.Decoder(Truth)}


_MISS = object()
_AT = re.compile(r" - at `\$([^`]*)`$")


def _undecodable(e: Exception) -> BadField:
    """A line the careful path found sound but the decoder refuses, said without the decoder's words.

    The field is the decoder's path up to its first unnamed part (a key or an index).

    >>> b = _undecodable(msgspec.ValidationError("Expected `str`, got `int` - at `$.truth[...]`"))
    >>> b.field, b.reason
    ('truth', 'a value the format does not allow here (docs/recording-format.md)')
    """
    m = _AT.search(str(e))
    field = m.group(1).split("[")[0].lstrip(".") if m else ""
    if field:
        return BadField(field, "a value the format does not allow here (docs/recording-format.md)")
    return BadField("", "cannot read this frame: it holds a value the format does not allow "
                        "(docs/recording-format.md)")


def _column(values: list, cache: dict, convert) -> list:
    """``convert`` of every value (None stays None), each distinct (hashable) value converted once."""
    get = cache.get
    out = [None if v is None else get(v, _MISS) for v in values]
    if _MISS in out:
        for k, r in enumerate(out):
            if r is _MISS:
                out[k] = cached(cache, values[k], convert, values[k])
    return out


def cached(cache: dict, key, convert, value=_MISS):
    """``convert(value)`` (``value``: ``key`` unless given), remembered by ``key``: frames repeat
    the same few held/contact sets. ``convert`` never gives None."""
    v = cache.get(key)
    if v is None:
        v = convert(key if value is _MISS else value)
        if len(cache) > _CACHE_MAX:
            cache.clear()
        cache[key] = v
    return v


class FrameDecoder:
    """Decodes frame lines into a :class:`~.chunks.Batch` (one pass over a recording).

    Parameters
    ----------
    header : Header
    names : HeaderNames
        The ids of ``header``, which check and convert each frame's references.
    report : ReadReport
        Unknown fields found are added to ``report.unknown_fields``.
    """

    def __init__(self, header: Header, names: HeaderNames, report: ReadReport):
        self.names = names
        self.report = report
        self.O = len(header.objects)
        self.extra = {"frame": set(), "hand": set(), "pose": set()}
        self.decode, self.decode_block = (d.decode for d in build_decoders(names))
        self.held_cache: dict = {}
        self.contacts_cache: dict = {}
        self.conn_cache: dict = {}
        self.truth_cache: dict = {}
        self.held_block_cache: dict = {}
        self.truth_block_cache: dict = {}
        keys = (*header.hands, "both")
        self._held_of = lambda s: names.held(dict(zip(header.hands, _astuple(s))))
        self._truth_of = lambda s: names.truth({k: v for k, v in zip(keys, _astuple(s)) if v is not _UNSET})

    def add(self, b: Batch, line: int, raw: bytes) -> BadField | None:
        """Decode one frame line into the batch; return the problem if any."""
        try:
            fr = self.decode(raw)
        except (msgspec.DecodeError, msgspec.ValidationError) as e:
            try:
                clean, unknown = validate_frame(raw, self.names)
            except BadField as bad:
                return bad
            if not unknown:
                return _undecodable(e)
            self._learn(unknown)
            try:
                fr = self.decode(msgspec.json.encode(clean))
            except (msgspec.DecodeError, msgspec.ValidationError) as e2:
                return _undecodable(e2)
        names = self.names
        try:
            held = fr.held
            if held is not None:
                held = cached(self.held_cache, tuple(held.items()), names.held, held)
            contacts = fr.contacts
            if contacts is not None:
                contacts = cached(self.contacts_cache, tuple(contacts), names.contacts, contacts)
            conn = fr.connectable
            if conn is not None:
                conn = cached(self.conn_cache, tuple(conn), names.connectable, conn)
            events = fr.events
            if events:
                names.events(events)
            truth = fr.truth
            if truth is not None:
                cached(self.truth_cache, tuple(truth.items()), names.truth, truth)
        except BadField as e:
            return e
        hl = _astuple(fr.hands)
        objs = fr.objects
        row = len(b.t)
        if objs is not None:
            ol = _astuple(objs)
            if _UNSET in ol:
                present = [i for i, p in enumerate(ol) if p is not _UNSET]
                base = row * self.O
                b.cells.extend([base + i for i in present])
                b.cell_pos.extend(_chain([ol[i].pos for i in present]))
                b.cell_quat.extend(_chain([ol[i].quat for i in present]))
            else:
                b.full_rows.append(row)
                b.full_pos.extend(_chain([p.pos for p in ol]))
                b.full_quat.extend(_chain([p.quat for p in ol]))
        elif not self.O:
            b.full_rows.append(row)
        b.lines.append(line)
        b.raw.append(raw)
        b.t.append(fr.t)
        b.hpos.extend(_chain([h.pos for h in hl]))
        b.hquat.extend(_chain([h.quat for h in hl]))
        b.grip.extend([h.grip for h in hl])
        b.held.append(held)
        b.contacts.append(contacts)
        b.connectable.append(conn)
        b.events.append(events if events is not None else [])
        b.truth.append(truth)
        return None

    def add_block(self, b: Batch, lines: list[int], raws: list[bytes]) -> bool:
        """Decode a block of lines as one JSON array and add it to the batch by columns.

        False, with the batch untouched, when any line of the block needs the
        line-by-line path: it does not decode, names an unknown object or
        hand, or has a field the header does not allow. That path then finds
        the line and says what is wrong with it.
        """
        # joined by commas, lines lose their bounds: a line holding two frames,
        # or a frame split over two lines, would still decode. So every line
        # must be one object, and the block must give one frame per line.
        for r in raws:
            if not (r[:1] == b"{" or r.lstrip(_WS)[:1] == b"{") or not (
                    r[-2:] == b"}\n" or r.rstrip(_WS)[-1:] == b"}"):
                return False
        try:
            frames = self.decode_block(b"[" + b",".join(raws) + b"]")
        except (msgspec.DecodeError, msgspec.ValidationError):
            return False
        if len(frames) != len(raws):
            return False
        names, O = self.names, self.O
        try:
            held = _column([f.held for f in frames], self.held_block_cache, self._held_of)
            contacts = _column([f.contacts for f in frames], self.contacts_cache, names.contacts)
            conn = _column([f.connectable for f in frames], self.conn_cache, names.connectable)
            truth = _column([f.truth for f in frames], self.truth_block_cache, self._truth_of)
            events = [f.events or [] for f in frames]
            for ev in events:
                if ev:
                    names.events(ev)
        except BadField:
            return False
        oidx, ids = names.obj_index, names.obj_ids
        full_rows, full = [], []
        cells, cell_poses = [], []
        try:
            for row, f in enumerate(frames, len(b.t)):
                objs = f.objects
                if objs is None:
                    if not O:
                        full_rows.append(row)
                elif len(objs) == O and tuple(objs) == ids:
                    full_rows.append(row)
                    full += objs.values()
                else:
                    base = row * O
                    cells += [base + oidx[o] for o in objs]
                    cell_poses += objs.values()
        except KeyError:            # an object the header does not declare
            return False
        b.full_rows += full_rows
        b.cells += cells
        hands = [h for f in frames for h in _astuple(f.hands)]
        b.lines += lines
        b.raw += raws
        b.t += [f.t for f in frames]
        b.hpos += _chain([h.pos for h in hands])
        b.hquat += _chain([h.quat for h in hands])
        b.grip += [h.grip for h in hands]
        b.full_pos += _chain([p.pos for p in full])
        b.full_quat += _chain([p.quat for p in full])
        b.cell_pos += _chain([p.pos for p in cell_poses])
        b.cell_quat += _chain([p.quat for p in cell_poses])
        b.held += held
        b.contacts += contacts
        b.connectable += conn
        b.events += events
        b.truth += truth
        return True

    def _learn(self, unknown: set[str]):
        """Record unknown fields and let the decoders accept them from now on."""
        self.report.unknown_fields |= unknown
        changed = False
        for u in unknown:
            level, name = {"frame.hands.*.": "hand", "frame.objects.*.": "pose"}, u.rsplit(".", 1)[-1]
            kind = "frame"
            for prefix, k in level.items():
                if u.startswith(prefix):
                    kind = k
            if name not in self.extra[kind]:
                self.extra[kind].add(name)
                changed = True
        if changed:
            self.decode, self.decode_block = (d.decode for d in build_decoders(
                self.names, self.extra["frame"], self.extra["hand"], self.extra["pose"]))
