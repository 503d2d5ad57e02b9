"""Movement onsets: give the start of a movement back to the activity it begins.

A hand that sets off towards an object speeds up smoothly from rest (a
minimum-jerk profile starts with zero acceleration), so for the first tenth
of a second or so its smoothed speed is under any threshold that tracking
jitter allows. Those frames are then labelled as the still activity before
(Idle before a Reach, Take before a PutSomethingSomewhere), although the
movement has begun. Once the movement is recognised, the frames just before
it whose speed was already rising towards it are relabelled: walking back
from the onset, while the speed keeps falling and stays above ``floor``.

The stage changes labels only. The frames CSV and the facts write every
frame's attributes as the attribute stage made them, and say which frames'
labels this stage gave (``left_refined_by``, ``vr:refinedBy``): a frame's
type in the facts is the activity its attributes define, so a relabelled
frame never contradicts its attributes. The pair moves where either hand
does, so where the stage gives a hand a movement (or takes one away), the
two-hand label is the trees' for the pair's Moving as the hands' labels have
it (:func:`pair_moving`), refined by this stage too (``both_refined_by``). While it walks back, the stage keeps
its own copy of the frames' attributes, in which a relabelled frame takes
what its label's definition names (:func:`onset_takes`: Moving Move, and the
movement's object where the definition needs one); that copy is what lets a
walk go on through frames it has already relabelled, and it never leaves the
stage.

The end of a movement is the mirror image: a minimum-jerk movement comes to
rest as smoothly as it set off, and its last frames are slower than the
thresholds. A frame recognised as the still activity after a movement (Take
after a PutSomethingSomewhere, Idle after a Release) is the movement's while
its speed keeps falling and stays above its floor (the movement's own
``settle_floor`` in its definition, else the threshold's), and takes the movement's
attributes as a relabelled onset does (the objects of the frame before). This
looks at no future frame at all.

A frame the tree leaves unknown (no definition covers it) may be so only
because the hand is not Moving yet, or no longer: a hand that holds a part
and heads for another slower than ``speed_on`` acts on it (ObjectActedOn)
while NotMove, and no activity is defined for that combination. Such a frame
stands for the still activity on either side of a movement when it holds and
grips as the movement's definition says (:func:`_fits`): the unknown frames
whose speed rises into a PutSomethingSomewhere are its onset, and those
whose speed falls after it are its end. The walk back stays within the run
of frames it starts in, as it does from a still activity: from an unknown
run it does not go on into the Take before it.

This needs no future beyond the onset itself, and a frame is final once
``max_back`` frames follow it. The stage is one step of one frame
(:func:`onset_step`); :class:`OnsetRefiner` runs it over the frames it is
given, a chunk at a time (the batch pipeline, compiled) or one frame at a
time (the online recogniser), so both forms give the same labels and
attributes.

>>> import numpy as np
>>> codes = np.array([[0], [0], [0], [0], [1], [1]])       # Idle, then Reach from frame 4
>>> speed = np.array([[0.0], [0.001], [0.01], [0.02], [0.05], [0.08]])
>>> attrs = np.zeros((6, 4, 1), np.int64); attrs[:, 1:3] = -1   # still, empty, open
>>> attrs[4:, 0], attrs[4:, 2] = 1, 7                          # moving, acting on object 7
>>> c, a = refine_onsets(codes, speed, attrs, {0: {1}}, {1: (1, 0, 1, 0)}, floor=0.005, max_back=3)
>>> c[:, 0].tolist(), a[:, 0, 0].tolist(), a[:, 2, 0].tolist()
([0, 0, 1, 1, 1, 1], [0, 0, 1, 1, 1, 1], [-1, -1, 7, 7, 7, 7])
"""
from __future__ import annotations

from . import _numba_cache  # noqa: F401  (first: numba's cache folder, see there)

import math

import numpy as np
from numba import njit
from numba.extending import overload

from .records import Attributes
from .rules import FEATURES, Rules
from .tree import pattern_bits

__all__ = ["HAND_FIELDS", "onset_pairs", "onset_takes", "onset_step", "onset_run", "OnsetRefiner",
           "refine_onsets", "hand_attributes", "moving_of", "pair_moving"]

#: The hand attributes in the rows of the stage's attribute arrays: (attribute, Attributes field).
HAND_FIELDS = tuple(zip(FEATURES["hand"], ("moving", "in_hand", "acted_on", "closed")))
_OBJECT_ROWS = tuple(k for k, (_, f) in enumerate(HAND_FIELDS) if f in ("in_hand", "acted_on"))
_MOVING_ROW = [f for _, f in HAND_FIELDS].index("moving")
_HANDSTATE_ROW = [f for _, f in HAND_FIELDS].index("closed")


