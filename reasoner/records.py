"""Plain records shared by the pipeline stages.

A recording is read as a :class:`Header` and a stream of :class:`Chunk` s:
struct-of-arrays blocks of consecutive frames, already validated, converted
to right-handed z-up axes, with left-out object poses carried forward.
Every later stage (attributes, tree, segments, facts) works on these and
never on the raw JSON.

Hands and objects are referred to by index into ``Header.hands`` and
``Header.objects``; ``-1`` means "nothing".
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Connector", "ObjectSpec", "Header", "Chunk", "Skipped", "ReadReport",
           "Attributes", "Segment"]


@dataclass(frozen=True)
class Connector:
    """A connector in its object's own frame (paper section 3.2).

    ``forward`` is the connector's own z axis, ``up`` its own y axis; both are
    unit vectors. ``kind`` says which connectors mate (a ``pin`` into a
    ``hole``); "" when not known (a recording does not carry it).
    """
    id: str
    pos: tuple[float, float, float]
    forward: tuple[float, float, float]
    up: tuple[float, float, float]
    kind: str = ""


@dataclass(frozen=True)
class ObjectSpec:
    id: str
    type: str
    size: tuple[float, float, float] | None = None
    connectors: tuple[Connector, ...] = ()


@dataclass(frozen=True)
class Header:
    """A recording's header: nominal rate, hands, objects (with sizes and connectors), axes, free text."""
    rate_hz: float                     # nominal frames a second (frames may still come unevenly)
    hands: tuple[str, ...]             # "left", "right": one or both
    objects: tuple[ObjectSpec, ...]    # every object that can appear in a frame
    axes: str = "z-up"                 # of the file; the reader has converted Unity's
    task: str = ""                     # free text
    source: str = ""                   # which application or generator wrote it
    extra: dict = field(default_factory=dict, compare=False)     # fields the format does not name


@dataclass
class Chunk:
    """Consecutive frames of one recording, as arrays (n frames, H hands, O objects).

    Optional fields of the format are ``None`` per frame when the recording
    left them out for that frame (the attribute stage then derives them).
    """
    line: np.ndarray          # (n,) int64, line number of each frame in the file (1-based)
    t: np.ndarray             # (n,) float64 seconds, strictly increasing
    hand_pos: np.ndarray      # (n, H, 3) float64, metres, z-up
    hand_quat: np.ndarray     # (n, H, 4) float64, [x, y, z, w], unit length
    grip: np.ndarray          # (n, H) int8, 1 closed, 0 open
    obj_pos: np.ndarray       # (n, O, 3) float64, last known pose carried forward
    obj_quat: np.ndarray      # (n, O, 4) float64
    held: list                # n entries: None, or tuple of H object indices (-1 nothing)
    contacts: list            # n entries: None, or frozenset of (i, j) object index pairs, i < j
    connectable: list         # n entries: None, or frozenset of ((oi, ci), (oj, cj)) pairs, sorted
    events: list              # n entries: list of event dicts as written (may be empty)
    truth: list               # n entries: None, or dict {"left": str|None, "right": ..., "both": ...}

    def __len__(self) -> int:
        return len(self.t)


@dataclass(frozen=True)
class Skipped:
    """A frame the reader skipped (``--skip-bad-frames``): its line and why."""
    line: int
    reason: str


@dataclass
class ReadReport:
    """What the reader did with the input: nothing is dropped silently."""
    path: str
    frames: int = 0                      # frames delivered
    skipped: list[Skipped] = field(default_factory=list)
    truncated: bool = False              # the last line was cut off (and ignored)
    unknown_fields: set[str] = field(default_factory=set)
    complete: bool = False               # the whole input was read


@dataclass
class Attributes:
    """Per-frame attributes of paper tables 1 and 3, as arrays over n frames.

    Per hand (axis 1 follows ``Header.hands``): Moving, ObjectInHand,
    ObjectActedOn, HandState. For two hands: ObjectDistance, Collide-flag,
    Connect-flag, defined only on frames where both hands hold an object
    (``both_valid``); elsewhere they are False. HandState is always the
    recording's grip; Moving, ObjectActedOn and ObjectDistance are always
    derived; ObjectInHand, the Collide-flag and the Connect-flag are the
    recording's where it gives them (``held_given``, ``collide_given``,
    ``connect_given``) and derived elsewhere. No later stage changes them.
    """
    line: np.ndarray          # (n,) int64
    t: np.ndarray             # (n,) float64
    moving: np.ndarray        # (n, H) bool
    in_hand: np.ndarray       # (n, H) int32 object index, -1 Null
    acted_on: np.ndarray      # (n, H) int32 object index, -1 Null
    closed: np.ndarray        # (n, H) bool, HandState Close
    speed: np.ndarray         # (n, H) float64 smoothed linear speed, m/s
    angular: np.ndarray       # (n, H) float64 smoothed angular speed, rad/s
    both_valid: np.ndarray    # (n,) bool: both hands hold objects of different assemblies
    both_moving: np.ndarray   # (n,) bool: Moving for the pair (either hand moves)
    close: np.ndarray         # (n,) bool: ObjectDistance close
    collide: np.ndarray       # (n,) bool: Collide-flag
    connect: np.ndarray       # (n,) bool: Connect-flag
    distance: np.ndarray      # (n,) float64 distance between the held objects, nan when not both_valid
    # the hand's speeds over the short onset window (``onset_window``), which place where a
    # movement begins and ends (reasoner/onsets.py); None: not measured
    edge_speed: np.ndarray | None = None      # (n, H) float64 m/s
    edge_angular: np.ndarray | None = None    # (n, H) float64 rad/s
    # where each attribute came from: given by the recording (True) or derived by the rules
    # (None: derived everywhere)
    held_given: np.ndarray | None = None     # (n,) bool: ObjectInHand is the recording's ``held``
    collide_given: np.ndarray | None = None  # (n,) bool: the Collide-flag is the recording's ``contacts``
    connect_given: np.ndarray | None = None  # (n,) bool: the Connect-flag is the recording's ``connectable``

    def __post_init__(self):
        n = len(self.t)
        for name in ("held_given", "collide_given", "connect_given"):
            if getattr(self, name) is None:
                setattr(self, name, np.zeros(n, bool))
        for name, like in (("edge_speed", self.speed), ("edge_angular", self.angular)):
            if getattr(self, name) is None:
                setattr(self, name, np.array(like, float, copy=True))

    def __len__(self) -> int:
        return len(self.t)


@dataclass(frozen=True)
class Segment:
    """A run of frames with one activity on one channel ("left", "right" or "both")."""
    channel: str
    activity: str
    start: int                # index of the first frame in the recording (0-based)
    end: int                  # index of the last frame, inclusive
    t_start: float
    t_end: float
    object_in_hand: str | None = None
    object_acted_on: str | None = None
    objects: tuple[str, ...] = ()   # for "both": the two held objects (left's, right's)

    @property
    def frames(self) -> int:
        return self.end - self.start + 1
