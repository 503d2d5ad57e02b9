"""The ids a header declares, and the checks of a frame's references to them.

Both frame paths (the careful one in :mod:`.validate` and the fast one in
:mod:`.fast`) convert ``held``, ``contacts``, ``connectable``, ``events``
and ``truth`` with :class:`HeaderNames`, so that they agree on what a frame
means and on what is wrong with it.
"""
from __future__ import annotations

from ..records import Header
from .errors import BadField
from .header import HAND_NAMES
from .values import array, mapping, require, shown, string, typename

__all__ = ["HeaderNames"]


class HeaderNames:
    """Lookup tables derived from a header, and conversions that raise :class:`BadField`.

    Parameters
    ----------
    header : Header

    Attributes
    ----------
    hands : tuple of str
        The header's hands, in its order.
    obj_ids : tuple of str
        The header's object ids, in its order.
    obj_index : dict
        Object id to its index.
    """

    def __init__(self, header: Header):
        self.hands = header.hands
        self.hand_set = frozenset(header.hands)
        self.truth_keys = frozenset(header.hands) | {"both"}
        self.obj_ids = tuple(o.id for o in header.objects)
        self.obj_index = {o: i for i, o in enumerate(self.obj_ids)}
        self.conn_index = {f"{o.id}.{c.id}": (i, j)
                           for i, o in enumerate(header.objects)
                           for j, c in enumerate(o.connectors)}

    def hand_key(self, h, field: str):
        """Check that ``h`` (a key under ``field``) is a hand of the header."""
        if h in self.hand_set:
            return
        if h in HAND_NAMES:
            raise BadField(f"{field}.{h}", "hand not declared in the header")
        raise BadField(f"{field}.{h}", "unknown hand")

    def obj(self, o, field: str) -> int:
        """The index of object id ``o``."""
        if not isinstance(o, str):
            raise BadField(field, f"expected an object id, got {typename(o)}")
        i = self.obj_index.get(o)
        if i is None:
            raise BadField(field, f"unknown object {shown(o)} (not in the header)")
        return i

    def conn(self, c, field: str) -> tuple[int, int]:
        """The (object index, connector index) of ``"object.connector"``."""
        if not isinstance(c, str):
            raise BadField(field, f'expected "object.connector", got {typename(c)}')
        r = self.conn_index.get(c)
        if r is None:
            if "." not in c:
                raise BadField(field, f'malformed connector {shown(c)} (expected "object.connector")')
            o = c.split(".", 1)[0]
            if o not in self.obj_index:
                raise BadField(field, f"unknown object {shown(o)} in connector {shown(c)}")
            raise BadField(field, f"unknown connector {shown(c)}")
        return r

    def held(self, held: dict) -> tuple:
        """``held`` as the object index each hand holds (-1: nothing), in header hand order."""
        for h in held:
            self.hand_key(h, "held")
        out = []
        for h in self.hands:
            v = held.get(h)
            out.append(-1 if v is None else self.obj(v, f"held.{h}"))
        return tuple(out)

    def _pairs(self, pairs, field: str, parse, what: str) -> frozenset:
        """Unordered pairs of distinct ids, each parsed by ``parse`` (object or connector)."""
        out = set()
        for k, pair in enumerate(pairs):
            f = f"{field}[{k}]"
            if not isinstance(pair, (list, tuple)) or len(pair) != 2:
                raise BadField(f, f"expected a pair of {what}")
            a = parse(pair[0], f + "[0]")
            b = parse(pair[1], f + "[1]")
            if a == b:
                raise BadField(f, f"{shown(pair[0])} paired with itself")
            out.add((a, b) if a < b else (b, a))
        return frozenset(out)

    def contacts(self, contacts) -> frozenset:
        """``contacts`` as a set of (lower, higher) object index pairs."""
        return self._pairs(contacts, "contacts", self.obj, "object ids")

    def connectable(self, pairs) -> frozenset:
        """``connectable`` as a set of ordered pairs of (object, connector) indices."""
        return self._pairs(pairs, "connectable", self.conn, '"object.connector" strings')

    def events(self, events) -> list:
        """Check ``events`` (a snap names two known connectors); returned as given."""
        for k, ev in enumerate(events):
            f = f"events[{k}]"
            mapping(ev, f)
            string(require(ev, "type", f + ".type"), f + ".type")
            if ev["type"] == "snap":
                cs = array(require(ev, "connectors", f + ".connectors"), f + ".connectors")
                if len(cs) != 2:
                    raise BadField(f + ".connectors", f"expected 2 connectors, got {len(cs)}")
                for m, c in enumerate(cs):
                    self.conn(c, f"{f}.connectors[{m}]")
        return events

    def truth(self, truth: dict) -> dict:
        """Check ``truth`` (keys: the header's hands and ``"both"``); returned as given."""
        for k, v in truth.items():
            if k not in self.truth_keys:
                if k in HAND_NAMES:
                    raise BadField(f"truth.{k}", "hand not declared in the header")
                raise BadField(f"truth.{k}", 'unknown key (expected a hand of the header or "both")')
            if v is not None and not isinstance(v, str):
                raise BadField(f"truth.{k}", f"expected an activity name or null, got {typename(v)}")
        return truth