def hand_attributes(a: Attributes) -> np.ndarray:
    """The hand attributes of a chunk as the stage takes them: ``(n, 4, H)`` int64, rows :data:`HAND_FIELDS`."""
    return np.stack([getattr(a, f) for _, f in HAND_FIELDS], axis=1).astype(np.int64)


def moving_of(rules: Rules, classes: list[str]) -> list[int]:
    """Per class index: 1 where the activity's definition says the hand moves, 0 still, -1 either.

    >>> from vrdemo.reasoner.rules import load_rules
    >>> moving_of(load_rules(), ["Take", "PutSomethingSomewhere", "Reach"])
    [0, 1, -1]
    """
    defs = {a.name: a.pattern for a in rules.activities_for("hand")}
    value = {"Move": 1, "NotMove": 0}
    return [value.get(defs.get(c, {}).get("Moving"), -1) for c in classes]


def pair_moving(codes, moving, table) -> list | np.ndarray:
    """The pair's Moving as the hands' labels have it: a hand whose label is a movement moves, one whose
    label is a still activity does not, and otherwise its Moving stands. ``codes`` and ``moving``
    (n, H) arrays, or one frame's H values; ``table`` as :func:`moving_of` gives it."""
    if isinstance(codes, np.ndarray):
        t = np.asarray(table + [-1], np.int64)[codes]        # code -1 (no activity) picks -1
        return np.where(t >= 0, t == 1, moving).any(axis=1)
    return any((table[c] == 1) if c >= 0 and table[c] >= 0 else m for c, m in zip(codes, moving))


def onset_pairs(rules: Rules, classes: list[str]) -> dict[int, set[int]]:
    """``{still activity: {moving activities it can set off into}}`` as class indices.

    A still activity (``Moving: NotMove``) and a moving one (``Moving: Move``)
    pair up when they agree on ObjectInHand and HandState: the hand did not
    grasp or let go, it only started to move.
    """
    index = {c: i for i, c in enumerate(classes)}
    acts = [a for a in rules.activities_for("hand") if a.name in index]
    still = [a for a in acts if a.pattern.get("Moving") == "NotMove"]
    moving = [a for a in acts if a.pattern.get("Moving", "Move") == "Move"]    # no Moving: it may move
    out: dict[int, set[int]] = {}
    for s in still:
        for m in moving:
            if all(s.pattern.get(k) == m.pattern.get(k) for k in ("ObjectInHand", "HandState")):
                out.setdefault(index[s.name], set()).add(index[m.name])
    return out


def onset_takes(rules: Rules, classes: list[str]) -> dict[int, tuple[int, ...]]:
    """What a frame relabelled as each moving activity of :func:`onset_pairs` takes.

    ``{class index: (value per row of HAND_FIELDS)}``: -1 leaves the frame's
    value, 0 and 1 set it (1 is the value of :data:`~.tree.TRUE_VALUE`: Move,
    Something, Close). Moving is Move (the movement has begun); each other
    attribute is the activity's definition's value where it names one.
    """
    index = {c: i for i, c in enumerate(classes)}
    defs = {a.name: a.pattern for a in rules.activities_for("hand")}
    out = {}
    for y in sorted({m for ms in onset_pairs(rules, classes).values() for m in ms}):
        pattern = defs[classes[y]]
        take = pattern_bits(pattern, [att for att, _ in HAND_FIELDS])
        take[_MOVING_ROW] = 1
        out[index[classes[y]]] = tuple(take)
    return out


