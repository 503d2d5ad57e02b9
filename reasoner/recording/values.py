"""Checks of single decoded JSON values, for the header and the careful frame path.

Each check returns the value (as Python numbers or tuples) or raises
:class:`~.errors.BadField` naming the field and saying what is wrong.
"""
from __future__ import annotations

import json
import math

from .errors import BadField

__all__ = ["QUAT_EPS", "AXIS_EPS", "typename", "shown", "number", "vector", "quaternion", "string",
           "mapping", "array", "require", "unit"]

QUAT_EPS = 1e-6          # a quaternion shorter than this is "zero"
AXIS_EPS = 1e-9          # a connector axis shorter than this is "zero"


def typename(x) -> str:
    """How a JSON value's type is named in messages (``"an array"``, ``"null"``)."""
    if x is None:
        return "null"
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, (int, float)):
        return "a number"
    if isinstance(x, str):
        return "a string"
    if isinstance(x, list):
        return "an array"
    if isinstance(x, dict):
        return "an object"
    return type(x).__name__


def shown(x) -> str:
    """A JSON value as a file writes it, on one line and short (``"rod_1"``, ``null``, ``[1, 2]``).

    >>> shown("z-up"), shown(None), shown(True), shown({"a": 1})
    ('"z-up"', 'null', 'true', '{"a": 1}')
    """
    try:
        s = json.dumps(x, ensure_ascii=False)
    except (TypeError, ValueError):
        s = str(x)
    if not s.isprintable():
        s = s.encode("unicode_escape").decode("ascii")
    return s if len(s) <= 40 else s[:37] + "..."


def number(x, field: str) -> float:
    """A finite number (not a bool) as a float."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise BadField(field, f"expected a number, got {typename(x)}")
    try:
        v = float(x)
    except OverflowError:
        raise BadField(field, "infinite value") from None
    if v != v:
        raise BadField(field, "NaN value")
    if v in (math.inf, -math.inf):
        raise BadField(field, "infinite value")
    return v


def vector(x, n: int, field: str) -> tuple:
    """An array of ``n`` finite numbers as a tuple of floats."""
    if not isinstance(x, list):
        raise BadField(field, f"expected an array of {n} numbers, got {typename(x)}")
    if len(x) != n:
        raise BadField(field, f"expected {n} numbers, got {len(x)}")
    return tuple(number(v, f"{field}[{i}]") for i, v in enumerate(x))


def quaternion(x, field: str) -> tuple:
    """Four finite numbers, not all (nearly) zero; not normalised."""
    q = vector(x, 4, field)
    if math.sqrt(sum(v * v for v in q)) < QUAT_EPS:
        raise BadField(field, "zero quaternion")
    return q


def string(x, field: str) -> str:
    """A string."""
    if not isinstance(x, str):
        raise BadField(field, f"expected a string, got {typename(x)}")
    return x


def mapping(x, field: str) -> dict:
    """A JSON object."""
    if not isinstance(x, dict):
        raise BadField(field, f"expected an object, got {typename(x)}")
    return x


def array(x, field: str) -> list:
    """A JSON array."""
    if not isinstance(x, list):
        raise BadField(field, f"expected an array, got {typename(x)}")
    return x


def require(d: dict, key: str, field: str):
    """``d[key]``, or a "missing field" error at ``field``."""
    if key not in d:
        raise BadField(field, "missing field")
    return d[key]


def unit(v: tuple, field: str) -> tuple:
    """``v`` scaled to unit length (a zero vector is an error)."""
    n = math.sqrt(sum(c * c for c in v))
    if n < AXIS_EPS:
        raise BadField(field, "zero vector")
    return tuple(c / n for c in v)
