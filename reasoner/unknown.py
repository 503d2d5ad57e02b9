"""Segments no known activity explains: the first half of learning new activities on demand.

Before a new activity can be learnt it must be noticed. What makes a segment
unknown is stated in the rules (``rules/unknown.yaml``, section ``unknown:``,
and the activities' ``produces:`` in ``rules/activities.yaml``); this module
only applies it (docs/unknown.md). Two kinds:

1. **An attribute pattern no definition covers**: a run of frames, on a hand
   or on both hands, whose attribute combination no activity's ``when``
   covers and which the model labels no activity (it has learnt none there),
   at least ``unknown.patterns.min_duration`` long, and not one of the
   combinations the rules leave undefined on purpose (``not_new``). It is
   reported with its attribute values, not forced into the nearest activity.
2. **An effect no known activity produces**: where a hand lets go of a part,
   the part's effect (``unknown.effects``, the first that holds: joined by a
   snap, on top of another part by the derived relation ``on_top_of``, or
   resting where it was let go) is read ``unknown.release.settle`` seconds
   later. When neither the releasing hand's segment nor a two-hand segment of
   the hold declares that effect, the segment is unknown, with the effect named.
   It is reported over the act that made the effect: for ``on_top_of``, the
   frames of the hold up to the release in which the relation's approach holds
   (the part over the other, coming down onto it: :func:`on_top_approach`);
   else the releasing hand's segment.

The module never names an activity of its own: every name comes from the rules.

>>> from vrdemo.reasoner.rules import load_rules
>>> top = load_rules().unknown.on_top_of
>>> box = (0.05, 0.05, 0.05)
>>> upright = (0.0, 0.0, 0.0, 1.0)
>>> abs(on_top_gap((0, 0, 0.075), upright, box, (0, 0, 0.025), upright, box, top)) < 1e-9
True
>>> on_top_gap((0.3, 0, 0.025), upright, box, (0, 0, 0.025), upright, box, top) is None
True
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from .geometry import quat_conj_rotate, quat_rotate
from .records import Segment
from .rule_defs import FEATURES, OnTopOfDef, Rules, RulesError, UnknownDef

__all__ = ["UnknownSegment", "unknown_segments", "pattern_runs", "release_effects", "on_top_gap",
           "on_top_approach", "uncovered_codes"]

#: The eight corners of a unit box (half-extents 1), for a box's lowest and highest points.
_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)


@dataclass(frozen=True)
class UnknownSegment:
    """A segment no known activity explains.

    ``start`` and ``end`` are frame indices (inclusive), ``t_start`` and
    ``t_end`` their times. ``pattern`` is the attribute values of the run
    (kind 1; the scope's attributes, paper table 1 or 3), ``effect`` the
    release's effect (kind 2: ``{"effect": name, "relation": name or None,
    "objects": [part, other...]}``); the other is None. ``activity`` is what
    the segment was recognised as (None: no activity), ``why`` one sentence.
    """
    channel: str
    start: int
    end: int
    t_start: float
    t_end: float
    objects: tuple[str, ...]
    pattern: dict | None
    effect: dict | None
    why: str
    activity: str | None = None

    def to_dict(self) -> dict:
        """A JSON-safe form."""
        return {"channel": self.channel, "start": self.start, "end": self.end, "t_start": self.t_start,
                "t_end": self.t_end, "objects": list(self.objects), "pattern": self.pattern,
                "effect": self.effect, "why": self.why, "activity": self.activity}


def _unknown_def(rules: Rules) -> UnknownDef:
    if rules.unknown is None:
        raise RulesError("rules: no 'unknown:' section says what makes a segment unknown "
                         "(the packaged rules/unknown.yaml has one; see docs/unknown.md)")
    return rules.unknown


# --- 1. attribute patterns ---------------------------------------------------------------------

def uncovered_codes(scope: str, rules: Rules) -> dict[int, dict[str, str]]:
    """The attribute codes of ``scope`` that can make an unknown run: no definition covers them
    and no ``not_new`` entry of the rules explains them; code -> attribute values."""
    from .tree.codes import values_of
    from .tree.training import definition_at
    unk = _unknown_def(rules)
    out = {}
    for code in range(1 << len(FEATURES[scope])):
        if definition_at(scope, code, rules) is not None:
            continue
        values = values_of(scope, code, rules)
        if any(n.scope == scope and n.matches(values) for n in unk.not_new):
            continue
        out[code] = values
    return out


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``(first, last)`` of each run of True in ``mask``."""
    if not len(mask):
        return []
    m = np.concatenate([[False], mask.astype(bool), [False]])
    d = np.flatnonzero(m[1:] != m[:-1])
    return [(int(s), int(e) - 1) for s, e in zip(d[::2], d[1::2])]