def onset_step(codes, speed, angular, attrs, i, prev, held, match, take, floor, settle, turn, max_back):
    """Frame ``i`` of every hand: place the edges of the movements where the hand's speed crosses the floor.

    ``codes[j][h]`` activity indices (-1: unknown, no definition covers the
    frame), ``speed[j][h]`` and ``angular[j][h]`` (the hand's linear and
    angular speed over the short onset window) and ``attrs[j][r][h]`` (rows
    :data:`HAND_FIELDS`) of frame j, hand h: frame ``i`` and the frames before
    it are changed in place. ``prev[h]`` is each hand's activity at frame
    ``i - 1`` as labelled and is left at frame ``i``'s; ``held[h]`` counts the
    frames in a row this step has kept an activity going past where the trees
    ended it. ``match[x][y]``: still activity x can set off into moving
    activity y; ``take[y][r]``: what a frame relabelled y takes
    (:func:`onset_takes`). A hand moves at the short scale where its speed is
    above ``floor`` (at a movement's end: ``settle[x]``, the movement's own)
    or its angular speed above ``turn``. At a change from a still activity x
    to a movement y at frame i:

    * if the hand moves at frame i, the frames before it that move too are y's
      (walking back while they do, at most ``max_back``);
    * if it does not, frame i is still x's: the trees' longer window saw the
      movement coming before it began.

    At a change from a movement x to a still activity y, the mirror: if the
    hand still moves at frame i, frame i is x's; if it does not, the frames
    before it that no longer moved are y's. An activity is kept going so for at
    most ``max_back`` frames in a row. A frame left unknown that holds and
    grips as the movement does (:func:`_fits`) counts as one of its still
    activities: it is unknown only because the hand was not yet, or no longer,
    Moving. Plain Python on lists for one frame; compiled by numba
    (``onset_run``) for the frames of a chunk, in arrays. In plain Python a
    frame's ``attrs[j]`` may be a tuple of tuples (the rows as the attribute
    stage made them): a frame it rewrites gets lists first (:func:`_writable`).
    """
    C = len(match)
    lim = max(0, i - max_back)
    for h in range(len(prev)):
        y = codes[i][h]
        x = prev[h]
        prev[h] = y
        if x == y or not (-1 <= x < C and -1 <= y < C):
            held[h] = 0
            continue
        if x >= 0 and take[x][_MOVING_ROW] == 1 and (match[y][x] if y >= 0 else _fits(attrs, i, h, take[x])):
            # movement x ends in still activity y (or a frame unknown only for not moving)
            if (speed[i][h] > settle[x] or angular[i][h] > turn) and held[h] < max_back:
                codes[i][h] = x                   # the hand still moves: the movement goes on
                _writable(attrs, i)
                _take(attrs, i, i - 1, h, take[x])
                prev[h] = x
                held[h] += 1
                continue
            j = i - 1                             # the hand had already stopped: those frames are y's
            while j >= lim and codes[j][h] == x and speed[j][h] <= settle[x] and angular[j][h] <= turn:
                codes[j][h] = y
                j -= 1
            held[h] = 0
        elif y >= 0 and take[y][_MOVING_ROW] == 1 and (match[x][y] if x >= 0 else _fits(attrs, i - 1, h, take[y])):
            # still activity x (or a frame unknown only for not moving yet) sets off into movement y
            if not (speed[i][h] > floor or angular[i][h] > turn) and held[h] < max_back:
                codes[i][h] = x                   # the hand has not set off yet: still x
                prev[h] = x
                held[h] += 1
                continue
            j = i - 1
            while (j >= lim and codes[j][h] == x and (speed[j][h] > floor or angular[j][h] > turn)
                   and (x >= 0 or _fits(attrs, j, h, take[y]))):
                codes[j][h] = y
                _writable(attrs, j)
                _take(attrs, j, i, h, take[y])
                j -= 1
            held[h] = 0
        else:
            held[h] = 0


def _fits(attrs, j, h, take):
    """Whether an unknown frame ``j`` of hand ``h`` could be a movement's, but for Moving.

    ``take`` is the activity's row of :func:`onset_takes`: it must be a
    movement's (its Moving is Move, as every movement's row says and no other
    row does), and the frame must hold and grip as the row says: the hand
    neither grasped nor let go.
    """
    if j < 0 or take[_MOVING_ROW] != 1:
        return False
    held, grip = take[_OBJECT_ROWS[0]], take[_HANDSTATE_ROW]
    if held >= 0 and (attrs[j][_OBJECT_ROWS[0]][h] >= 0) != (held == 1):
        return False
    return grip < 0 or attrs[j][_HANDSTATE_ROW][h] == grip


@overload(_fits)
def _fits_compiled(attrs, j, h, take):
    return _fits


def _take(attrs, j, src, h, take):
    """Frame ``j`` of hand ``h`` takes the values ``take`` (as :func:`onset_takes`), objects from frame ``src``."""
    for r in range(len(take)):
        v = take[r]
        if v == 1 and (r == _OBJECT_ROWS[0] or r == _OBJECT_ROWS[1]):
            if attrs[j][r][h] < 0:        # Something: the movement's object
                attrs[j][r][h] = attrs[src][r][h]
        elif v == 0 and (r == _OBJECT_ROWS[0] or r == _OBJECT_ROWS[1]):
            attrs[j][r][h] = -1
        elif v >= 0:
            attrs[j][r][h] = v


