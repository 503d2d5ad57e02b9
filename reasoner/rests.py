"""Two-hand boundaries at the pair's rests: one two-hand activity per movement of the parts.

A person brings a part to its mate in separate movements, each of which
starts and ends at rest: the carry ends with the part against its mate, the
part is turned into line, and pushed in (minimum-jerk movements, Flash and
Hogan 1985; segmenting demonstrated motion at its speed minima is the usual
way to find where one movement primitive ends and the next begins, e.g. Fod,
Mataric and Jenkins 2002). The Collide- and Connect-flag, though, change where
a threshold is crossed, and near the end of a movement the parts creep
towards each other slower than the tracking noise: the flag flickers over a
few dozen frames before the pair comes to rest, and the tree's two-hand
label with it (a turn ending in line reads as PinInHole long before the pin
goes in).

So a change between two two-hand activities (any but the idle ones) moves to
where the pair rests: to the slowest frame of the run of rest frames nearest
to it, within ``rest_shift`` seconds of it (a run is taken as far as it lies
within that window). The pair rests where each hand's smoothed
speed and angular speed are below the thresholds at which Moving stops
(``speed_off``, ``angular_off``); its speed there is the faster hand's linear
speed plus ``rest_lever`` times the faster angular speed (a part turned in
the hand moves that fast that far from the grip). Where no frame rests the
change stays. The frames it passes take the label of the side they join, and
the two-hand attributes that label's definition names (ObjectDistance,
Collide-flag, Connect-flag), so every written label stays true of its
frame's written attributes. Changes to or from no two-hand activity or an
idle one (the pair coming within ``alpha``, letting go) stay where the
attributes put them.

A change at frame ``t`` is decided once ``rest_shift`` seconds of frames
follow it, and it moves frames at most that far back: a frame is final
``2 * rest_shift`` seconds after it came in. The stage is one step
(:func:`rest_step`), run compiled over the arrays of a chunk (the batch
pipeline) or in plain Python one frame at a time (the online recogniser), so
both forms give the same labels and attributes.

>>> import numpy as np
>>> # Revolve (1) then PinInHole (2): the Connect-flag rose at frame 3, the pair rests at frame 6
>>> codes = np.array([1, 1, 1, 2, 1, 2, 2, 2, 2, 2])
>>> speed = np.array([.3, .2, .1, .05, .03, .02, .01, .02, .05, .1])
>>> rest = speed < 0.025
>>> flags = np.zeros((10, 3), np.int64); flags[:, :2] = 1; flags[codes == 2, 2] = 1
>>> c, f = refine_rests(codes, speed, rest, flags, np.array([False, True, True]),
...                     np.array([[-1, -1, -1], [1, 1, 0], [1, -1, 1]]), 4)
>>> c.tolist(), f[:, 2].tolist()
([1, 1, 1, 1, 1, 1, 2, 2, 2, 2], [0, 0, 0, 0, 0, 0, 1, 1, 1, 1])
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numba import njit

from .records import Attributes
from .rules import FEATURES, Rules
from .tree import pattern_bits

__all__ = ["PAIR_FLAGS", "rest_snaps", "rest_takes", "pair_rest", "pair_flags", "with_pair_flags", "rest_step", "rest_run", "RestRefiner",
           "refine_rests"]

#: The two-hand attributes a moved frame may take, in the stage's flag rows: (attribute, Attributes field).
PAIR_FLAGS = tuple(zip(FEATURES["both"][1:], ("close", "collide", "connect")))


def rest_snaps(rules: Rules, classes: list[str]) -> np.ndarray:
    """Per class index: is it a two-hand activity whose changes move to the pair's rests (not an idle one)."""
    out = np.zeros(len(classes), np.bool_)
    for a in rules.activities_for("both"):
        if a.role != "idle" and a.name in classes:
            out[classes.index(a.name)] = True
    return out


def rest_takes(rules: Rules, classes: list[str]) -> np.ndarray:
    """Per class index, what a frame that joins it takes: rows of :data:`PAIR_FLAGS`, -1 leave, 0 or 1 set."""
    out = np.full((len(classes), len(PAIR_FLAGS)), -1, np.int64)
    for a in rules.activities_for("both"):
        if a.name in classes:
            out[classes.index(a.name)] = pattern_bits(a.pattern, [att for att, _ in PAIR_FLAGS])
    return out