def _duration(t: np.ndarray, s: int, e: int, rate: float) -> float:
    """Seconds a run of frames ``s..e`` covers (each frame counts one frame period)."""
    return float(t[e] - t[s]) + (1.0 / rate if rate > 0 else 0.0)


def pattern_runs(result, rules: Rules, hand_attr_codes: np.ndarray, both_attr_codes: np.ndarray,
                 model=None) -> list[UnknownSegment]:
    """Kind 1: runs of frames labelled no activity whose attribute combination no definition
    covers (``hand_attr_codes`` (n, H) and ``both_attr_codes`` (n,), -1 where both hands do not
    hold parts: the codes of :mod:`~.tree.codes`), each at least ``min_duration`` long."""
    unk = _unknown_def(rules)
    header = result.header
    ids = [o.id for o in header.objects]
    out: list[UnknownSegment] = []
    channels = [(h, "hand", result.hand_codes[:, k], hand_attr_codes[:, k]) for k, h in enumerate(header.hands)]
    channels.append(("both", "both", result.both_codes, both_attr_codes))
    for channel, scope, labels, codes in channels:
        allowed = uncovered_codes(scope, rules)
        if model is not None:        # a code the model has learnt an activity for is known
            allowed = {c: v for c, v in allowed.items() if model.tables[scope][c] is None}
        if not allowed:
            continue
        mask = (np.asarray(labels) < 0) & np.isin(codes, list(allowed))
        for s, e in _runs(mask):
            if _duration(result.t, s, e, header.rate_hz) + 1e-9 < unk.min_duration:
                continue
            counts = Counter(codes[s:e + 1].tolist())
            code, n = counts.most_common(1)[0]
            pattern = dict(allowed[code])
            if channel == "both":
                objects = tuple(ids[_mode(result.in_hand[s:e + 1, k])] for k in range(len(header.hands))
                                if _mode(result.in_hand[s:e + 1, k]) >= 0)
            else:
                k = header.hands.index(channel)
                objects = tuple(ids[o] for o in (_mode(result.in_hand[s:e + 1, k]),
                                                 _mode(result.acted_on[s:e + 1, k])) if o >= 0)
            what = ", ".join(f"{a}={v}" for a, v in pattern.items())
            mixed = "" if len(counts) == 1 else f" (in {n} of its {e - s + 1} frames; the rest other undefined combinations)"
            out.append(UnknownSegment(
                channel, s, e, float(result.t[s]), float(result.t[e]), objects, pattern, None,
                f"{_duration(result.t, s, e, header.rate_hz):.2f} s of {what}{mixed}: no {scope} activity's "
                f"definition covers it and the model has learnt none there", None))
    return out


def _mode(col: np.ndarray) -> int:
    """The most frequent non-negative value of ``col`` (-1 when there is none)."""
    vals = col[col >= 0]
    if not len(vals):
        return -1
    v, c = np.unique(vals, return_counts=True)
    return int(v[np.argmax(c)])


# --- 2. effects of releases ---------------------------------------------------------------------

