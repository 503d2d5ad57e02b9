"""One frame in and out of the streaming form, and conversions from and to chunks.

:class:`FrameInput` is what the streaming form takes (:func:`frame_inputs`
makes them from a recording's :class:`~vrdemo.reasoner.records.Chunk`, to
feed a recording to an online recogniser); :class:`FrameAttributes` is what
it gives (:func:`stack_frames` turns a list of them into
:class:`~vrdemo.reasoner.records.Attributes`, as the batch form gives).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..records import Attributes, Chunk

__all__ = ["FrameInput", "FrameAttributes", "frame_inputs", "stack_frames", "empty_attributes"]


@dataclass
class FrameInput:
    """One frame for the streaming form (already validated, z-up, full object poses)."""
    t: float
    hand_pos: np.ndarray           # (H, 3)
    hand_quat: np.ndarray          # (H, 4)
    grip: tuple                    # H ints
    obj_pos: np.ndarray            # (O, 3)
    obj_quat: np.ndarray           # (O, 4)
    held: tuple | None = None
    contacts: frozenset | None = None
    connectable: frozenset | None = None
    events: tuple = ()
    line: int = 0


def frame_inputs(chunk: Chunk) -> list[FrameInput]:
    """The frames of a chunk as the streaming form takes them, in order.

    The pose arrays are views of the chunk's rows.

    >>> import numpy as np
    >>> from vrdemo.reasoner.records import Chunk
    >>> c = Chunk(np.array([2, 3]), np.array([0.0, 0.01]), np.zeros((2, 1, 3)),
    ...           np.tile([0.0, 0.0, 0.0, 1.0], (2, 1, 1)), np.array([[0], [1]], np.int8),
    ...           np.zeros((2, 0, 3)), np.zeros((2, 0, 4)), [None, None], [None, None],
    ...           [None, None], [[], []], [None, None])
    >>> [(f.line, f.t, f.grip) for f in frame_inputs(c)]
    [(2, 0.0, (0,)), (3, 0.01, (1,))]
    """
    return [FrameInput(t, chunk.hand_pos[i], chunk.hand_quat[i], tuple(g), chunk.obj_pos[i],
                       chunk.obj_quat[i], chunk.held[i], chunk.contacts[i], chunk.connectable[i],
                       tuple(chunk.events[i]), line)
            for i, (t, g, line) in enumerate(zip(chunk.t.tolist(), chunk.grip.tolist(),
                                                 chunk.line.tolist()))]


@dataclass(slots=True)
class FrameAttributes:
    """The attributes of one frame, as the streaming form gives them (plain Python values)."""
    line: int
    t: float
    moving: tuple
    in_hand: tuple
    acted_on: tuple
    closed: tuple
    speed: tuple
    angular: tuple
    both_valid: bool = False
    both_moving: bool = False
    close: bool = False
    collide: bool = False
    connect: bool = False
    distance: float = math.nan
    held_given: bool = False
    collide_given: bool = False
    connect_given: bool = False
    edge_speed: tuple = ()
    edge_angular: tuple = ()


def empty_attributes(n: int, H: int) -> Attributes:
    """:class:`~vrdemo.reasoner.records.Attributes` of n frames and H hands: nothing held, no pair."""
    return Attributes(
        line=np.zeros(n, np.int64), t=np.zeros(n), moving=np.zeros((n, H), bool),
        in_hand=np.full((n, H), -1, np.int32), acted_on=np.full((n, H), -1, np.int32),
        closed=np.zeros((n, H), bool), speed=np.zeros((n, H)), angular=np.zeros((n, H)),
        both_valid=np.zeros(n, bool), both_moving=np.zeros(n, bool), close=np.zeros(n, bool),
        collide=np.zeros(n, bool), connect=np.zeros(n, bool), distance=np.full(n, np.nan),
        held_given=np.zeros(n, bool), collide_given=np.zeros(n, bool), connect_given=np.zeros(n, bool),
        edge_speed=np.zeros((n, H)), edge_angular=np.zeros((n, H)))


def stack_frames(frames: list[FrameAttributes]) -> Attributes:
    """One :class:`~vrdemo.reasoner.records.Attributes` of the given frames (as the batch form gives)."""
    n = len(frames)
    H = len(frames[0].moving) if n else 0
    out = empty_attributes(n, H)
    for k, f in enumerate(frames):
        out.line[k], out.t[k] = f.line, f.t
        out.moving[k], out.in_hand[k], out.acted_on[k] = f.moving, f.in_hand, f.acted_on
        out.closed[k], out.speed[k], out.angular[k] = f.closed, f.speed, f.angular
        out.both_valid[k], out.both_moving[k], out.close[k] = f.both_valid, f.both_moving, f.close
        out.collide[k], out.connect[k], out.distance[k] = f.collide, f.connect, f.distance
        out.held_given[k], out.collide_given[k], out.connect_given[k] = f.held_given, f.collide_given, f.connect_given
        out.edge_speed[k], out.edge_angular[k] = f.edge_speed, f.edge_angular
    return out
