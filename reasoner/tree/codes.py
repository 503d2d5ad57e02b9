"""The integer code of an attribute combination: one definition of the bit layout.

A scope's features (:data:`~vrdemo.reasoner.rules.FEATURES`) are the bits
of a 4-bit code, the first feature the most significant bit (:data:`BIT`);
a bit is 1 where the feature has its value in :data:`TRUE_VALUE`. The
compiled trees are tables indexed by this code. Every function here places
the bits through :data:`BIT`: :func:`code_of` and :func:`values_of` for
attribute values, :func:`hand_code` and :func:`both_code` for the fields of
the attribute records, plain ints and bools (one frame, the streaming
recogniser) as numpy arrays (every frame of a chunk, :func:`frame_codes`).

>>> code_of("hand", {"Moving": "Move", "ObjectInHand": "Null",
...                  "ObjectActedOn": "Something", "HandState": "Open"})
10
>>> hand_code(True, -1, 2, False)
10
"""
from __future__ import annotations

import numpy as np

from ..records import Attributes
from ..rules import FEATURES, Rules

__all__ = ["TRUE_VALUE", "BIT", "code_of", "values_of", "pattern_bits", "hand_code", "both_code", "frame_codes"]

#: The value of each feature that its bit 1 stands for.
TRUE_VALUE = {"Moving": "Move", "ObjectInHand": "Something", "ObjectActedOn": "Something",
              "HandState": "Close", "ObjectDistance": "close", "CollideFlag": "True",
              "ConnectFlag": "True"}

#: Scope -> feature -> its bit in the code (the first feature of FEATURES the most significant).
BIT = {scope: {name: len(feats) - 1 - k for k, name in enumerate(feats)} for scope, feats in FEATURES.items()}

# the bits as constants, for the per-frame functions (they run once a hand a frame)
_MOVING, _IN_HAND, _ACTED_ON, _CLOSED = (BIT["hand"][n] for n in
                                         ("Moving", "ObjectInHand", "ObjectActedOn", "HandState"))
_BOTH_MOVING, _CLOSE, _COLLIDE, _CONNECT = (BIT["both"][n] for n in
                                            ("Moving", "ObjectDistance", "CollideFlag", "ConnectFlag"))


def code_of(scope: str, values: dict[str, str]) -> int:
    """The code of one combination of attribute values (feature name -> value)."""
    code = 0
    for name, bit in BIT[scope].items():
        if values[name] == TRUE_VALUE[name]:
            code |= 1 << bit
    return code


def values_of(scope: str, code: int, rules: Rules) -> dict[str, str]:
    """The attribute values a code stands for (the inverse of :func:`code_of`)."""
    out = {}
    for name, bit in BIT[scope].items():
        true = TRUE_VALUE[name]
        false = next(v for v in rules.attribute(name).values if v != true)
        out[name] = true if (code >> bit) & 1 else false
    return out


def pattern_bits(pattern, names) -> list[int]:
    """What an activity's definition ``pattern`` says of each attribute in ``names``, as a bit.

    1 where it names the attribute's value in :data:`TRUE_VALUE`, 0 where it
    names the other value, -1 where it names none.

    >>> pattern_bits({"Moving": "Move", "HandState": "Open"}, ["Moving", "ObjectInHand", "HandState"])
    [1, -1, 0]
    """
    return [int(pattern[n] == TRUE_VALUE[n]) if n in pattern else -1 for n in names]


def hand_code(moving, in_hand, acted_on, closed):
    """One hand's code from its attribute record fields (scalars or arrays).

    ``in_hand`` and ``acted_on`` are object indices, -1 for none (Null).
    """
    return ((moving << _MOVING) | ((in_hand >= 0) << _IN_HAND) | ((acted_on >= 0) << _ACTED_ON)
            | (closed << _CLOSED))


def both_code(moving, close, collide, connect):
    """The two-hand code from the attribute record's two-hand fields (scalars or arrays)."""
    return (moving << _BOTH_MOVING) | (close << _CLOSE) | (collide << _COLLIDE) | (connect << _CONNECT)


def frame_codes(attrs: Attributes):
    """Integer codes of each frame's attribute combination.

    Returns ``hand`` (n, H) and ``both`` (n,) codes, ``int8``; ``both`` is
    -1 where not both hands hold parts.
    """
    hand = hand_code(attrs.moving, attrs.in_hand, attrs.acted_on, attrs.closed).astype(np.int8)
    both = both_code(attrs.both_moving, attrs.close, attrs.collide, attrs.connect).astype(np.int8)
    both = np.where(attrs.both_valid, both, -1)
    return hand, both