def on_top_gap(pos_a, quat_a, size_a, pos_b, quat_b, size_b, rel: OnTopOfDef) -> float | None:
    """Whether ``on_top_of(a, b)`` holds (``rules/unknown.yaml``, ``relations.on_top_of``): the gap
    in metres between a's lowest point and b's highest point when it does, else None.

    Boxes are given by their centres, unit quaternions ``[x, y, z, w]`` and sizes (full edge
    lengths in their own frames), in z-up world axes. It holds when the gap lies within
    ``[gap_min, gap_max]``, b's upward face is within ``max_tilt`` of horizontal and a's centre,
    seen from b's frame, lies over that face at least ``inset`` inside its edges.
    """
    pa, qa, ha = np.asarray(pos_a, float), np.asarray(quat_a, float), np.asarray(size_a, float) / 2
    pb, qb, hb = np.asarray(pos_b, float), np.asarray(quat_b, float), np.asarray(size_b, float) / 2
    low_a = float(np.min(quat_rotate(np.broadcast_to(qa, (8, 4)), _CORNERS * ha)[:, 2]) + pa[2])
    high_b = float(np.max(quat_rotate(np.broadcast_to(qb, (8, 4)), _CORNERS * hb)[:, 2]) + pb[2])
    gap = low_a - high_b
    if not rel.gap_min <= gap <= rel.gap_max:
        return None
    # b's upward face: the axis of b's frame nearest world up
    up_in_b = quat_conj_rotate(qb, np.array([0.0, 0.0, 1.0]))
    axis = int(np.argmax(np.abs(up_in_b)))
    if abs(up_in_b[axis]) < np.cos(rel.max_tilt):
        return None
    centre = quat_conj_rotate(qb, pa - pb)
    if float(np.dot(centre, up_in_b)) <= 0:       # a's centre below b's centre: not on top
        return None
    for k in range(3):
        if k != axis and abs(centre[k]) > hb[k] - rel.inset:
            return None
    return gap


def on_top_approach(pos_a, quat_a, size_a, pos_b, quat_b, size_b, rel: OnTopOfDef) -> np.ndarray:
    """Frame by frame, whether a is being set on b (``on_top_of``'s approach,
    ``rules/unknown.yaml``, ``relations.on_top_of.approach_*``): over b's upward face (within
    ``max_tilt`` of horizontal), its centre, seen from b's frame, at least ``approach_inset``
    inside that face's edges, and a's lowest point from ``gap_min`` up to ``approach_height``
    times a's own height above b's highest point.

    Poses are arrays of frames: centres (n, 3) and quaternions (n, 4); sizes as for
    :func:`on_top_gap`. Returns a bool array (n,).

    >>> from vrdemo.reasoner.rules import load_rules
    >>> top = load_rules().unknown.on_top_of
    >>> up, box = [(0.0, 0.0, 0.0, 1.0)] * 3, (0.05, 0.05, 0.05)
    >>> a = [(0, 0, 0.09), (0, 0, 0.2), (0.02, 0, 0.09)]      # 15 mm above; 125 mm; beside
    >>> on_top_approach(a, up, box, [(0, 0, 0.025)] * 3, up, box, top).tolist()
    [True, False, False]
    """
    pa, qa = np.atleast_2d(np.asarray(pos_a, float)), np.atleast_2d(np.asarray(quat_a, float))
    pb, qb = np.atleast_2d(np.asarray(pos_b, float)), np.atleast_2d(np.asarray(quat_b, float))
    ha, hb = np.asarray(size_a, float) / 2, np.asarray(size_b, float) / 2
    za = quat_rotate(qa[:, None, :], _CORNERS[None] * ha)[..., 2]          # (n, 8)
    zb = quat_rotate(qb[:, None, :], _CORNERS[None] * hb)[..., 2]
    low_a = za.min(axis=1) + pa[:, 2]
    height_a = za.max(axis=1) - za.min(axis=1)
    gap = low_a - (zb.max(axis=1) + pb[:, 2])
    ok = (gap >= rel.gap_min) & (gap <= rel.approach_height * height_a)
    up_in_b = quat_conj_rotate(qb, np.array([0.0, 0.0, 1.0]))             # (n, 3)
    axis = np.argmax(np.abs(up_in_b), axis=1)
    rows = np.arange(len(axis))
    ok &= np.abs(up_in_b[rows, axis]) >= np.cos(rel.max_tilt)
    centre = quat_conj_rotate(qb, pa - pb)
    ok &= np.einsum("ij,ij->i", centre, up_in_b) > 0
    inside = np.abs(centre) <= hb - rel.approach_inset
    inside[rows, axis] = True
    return ok & inside.all(axis=1)