def pair_rest(speed, angular, thresholds: dict):
    """Does the pair rest, and its speed (:mod:`.rests`): of one frame (per-hand tuples) or of n (arrays (n, H))."""
    if isinstance(speed, np.ndarray):
        v, w = speed.max(axis=1), angular.max(axis=1)
        rest = (v < thresholds["speed_off"]) & (w < thresholds["angular_off"])
    else:
        v, w = max(speed), max(angular)
        rest = v < thresholds["speed_off"] and w < thresholds["angular_off"]
    return rest, v + thresholds["rest_lever"] * w


def pair_flags(a: Attributes) -> np.ndarray:
    """The two-hand flags of a chunk as the stage takes them: ``(n, 3)`` int64, rows :data:`PAIR_FLAGS`."""
    return np.stack([getattr(a, f) for _, f in PAIR_FLAGS], axis=1).astype(np.int64)


def with_pair_flags(a: Attributes, flags: np.ndarray) -> Attributes:
    """The chunk ``a`` with its two-hand flags replaced by ``flags`` (as :func:`pair_flags`)."""
    return replace(a, **{f: flags[:, r].astype(bool) for r, (_, f) in enumerate(PAIR_FLAGS)})


def rest_step(codes, orig, speed, rest, flags, t, end, snap, take, W):
    """Decide the change at frame ``t`` (frames up to ``end`` known): move it to the pair's rest.

    ``orig[j]`` the two-hand class index of frame j as recognised (-1
    none), ``codes[j]`` as this stage has made it so far, ``speed[j]`` and
    ``rest[j]`` the pair's (:func:`pair_rest`), ``flags[j][r]`` the rows of
    :data:`PAIR_FLAGS` (0/1); ``snap`` and ``take`` as :func:`rest_snaps`
    and :func:`rest_takes` give them; ``W`` frames at most either way, which
    must be in the arrays. ``codes`` and ``flags`` change in place. Plain
    Python on lists for one frame; compiled (``rest_run``) over arrays.
    """
    if t < 1:
        return
    x, y = orig[t - 1], orig[t]
    if x == y or x < 0 or y < 0 or not (snap[x] and snap[y]):
        return
    # each run of rest frames within W of t rests at its slowest frame: the nearest such frame
    best, cut, low = -1, -1, math.inf
    hi = min(t + W, end)
    for j in range(max(0, t - W), hi + 2):
        if j <= hi and rest[j]:
            if speed[j] < low:
                cut, low = j, speed[j]
        elif cut >= 0:
            if best < 0 or abs(cut - t) < abs(best - t):
                best = cut
            cut, low = -1, math.inf
    if best < 0:
        return
    if best > t:                                    # the frames up to the rest are the activity before
        lab, k, step, stop = codes[t - 1], t, 1, best
    else:                                           # the frames from the rest are the activity after
        lab, k, step, stop = codes[t], t - 1, -1, best - 1
    R = len(take[lab])
    while k != stop and codes[k] >= 0 and snap[codes[k]]:
        codes[k] = lab
        for r in range(R):
            if take[lab][r] >= 0:
                flags[k][r] = take[lab][r]
        k += step


_compiled_step = njit(cache=True, error_model="numpy")(rest_step)


@njit(cache=True, error_model="numpy")
def rest_run(codes, orig, speed, rest, flags, start, stop, end, snap, take, W):
    """:func:`rest_step` compiled, for the changes at frames ``start`` to ``stop - 1``."""
    for t in range(start, stop):
        _compiled_step(codes, orig, speed, rest, flags, t, end, snap, take, W)


