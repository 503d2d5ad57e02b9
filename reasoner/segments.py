"""Per-frame labels become segments: runs of one activity on one channel.

Channels are the hands ("left", "right") and "both" for two-hand
activities. Every run is kept, however short (the paper: with a frame-rate
analysis "no activity loss will occur"); smoothing is an explicit option
(``min_frames``) that merges runs shorter than it into the run before.

>>> import numpy as np
>>> segs = runs(np.array([0, 0, 1, 1, 1, -1, 0]))
>>> [(int(c), s, e) for c, s, e in segs]
[(0, 0, 1), (1, 2, 4), (-1, 5, 5), (0, 6, 6)]
"""
from __future__ import annotations

from collections import Counter

import numpy as np

from .records import Segment

__all__ = ["runs", "build_segments", "smooth_codes", "StreamingSegmenter", "segments_to_dicts"]


def runs(codes: np.ndarray) -> list[tuple[int, int, int]]:
    """``(code, first, last)`` of each run of equal codes (``last`` inclusive)."""
    n = len(codes)
    if n == 0:
        return []
    change = np.flatnonzero(codes[1:] != codes[:-1]) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change - 1, [n - 1]])
    return [(int(codes[s]), int(s), int(e)) for s, e in zip(starts, ends)]


def smooth_codes(codes: np.ndarray, min_frames: int) -> np.ndarray:
    """Merge runs shorter than ``min_frames`` into the run before them (explicit option)."""
    if min_frames <= 1:
        return codes
    out = codes.copy()
    rs = runs(out)
    for i, (c, s, e) in enumerate(rs):
        if e - s + 1 < min_frames and i > 0:
            out[s:e + 1] = out[s - 1]
    return out


def _mode(values: np.ndarray) -> int:
    vals = values[values >= 0]
    if len(vals) == 0:
        return -1
    return Counter(vals.tolist()).most_common(1)[0][0]


def _last(values: np.ndarray) -> int:
    vals = values[values >= 0]
    return int(vals[-1]) if len(vals) else -1


def build_segments(t: np.ndarray, hand_codes: np.ndarray, both_codes: np.ndarray,
                   in_hand: np.ndarray, acted_on: np.ndarray, classes: list[str],
                   hands: tuple[str, ...], object_ids: tuple[str, ...],
                   min_frames: int = 1) -> list[Segment]:
    """Segments of a whole recording from its per-frame activity codes.

    ``hand_codes`` (n, H) and ``both_codes`` (n,) index ``classes`` (-1: no
    activity, which makes no segment); ``in_hand``/``acted_on`` (n, H) are
    object indices. The segment's object in hand is the one held most of
    the run; the object acted on is the last one approached in it (a reach
    ends at its target). Sorted by start time, hands before "both".
    """
    def oid(i):
        return object_ids[i] if i >= 0 else None

    segs: list[Segment] = []
    for h, hand in enumerate(hands):
        codes = smooth_codes(hand_codes[:, h], min_frames)
        for c, s, e in runs(codes):
            if c < 0:
                continue
            segs.append(Segment(hand, classes[c], s, e, float(t[s]), float(t[e]),
                                oid(_mode(in_hand[s:e + 1, h])), oid(_last(acted_on[s:e + 1, h]))))
    codes = smooth_codes(both_codes, min_frames)
    for c, s, e in runs(codes):
        if c < 0:
            continue
        objs = tuple(oid(_mode(in_hand[s:e + 1, h])) or "" for h in range(len(hands)))
        segs.append(Segment("both", classes[c], s, e, float(t[s]), float(t[e]), objects=objs))
    order = {h: i for i, h in enumerate(hands)}
    order["both"] = len(hands)
    segs.sort(key=lambda g: (g.start, order[g.channel]))
    return segs


class StreamingSegmenter:
    """Frame-by-frame segmenter: returns a segment when its run ends.

    Gives the same segments as :func:`build_segments` (without smoothing).
    """

    def __init__(self, classes: list[str], hands: tuple[str, ...], object_ids: tuple[str, ...]):
        self.classes, self.hands, self.object_ids = classes, hands, object_ids
        self.open: dict[str, list] = {}
        self.index = 0
        self._channels = [(h, k) for k, h in enumerate(hands)] + [("both", -1)]

    def _close(self, ch, run):
        code, s, ts, e, te, held, acted = run
        oid = self.object_ids
        if ch == "both":
            objs = tuple((oid[c.most_common(1)[0][0]] if c else "") for c in held)
            return Segment("both", self.classes[code], s, e, ts, te, objects=objs)
        h = held[0].most_common(1)[0][0] if held[0] else -1
        return Segment(ch, self.classes[code], s, e, ts, te, oid[h] if h >= 0 else None,
                       oid[acted] if acted >= 0 else None)

    def push(self, t: float, hand_codes, both_code: int, in_hand, acted_on) -> list[Segment]:
        out = []
        i = self.index
        for ch, k in self._channels:
            code = hand_codes[k] if k >= 0 else both_code
            run = self.open.get(ch)
            if run is not None and run[0] != code:
                out.append(self._close(ch, run))
                run = None
                del self.open[ch]
            if code < 0:
                continue
            if run is None:
                run = [code, i, t, i, t, [Counter() for _ in (self.hands if k < 0 else [0])], -1]
                self.open[ch] = run
            run[3], run[4] = i, t
            if k >= 0:
                if in_hand[k] >= 0:
                    run[5][0][in_hand[k]] += 1
                if acted_on[k] >= 0:
                    run[6] = acted_on[k]
            else:
                for j in range(len(self.hands)):
                    if in_hand[j] >= 0:
                        run[5][j][in_hand[j]] += 1
        self.index += 1
        return out

    def flush(self) -> list[Segment]:
        out = [self._close(ch, run) for ch, run in self.open.items()]
        self.open = {}
        return out


def segments_to_dicts(segments: list[Segment]) -> list[dict]:
    return [{"channel": s.channel, "activity": s.activity, "start_frame": s.start,
             "end_frame": s.end, "frames": s.frames, "t_start": s.t_start, "t_end": s.t_end,
             "object_in_hand": s.object_in_hand, "object_acted_on": s.object_acted_on,
             "objects": list(s.objects)} for s in segments]