class _Poses:
    """The objects' poses at some frames of a recording, kept in one pass over its chunks: every
    frame of the holds that end in a release (for the relations' approaches), and the settle
    frames (for the effects)."""

    def __init__(self, want: np.ndarray):
        self.frames = np.flatnonzero(want)
        self.pos: list = []
        self.quat: list = []
        self._pos = self._quat = None

    def take(self, base: int, chunk) -> None:
        lo, hi = np.searchsorted(self.frames, [base, base + len(chunk)])
        if hi > lo:
            i = self.frames[lo:hi] - base
            self.pos.append(np.array(chunk.obj_pos[i], float))
            self.quat.append(np.array(chunk.obj_quat[i], float))

    def _done(self):
        if self._pos is None:
            self._pos = np.concatenate(self.pos) if self.pos else np.zeros((0, 0, 3))
            self._quat = np.concatenate(self.quat) if self.quat else np.zeros((0, 0, 4))
        return self._pos, self._quat

    def __contains__(self, f) -> bool:
        k = int(np.searchsorted(self.frames, f))
        return k < len(self.frames) and self.frames[k] == f and k < len(self._done()[0])

    def __getitem__(self, f):
        pos, quat = self._done()
        k = int(np.searchsorted(self.frames, f))
        return pos[k], quat[k]

    def span(self, s: int, e: int):
        """``(pos (n, O, 3), quat (n, O, 4))`` of frames ``s..e``, or None unless all are kept."""
        pos, quat = self._done()
        lo, hi = np.searchsorted(self.frames, [s, e + 1])
        if hi - lo != e - s + 1 or hi > len(pos):
            return None
        return pos[lo:hi], quat[lo:hi]


@dataclass(frozen=True)
class _Release:
    hand: str
    part: int            # object index
    frame: int           # the first frame the hand no longer holds it
    hold_start: int      # the first frame of the hold


def _releases(result) -> list[_Release]:
    """Every frame where a hand lets go of a part that no hand holds in that frame."""
    ih = np.asarray(result.in_hand)
    out = []
    for k, h in enumerate(result.header.hands):
        col = ih[:, k]
        for f in np.flatnonzero((col[:-1] >= 0) & (col[1:] != col[:-1])) + 1:
            part = int(col[f - 1])
            if (ih[f] == part).any():             # handed over: still held
                continue
            s = f - 1
            while s > 0 and col[s - 1] == part:
                s -= 1
            out.append(_Release(h, part, int(f), int(s)))
    return sorted(out, key=lambda r: (r.frame, r.hand))


def _settle_frame(result, r: _Release, settle: float) -> int:
    """The frame the part's effect is read at: ``settle`` s after the release, or the frame before
    a hand holds it again, or the last frame."""
    t = result.t
    f = int(np.searchsorted(t, t[r.frame] + settle - 1e-9))
    f = min(f, len(t) - 1)
    again = np.flatnonzero((np.asarray(result.in_hand)[r.frame:f + 1] == r.part).any(axis=1))
    if len(again):
        f = max(r.frame, r.frame + int(again[0]) - 1)
    return f