@overload(_take)
def _take_compiled(attrs, j, src, h, take):
    return _take


def _writable(attrs, j):
    """Frame ``j``'s attribute rows as lists, to be rewritten: copy on write.

    The online recogniser hands in each frame's rows as the attribute stage
    made them (tuples) and the rule rewrites few frames, so only those pay
    for lists. Compiled, the rows are an array's and nothing is to be done.
    """
    rows = attrs[j]
    if type(rows) is tuple:
        attrs[j] = [list(r) for r in rows]


@overload(_writable)
def _writable_compiled(attrs, j):
    return lambda attrs, j: None


_compiled_step = njit(cache=True, error_model="numpy")(onset_step)


@njit(cache=True, error_model="numpy")
def onset_run(codes, speed, angular, attrs, start, stop, prev, held, match, take, floor, settle, turn, max_back):
    """:func:`onset_step` compiled, for frames ``start`` to ``stop - 1`` of arrays codes, speed, angular (N, H)
    and attrs (N, 4, H)."""
    for i in range(start, stop):
        _compiled_step(codes, speed, angular, attrs, i, prev, held, match, take, floor, settle, turn, max_back)


class OnsetRefiner:
    """The onset stage of H hands: frames in (a chunk or one), the frames that became final out.

    A frame is final once ``max_back`` frames follow it, and at least one (or at :meth:`flush`).
    ``pairs`` as :func:`onset_pairs` gives them, ``takes`` as
    :func:`onset_takes` (default: Moving only); ``floor`` the speed above
    which a hand moves at the short scale where a movement begins, ``settle``
    where it ends (one for all, or one per class), ``turn`` the angular speed.
    :meth:`push_chunk` runs the step compiled over a chunk's arrays,
    :meth:`push` runs it on one frame in plain Python (a call of compiled code
    costs more than the step); the frames not final yet are kept as lists, and
    as arrays between chunks. :meth:`from_rules` makes the stage of a model's
    rules, for both forms.
    """

    def __init__(self, pairs: dict[int, set[int]], floor: float, max_back: int, hands: int,
                 takes: dict[int, tuple[int, ...]] | None = None,
                 settle: float | dict[int, float] | None = None, turn: float = math.inf):
        size = 1 + max([k for k in pairs] + [m for v in pairs.values() for m in v], default=-1)
        self.match = np.zeros((size, size), np.bool_)
        self.take = np.full((size, len(HAND_FIELDS)), -1, np.int64)
        for x, ys in pairs.items():
            for y in ys:
                self.match[x, y] = True
                self.take[y, _MOVING_ROW] = 1
        for y, t in (takes or {}).items():
            if y < size and self.take[y, _MOVING_ROW] == 1:     # a movement's row: Moving stays Move
                self.take[y] = t
                self.take[y, _MOVING_ROW] = 1
        self._match = self.match.tolist()
        # the frame-at-a-time form keeps Moving and HandState as bools, as the attributes give them
        self._take = [[v if r in _OBJECT_ROWS or v < 0 else bool(v) for r, v in enumerate(row)]
                      for row in self.take.tolist()]
        self.floor, self.max_back, self.H, self.turn = float(floor), int(max_back), hands, float(turn)
        # where each movement comes to rest: one floor for all, or one per class (the floor where none is given)
        by_class = settle if isinstance(settle, dict) else {}
        default = self.floor if settle is None or isinstance(settle, dict) else float(settle)
        self.settle = np.array([float(by_class.get(c, default)) for c in range(size)], np.float64)
        self._settle = self.settle.tolist()
        self.keep = max(1, self.max_back)  # frames kept: the walk back's, and the frame before a settling one
        self.codes: list = []         # the frames not final yet (the last ``keep`` at most)
        self.speed: list = []
        self.angular: list = []
        self.attrs: list = []
        self.prev = [-1] * hands      # each hand's activity at the last frame, as labelled
        self.held = [0] * hands       # frames in a row an activity has been kept going

    @classmethod
    def from_rules(cls, rules: Rules, classes: list[str], rate_hz: float, hands: int) -> "OnsetRefiner":
        """The stage for a model's rules and classes (``onset_floor``, ``onset_max_back`` seconds,
        ``settle_floor``, or a movement's own ``settle_floor`` where its definition gives one, and
        ``angular_off`` for turning)."""
        th = rules.thresholds
        defs = {a.name: a for a in rules.activities_for("hand")}
        settle = {i: (defs[c].settle_floor if c in defs and defs[c].settle_floor is not None
                      else th.settle_floor) for i, c in enumerate(classes)}
        return cls(onset_pairs(rules, classes), th.onset_floor, int(round(th.onset_max_back * rate_hz)),
                   hands, onset_takes(rules, classes), settle, th.angular_off)

    def push_chunk(self, codes, speed, angular, attrs) -> tuple[np.ndarray, np.ndarray]:
        """Add frames: codes, speed, angular (n, H), attrs (n, 4, H). Returns the codes and attrs of the frames
        now final."""
        k, w = len(codes), len(self.codes)
        C = np.empty((w + k, self.H), np.int64)
        S = np.empty((w + k, self.H))
        W = np.empty((w + k, self.H))
        A = np.empty((w + k, len(HAND_FIELDS), self.H), np.int64)
        if w:
            C[:w], S[:w], W[:w], A[:w] = self.codes, self.speed, self.angular, self.attrs
        C[w:], S[w:], W[w:], A[w:] = codes, speed, angular, attrs
        prev = np.array(self.prev, np.int64)
        held = np.array(self.held, np.int64)
        onset_run(C, S, W, A, w, w + k, prev, held, self.match, self.take, self.floor, self.settle, self.turn,
                  self.max_back)
        self.prev, self.held = prev.tolist(), held.tolist()
        cut = w + k - min(w + k, self.keep)
        self.codes, self.speed, self.angular = C[cut:].tolist(), S[cut:].tolist(), W[cut:].tolist()
        self.attrs = A[cut:].tolist()
        return C[:cut], A[:cut]

    def push(self, codes, speed, angular, attrs) -> tuple[list, list] | None:
        """Add one frame (H codes, H speeds and angular speeds, 4 rows of H attributes); the codes and attrs of
        the frame now final, or None.

        ``attrs`` may be a tuple of 4 tuples: it comes out as it went in
        unless the rule rewrote the frame (then lists; :func:`onset_step`).
        """
        cs, ss, ws, at = self.codes, self.speed, self.angular, self.attrs
        codes = list(codes)
        cs.append(codes)
        ss.append(speed)
        ws.append(angular)
        at.append(attrs)
        if codes != self.prev:         # a hand's activity changed (few frames): an edge may move
            onset_step(cs, ss, ws, at, len(cs) - 1, self.prev, self.held, self._match, self._take, self.floor,
                       self._settle, self.turn, self.max_back)
        else:
            self.held = [0] * self.H
        if len(cs) > self.keep:
            del ss[0], ws[0]
            return cs.pop(0), at.pop(0)
        return None

    def flush(self) -> tuple[np.ndarray, np.ndarray]:
        """The codes (m, H) and attrs (m, 4, H) of the frames not final yet (the recording has ended)."""
        codes = np.array(self.codes, np.int64).reshape(-1, self.H)
        attrs = np.array(self.attrs, np.int64).reshape(-1, len(HAND_FIELDS), self.H)
        self.codes, self.speed, self.angular, self.attrs = [], [], [], []
        return codes, attrs

    def flush_frames(self) -> list[tuple[list, list]]:
        """:meth:`flush` in the form :meth:`push` gives a frame: ``(codes, attrs)`` lists, one per frame."""
        codes, attrs = self.flush()
        flags = [r not in _OBJECT_ROWS for r in range(len(HAND_FIELDS))]
        return [(c, [list(map(bool, row)) if flag else row for flag, row in zip(flags, a)])
                for c, a in zip(codes.tolist(), attrs.tolist())]


def refine_onsets(codes: np.ndarray, speed: np.ndarray, attrs: np.ndarray, pairs: dict[int, set[int]],
                  takes: dict[int, tuple[int, ...]] | None, floor: float,
                  max_back: int, settle: float | dict[int, float] | None = None,
                  angular: np.ndarray | None = None, turn: float = math.inf) -> tuple[np.ndarray, np.ndarray]:
    """The refined codes (n, H) and attrs (n, 4, H) of a whole recording's frames; new arrays.

    ``angular`` (n, H): the hands' angular speeds (default: none turn)."""
    r = OnsetRefiner(pairs, floor, max_back, codes.shape[1], takes, settle, turn)
    angular = np.zeros(np.shape(speed)) if angular is None else angular
    c, a = r.push_chunk(codes, speed, angular, attrs)
    c2, a2 = r.flush()
    return np.concatenate([c, c2]), np.concatenate([a, a2])