class RestRefiner:
    """The rest stage: frames in (a chunk or one), the frames that became final out.

    A frame is final once ``2 * W`` frames follow it (or at :meth:`flush`).
    :meth:`push_chunk` runs the step compiled over a chunk's arrays,
    :meth:`push` in plain Python on one frame. :meth:`from_rules` makes the
    stage of a model's rules for both forms.
    """

    def __init__(self, snap: np.ndarray, take: np.ndarray, W: int):
        self.snap, self.take, self.W = np.asarray(snap, np.bool_), np.asarray(take, np.int64), int(W)
        self._snap, self._take = self.snap.tolist(), self.take.tolist()
        self.keep = 2 * self.W
        self.codes: list = []        # the frames not final yet
        self.orig: list = []
        self.speed: list = []
        self.rest: list = []
        self.flags: list = []
        self.done = 0                # changes decided at frames before this index of the kept frames

    @classmethod
    def from_rules(cls, rules: Rules, classes: list[str], rate_hz: float) -> "RestRefiner":
        """The stage for a model's rules and classes (``rest_shift`` seconds)."""
        return cls(rest_snaps(rules, classes), rest_takes(rules, classes),
                   int(round(rules.thresholds["rest_shift"] * rate_hz)))

    def push_chunk(self, codes, speed, rest, flags) -> tuple[np.ndarray, np.ndarray]:
        """Add frames: codes (n,), the pair's speed and rest (n,), flags (n, 3). Returns the codes and flags now final."""
        k, w = len(codes), len(self.codes)
        C = np.empty(w + k, np.int64)
        O = np.empty(w + k, np.int64)
        S = np.empty(w + k)
        Z = np.empty(w + k, np.bool_)
        F = np.empty((w + k, len(PAIR_FLAGS)), np.int64)
        if w:
            C[:w], O[:w], S[:w], Z[:w], F[:w] = self.codes, self.orig, self.speed, self.rest, self.flags
        C[w:], O[w:], S[w:], Z[w:], F[w:] = codes, codes, speed, rest, flags
        end = w + k - 1
        stop = max(self.done, w + k - self.W)
        rest_run(C, O, S, Z, F, self.done, stop, end, self.snap, self.take, self.W)
        cut = max(0, min(stop - self.W, w + k - self.keep))
        self.done = stop - cut
        self.codes, self.orig, self.speed = C[cut:].tolist(), O[cut:].tolist(), S[cut:].tolist()
        self.rest, self.flags = Z[cut:].tolist(), F[cut:].tolist()
        return C[:cut], F[:cut]

    def push(self, code: int, speed: float, rest: bool, flags) -> tuple[int, list] | None:
        """Add one frame; the code and flags of the frame now final, or None."""
        cs = self.codes
        cs.append(code)
        self.orig.append(code)
        self.speed.append(speed)
        self.rest.append(rest)
        self.flags.append(list(flags))
        t = len(cs) - 1 - self.W
        if t >= self.done:
            if t >= 1 and self.orig[t] != self.orig[t - 1]:      # (most frames change nothing)
                rest_step(cs, self.orig, self.speed, self.rest, self.flags, t, len(cs) - 1, self._snap,
                          self._take, self.W)
            self.done = t + 1
        if len(cs) > self.keep and self.done > self.W:
            self.done -= 1
            del self.orig[0], self.speed[0], self.rest[0]
            return cs.pop(0), self.flags.pop(0)
        return None

    def flush(self) -> tuple[np.ndarray, np.ndarray]:
        """The codes and flags of the frames not final yet (the recording has ended)."""
        n = len(self.codes)
        C = np.array(self.codes, np.int64).reshape(n)
        F = np.array(self.flags, np.int64).reshape(n, len(PAIR_FLAGS))
        if n:
            rest_run(C, np.array(self.orig, np.int64), np.array(self.speed, np.float64),
                     np.array(self.rest, np.bool_), F, self.done, n, n - 1, self.snap, self.take, self.W)
        self.codes, self.orig, self.speed, self.rest, self.flags = [], [], [], [], []
        self.done = 0
        return C, F

    def flush_frames(self) -> list[tuple[int, list]]:
        """:meth:`flush` in the form :meth:`push` gives a frame."""
        C, F = self.flush()
        return list(zip(C.tolist(), F.tolist()))


def refine_rests(codes, speed, rest, flags, snap, take, W: int) -> tuple[np.ndarray, np.ndarray]:
    """The refined two-hand codes (n,) and flags (n, 3) of a whole recording's frames; new arrays."""
    r = RestRefiner(snap, take, W)
    c, f = r.push_chunk(np.asarray(codes, np.int64), np.asarray(speed, float), np.asarray(rest, np.bool_),
                        np.asarray(flags, np.int64))
    c2, f2 = r.flush()
    return np.concatenate([c, c2]), np.concatenate([f, f2])