class _Assemblies:
    """Which objects are joined, snap after snap (union-find over object indices)."""

    def __init__(self, n: int):
        self.parent = list(range(n))

    def find(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def join(self, i: int, j: int):
        self.parent[self.find(i)] = self.find(j)


def _snap_objects(snap: dict, index: dict) -> list[int]:
    return [index[c.split(".", 1)[0]] for c in snap.get("connectors") or [] if c.split(".", 1)[0] in index]


def _segment_at(segments: list[Segment], frame: int, lo: int) -> Segment | None:
    """The channel's segment holding ``frame``, else the last one ending in ``lo..frame``."""
    best = None
    for s in segments:
        if s.start <= frame <= s.end:
            return s
        if lo <= s.end <= frame and (best is None or s.end > best.end):
            best = s
    return best


def release_effects(result, rules: Rules, poses: dict, *, explained: bool = False) -> list[UnknownSegment]:
    """Kind 2: every release whose effect no activity around it produces (with ``explained``:
    every release, the explained ones too, ``why`` saying so). ``poses`` maps frame index ->
    ``(obj_pos (O, 3), obj_quat (O, 4))``, for the frames :func:`_settle_frame` reads; kept by
    :func:`unknown_segments` for every frame of the holds too, it gives an unexplained
    ``on_top_of`` its approach's span (a plain dict: the releasing hand's segment)."""
    unk = _unknown_def(rules)
    header = result.header
    ids = [o.id for o in header.objects]
    index = {o: i for i, o in enumerate(ids)}
    sizes = [o.size for o in header.objects]
    snaps = sorted(result.snaps, key=lambda s: s["t"])
    by_channel: dict[str, list[Segment]] = {}
    for s in result.segments:
        by_channel.setdefault(s.channel, []).append(s)
    out = []
    for r in _releases(result):
        t_rel = float(result.t[r.frame])
        seg = _segment_at(by_channel.get(r.hand, []), r.frame - 1, r.hold_start)
        if seg is None:             # no activity in the whole hold: kind 1 speaks of its frames
            continue
        asm = _Assemblies(len(ids))
        joined = False
        for sn in snaps:
            objs = _snap_objects(sn, index)
            if sn["t"] > t_rel + unk.snap_window:
                break
            if len(objs) == 2:
                if abs(sn["t"] - t_rel) <= unk.snap_window and r.part in objs:
                    joined = True
                asm.join(*objs)
        if not joined:              # a snap of the part's sub-assembly at the release joins it too
            for sn in snaps:
                objs = _snap_objects(sn, index)
                if abs(sn["t"] - t_rel) <= unk.snap_window and any(asm.find(o) == asm.find(r.part) for o in objs):
                    joined = True
        f = _settle_frame(result, r, unk.settle)
        effect = None
        for e in unk.effects:
            if e.test == "snap":
                if joined:
                    effect = {"effect": e.name, "relation": None, "objects": [ids[r.part]]}
            elif e.test == "relation":
                hit = _on_top(r.part, f, poses, sizes, asm, unk.on_top_of)
                if hit is not None:
                    other, gap = hit
                    effect = {"effect": e.name, "relation": e.relation, "objects": [ids[r.part], ids[other]],
                              "gap_m": round(gap, 4) + 0.0, "frame": f}
            else:
                effect = {"effect": e.name, "relation": None, "objects": [ids[r.part]]}
            if effect is not None:
                break
        # the activities around the release: the releasing hand's, and the two-hand ones of the hold
        acts = [(seg.activity, "hand")]
        acts += [(s.activity, "both") for s in by_channel.get("both", [])
                 if s.start <= r.frame - 1 and s.end >= r.hold_start and ids[r.part] in s.objects]
        # the act whose effect it is: for a relation, the frames of the hold up to the release in
        # which its approach holds (the part already being set on the other), from the first
        # (otherwise, or where it does not hold at the release, the releasing hand's segment)
        start, end = seg.start, seg.end
        first = None
        if effect["relation"] == "on_top_of":
            first = _approach_start(r, index[effect["objects"][1]], poses, sizes, unk.on_top_of)
        if first is not None:
            start, end = first, r.frame - 1
            acts += [(s.activity, "hand") for s in by_channel.get(r.hand, [])
                     if s.start <= end and s.end >= start and s is not seg]
        produced: dict[str, list[str]] = {}
        for name, scope in acts:
            try:
                eff = rules.activity(name, scope).produces
            except KeyError:        # an activity the rules do not define (learnt): declares nothing
                eff = ()
            for x in eff:
                produced.setdefault(x, []).append(name)
        names = list(dict.fromkeys(a for a, _ in acts))
        what = (f"{effect['relation']}({', '.join(effect['objects'])})" if effect["relation"]
                else f"{effect['effect']} ({effect['objects'][0]})")
        if effect["effect"] in produced:
            if explained:
                out.append(UnknownSegment(r.hand, start, end, float(result.t[start]), float(result.t[end]),
                                          tuple(effect["objects"]), None, effect,
                                          f"explained: {', '.join(produced[effect['effect']])} produces {what}",
                                          seg.activity))
            continue
        since = (f"; it was being set on {effect['objects'][1]} from {float(result.t[start]):.2f} s"
                 if first is not None else "")
        out.append(UnknownSegment(
            r.hand, start, end, float(result.t[start]), float(result.t[end]), tuple(effect["objects"]), None,
            effect, f"letting go of {ids[r.part]} at {t_rel:.2f} s left {what}, an effect none of "
            f"{', '.join(names)} produces{since}", seg.activity))
    return out


def _approach_start(r: _Release, other: int, poses, sizes, rel: OnTopOfDef) -> int | None:
    """The first frame of the run of frames, ending at the release's last frame held, in which
    ``on_top_of(part, other)``'s approach holds (None when it does not hold there, or the poses
    of the hold were not kept)."""
    span = poses.span(r.hold_start, r.frame - 1) if isinstance(poses, _Poses) else None
    if span is None or sizes[r.part] is None or sizes[other] is None:
        return None
    pos, quat = span
    ok = on_top_approach(pos[:, r.part], quat[:, r.part], sizes[r.part], pos[:, other], quat[:, other],
                         sizes[other], rel)
    if not ok[-1]:
        return None
    off = np.flatnonzero(~ok)
    return r.hold_start + (int(off[-1]) + 1 if len(off) else 0)


def _on_top(part: int, frame: int, poses: dict, sizes, asm: _Assemblies, rel: OnTopOfDef):
    """``(other, gap)`` for the part ``on_top_of`` which ``part`` lies at ``frame`` (the smallest gap
    of those it holds for), or None. Parts of its own sub-assembly are not others."""
    if sizes[part] is None or frame not in poses:
        return None
    pos, quat = poses[frame]
    best = None
    for b, size in enumerate(sizes):
        if b == part or size is None or asm.find(b) == asm.find(part):
            continue
        gap = on_top_gap(pos[part], quat[part], sizes[part], pos[b], quat[b], size, rel)
        if gap is not None and (best is None or abs(gap) < abs(best[1])):
            best = (b, gap)
    return best


# --- both kinds ---------------------------------------------------------------------------------

def unknown_segments(result, rules: Rules | None = None, recording_path=None, *, model=None,
                     explained: bool = False) -> list[UnknownSegment]:
    """The segments of ``result`` (a :class:`~.pipeline.ReasonResult`) no known activity explains.

    ``rules`` are those the result was recognised with (default: the packaged
    rules); they say what makes a segment unknown (``unknown:``). The
    recording (``recording_path``, default ``result.source``) is read once
    more, for the attribute values of the frames labelled no activity and the
    parts' poses after each release. ``model``, when given, is the model the
    result came from: a combination it has learnt an activity for is not
    unknown. ``explained`` adds every release whose effect is explained, its
    ``why`` starting "explained:". In order of start frame, then channel.
    """
    from .attributes import compute_attributes
    from .recording import open_recording
    from .rules import packaged_rules
    from .tree.codes import frame_codes

    rules = rules or packaged_rules()
    unk = _unknown_def(rules)
    path = recording_path or result.source
    if not path:
        raise ValueError("unknown_segments: the result names no recording; give recording_path")
    want = np.zeros(result.frames, bool)
    for r in _releases(result):
        want[r.hold_start:r.frame] = True           # the hold, for the relations' approaches
        want[_settle_frame(result, r, unk.settle)] = True
    poses = _Poses(want)
    rep = result.report
    rec = open_recording(path, allow_truncated=bool(getattr(rep, "truncated", False)),
                         skip_bad_frames=bool(getattr(rep, "skipped", None)))
    base = 0

    def chunks():
        nonlocal base
        for c in rec.chunks():
            poses.take(base, c)
            base += len(c)
            yield c

    hand, both = [], []
    for a in compute_attributes(rec.header, chunks(), rules.thresholds):
        h, b = frame_codes(a)
        hand.append(np.asarray(h))
        both.append(np.asarray(b))
    H = len(result.header.hands)
    hand_codes = np.concatenate(hand) if hand else np.zeros((0, H), int)
    both_codes = np.concatenate(both) if both else np.zeros(0, int)
    if len(hand_codes) != result.frames:
        raise ValueError(f"{path}: {len(hand_codes)} frames, the result has {result.frames}: "
                         f"not the recording the result was made from")
    out = pattern_runs(result, rules, hand_codes, both_codes, model) + release_effects(
        result, rules, poses, explained=explained)
    order = {h: k for k, h in enumerate((*result.header.hands, "both"))}
    return sorted(out, key=lambda u: (u.start, order.get(u.channel, 9), u.end))
