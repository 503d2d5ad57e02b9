"""Segments become the runs a plan is made of: fragments joined, two-hand runs absorbing one-hand ones.

Recognition leaves fragments (a Revolve of one frame between two
PinInHole runs) and labels both hands while a two-hand activity goes on. A
plan wants neither:

1. on the two-hand channel, a run shorter than its activity's
   ``min_duration`` (the rules) joins its neighbours (:func:`join_fragments`),
   and two runs of one kind on one pair with no other two-hand step between
   them, while the hands go on holding the pair's parts, are one
   (:func:`join_resumed`: an approach resumed after the parts drifted apart);
2. every frame of a two-hand run that is not idle is that run's: the
   one-hand runs are cut there (:func:`absorb_two_hand`);
3. the one-hand channels' fragments join their neighbours, as in 1; a
   grasp (the first Take of a stretch of runs holding one part) is no
   fragment however short: it is where the plan takes the part, and a
   two-hand run that overlaps a grasp starts after it;
4. a Take of the part the hand holds already is a pause, no step, and a
   two-hand idle run that only pauses between two runs of one kind joins
   them (:func:`drop_pauses`).

A fragment between two runs of one kind fuses them into one; otherwise it
joins the neighbour holding the same object, else the longer one; a
fragment with no neighbour on its channel (between two absorbed stretches)
is dropped. Runs only grow, so the order fragments are taken in (shortest
first) decides nothing but ties.
"""
from __future__ import annotations

import heapq
from dataclasses import replace
from typing import Callable, Sequence

from ..records import Segment
from ..rules import Rules

__all__ = ["consolidate_segments", "join_fragments", "join_resumed", "absorb_two_hand", "drop_pauses",
           "min_duration_of"]


def min_duration_of(rules: Rules) -> Callable[[Segment], float]:
    """``segment -> seconds``: the rules' ``min_duration`` of its activity in its scope (0 when unknown)."""
    table = {(a.name, a.scope): a.min_duration for a in rules.activities}

    def of(seg: Segment) -> float:
        scope = "both" if seg.channel == "both" else "hand"
        return table.get((rules.name_of(seg.activity), scope), 0.0)
    return of


def _key(s: Segment) -> tuple:
    return (s.activity, s.object_in_hand, s.objects, s.object_acted_on if s.object_in_hand is None else None)


def _duration(s: Segment, dt: float) -> float:
    return s.t_end - s.t_start + dt


def _fuse(a: Segment, b: Segment) -> Segment:
    """``a`` grown over ``b`` (which follows it): a's activity and objects."""
    return replace(a, end=b.end, t_end=b.t_end, object_acted_on=a.object_acted_on or b.object_acted_on)


def join_fragments(runs: Sequence[Segment], min_duration: Callable[[Segment], float],
                   dt: float = 0.0) -> list[Segment]:
    """The runs of one channel with every fragment joined to its neighbours.

    Parameters
    ----------
    runs : sequence of Segment
        One channel's runs, in frame order; runs that do not touch (a gap of
        frames between them) are no neighbours.
    min_duration : callable
        Seconds a run must last (``segment -> float``).
    dt : float
        Seconds of one frame (a run of one frame lasts ``dt``).

    Examples
    --------
    >>> runs = [Segment("both", "Revolve", 0, 9, 0.0, 0.9), Segment("both", "PinInHole", 10, 10, 1.0, 1.0),
    ...         Segment("both", "Revolve", 11, 20, 1.1, 2.0)]
    >>> [(s.activity, s.start, s.end) for s in join_fragments(runs, lambda s: 0.15, 0.1)]
    [('Revolve', 0, 20)]
    """
    runs = sorted(runs, key=lambda s: s.start)
    # fuse touching runs of one kind first
    seq: list[Segment] = []
    for s in runs:
        if seq and seq[-1].end + 1 == s.start and _key(seq[-1]) == _key(s):
            seq[-1] = _fuse(seq[-1], s)
        else:
            seq.append(s)
    run = dict(enumerate(seq))
    prev = {i: i - 1 if i > 0 and seq[i - 1].end + 1 == seq[i].start else None for i in run}
    nxt = {i: i + 1 if i + 1 < len(seq) and seq[i].end + 1 == seq[i + 1].start else None for i in run}
    heap = [(_duration(s, dt), i) for i, s in run.items() if _duration(s, dt) < min_duration(s)]
    heapq.heapify(heap)
    new_id = len(seq)

    def unlink(i):
        p, q = prev.pop(i), nxt.pop(i)
        del run[i]
        return p, q

    def merge(a, b, keep):
        """Replace touching runs a, b (a before b) by one run with ``keep``'s kind."""
        nonlocal new_id
        if keep == a:
            s = _fuse(run[a], run[b])
        else:
            s = replace(run[b], start=run[a].start, t_start=run[a].t_start)
        pa, _ = unlink(a)
        _, qb = unlink(b)
        k, new_id = new_id, new_id + 1
        run[k], prev[k], nxt[k] = s, pa, qb
        if pa is not None:
            nxt[pa] = k
        if qb is not None:
            prev[qb] = k
        if _duration(s, dt) < min_duration(s):
            heapq.heappush(heap, (_duration(s, dt), k))
        return k

    while heap:
        d, i = heapq.heappop(heap)
        if i not in run:
            continue
        s = run[i]
        p, q = prev[i], nxt[i]
        if p is None and q is None:
            unlink(i)                                  # a fragment alone: nothing to join
            continue
        if p is not None and q is not None and _key(run[p]) == _key(run[q]):
            k = merge(p, i, keep=p)
            merge(k, q, keep=k)
            continue
        if p is not None and q is not None:
            same = [n for n in (p, q) if run[n].object_in_hand == s.object_in_hand and s.object_in_hand]
            if len(same) == 1:
                into = same[0]
            else:
                into = p if _duration(run[p], dt) >= _duration(run[q], dt) else q
        else:
            into = p if p is not None else q
        if into == p:
            merge(p, i, keep=p)
        else:
            merge(i, q, keep=q)
    return sorted(run.values(), key=lambda s: s.start)


def join_resumed(both_runs: Sequence[Segment], hand_runs: Sequence[Segment], idle: frozenset[str]) -> list[Segment]:
    """Two-hand runs, a run resumed after a gap fused with the one before it.

    Two runs of one kind on one pair, with nothing but idle two-hand runs
    between them, are one run over the gap when every one-hand run in the gap
    holds one of the pair's parts: the hands neither let go nor took anything
    else, so the person went on with the same step (the parts came apart by
    more than ``alpha`` on the way, or a rod's end passed a hole before its
    carry went on).

    >>> both = [Segment("both", "Approach", 0, 9, 0.0, 0.9, objects=("rod", "node")),
    ...         Segment("both", "Approach", 20, 29, 2.0, 2.9, objects=("rod", "node"))]
    >>> hands = [Segment("right", "PutSomethingSomewhere", 0, 29, 0.0, 2.9, "rod")]
    >>> [(s.start, s.end) for s in join_resumed(both, hands, frozenset({"Idle"}))]
    [(0, 29)]
    """
    out: list[Segment] = []
    last = None                                  # index in ``out`` of the last run that is a step
    for b in sorted(both_runs, key=lambda s: s.start):
        if b.activity in idle:
            out.append(b)
            continue
        if last is not None:
            p = out[last]
            if _key(p) == _key(b) and p.end < b.start and all(
                    h.object_in_hand is not None and h.object_in_hand in p.objects
                    for h in hand_runs if h.start < b.start and p.end < h.end):
                out[last:] = [_fuse(p, b)]
                continue
        out.append(b)
        last = len(out) - 1
    return out


def absorb_two_hand(hand_runs: Sequence[Segment], two_hand: Sequence[Segment]) -> list[Segment]:
    """The one-hand runs cut where a two-hand run goes on (the two-hand run is the step there).

    >>> both = [Segment("both", "Approach", 5, 9, 0.5, 0.9, objects=("a", "b"))]
    >>> hand = [Segment("left", "Take", 0, 12, 0.0, 1.2, object_in_hand="a")]
    >>> [(s.start, s.end) for s in absorb_two_hand(hand, both)]
    [(0, 4), (10, 12)]
    """
    spans = sorted((b.start, b.end, b) for b in two_hand)
    out = []
    for s in hand_runs:
        pieces = [(s.start, s.end)]
        for b0, b1, _ in spans:
            if b0 > s.end or b1 < s.start:
                continue
            cut = []
            for a0, a1 in pieces:
                if a0 < b0:
                    cut.append((a0, min(a1, b0 - 1)))
                if a1 > b1:
                    cut.append((max(a0, b1 + 1), a1))
            pieces = cut
        for a0, a1 in pieces:
            out.append(replace(s, start=a0, end=a1, t_start=_time_at(s, a0), t_end=_time_at(s, a1)))
    return out


def _time_at(s: Segment, frame: int) -> float:
    """The time of a frame inside ``s``, by linear interpolation (frames are evenly spaced there)."""
    if s.end == s.start:
        return s.t_start
    return s.t_start + (s.t_end - s.t_start) * (frame - s.start) / (s.end - s.start)


def _grasps(runs: Sequence[Segment], take: frozenset[str]) -> list[tuple[int, int]]:
    """Frames ``(start, end)`` of the grasps of one hand: the first take run of each stretch of
    runs holding one part."""
    out, part, grasped = [], None, False
    for s in runs:
        if s.object_in_hand != part:
            part, grasped = s.object_in_hand, False
        if part and not grasped and s.activity in take:
            out.append((s.start, s.end))
            grasped = True
    return out


def _after_grasps(b: Segment, grasps) -> Segment:
    """``b`` starting after every grasp it overlaps (a grasp comes before the step needing the part)."""
    start = b.start
    for g0, g1 in sorted(grasps):
        if g0 <= b.end and start <= g1 < b.end:
            start = g1 + 1
    return b if start == b.start else replace(b, start=start, t_start=_time_at(b, start))


def consolidate_segments(segments: Sequence[Segment], rules: Rules, idle: frozenset[str],
                         rate_hz: float | None = None, take: frozenset[str] = frozenset({"Take"})
                         ) -> list[Segment]:
    """All channels' runs, consolidated for a plan (idle runs included, to be left out by the caller).

    Parameters
    ----------
    segments : sequence of Segment
        A recording's segments, every channel.
    rules : Rules
        ``min_duration`` of each activity.
    idle : frozenset of str
        Activities that are no step: an idle two-hand run absorbs nothing.
    rate_hz : float, optional
        Frames per second (a run of one frame lasts ``1 / rate_hz``).
    take : frozenset of str
        The activities that grasp a part (kept however short when they do).
    """
    take = frozenset(take)
    dt = 1.0 / rate_hz if rate_hz else 0.0
    of = min_duration_of(rules)
    channels: dict[str, list[Segment]] = {}
    for s in segments:
        channels.setdefault(s.channel, []).append(s)
    both = join_fragments(channels.pop("both", []), of, dt)
    for ch in channels:
        channels[ch].sort(key=lambda s: s.start)
    both = join_resumed(both, [s for runs in channels.values() for s in runs], idle)
    grasps = {ch: _grasps(runs, take) for ch, runs in channels.items()}
    # a part is grasped before the two-hand step that needs it: that step starts after the grasp
    both = [_after_grasps(b, [g for gs in grasps.values() for g in gs]) if b.activity not in idle else b
            for b in both]
    active = [b for b in both if b.activity not in idle]
    out = []
    for ch, runs in channels.items():
        def keep_grasps(s, grasps=grasps[ch]):
            grasping = s.activity in take and any(g0 <= s.end and s.start <= g1 for g0, g1 in grasps)
            return 0.0 if grasping else of(s)
        out += join_fragments(absorb_two_hand(runs, active), keep_grasps, dt)
    return drop_pauses(out, both, idle, take)


def drop_pauses(hand_runs: Sequence[Segment], both_runs: Sequence[Segment], idle: frozenset[str],
                take: frozenset[str]) -> list[Segment]:
    """Every channel's runs without pauses: a hand that goes on holding its part does nothing new.

    A one-hand ``take`` run of the part the hand held in its run before is
    left out, and two runs of one hand doing the same with the same part,
    with nothing else of that hand or of both hands between them, are one; a two-hand idle run between two touching two-hand runs of one
    kind, with no one-hand run left beside it, fuses them.

    >>> hand = [Segment("left", "Take", 0, 4, 0.0, 0.4, "rod"), Segment("left", "Take", 10, 14, 1.0, 1.4, "rod")]
    >>> both = [Segment("both", "Approach", 5, 9, 0.5, 0.9, objects=("rod", "node")),
    ...         Segment("both", "Idle", 10, 14, 1.0, 1.4, objects=("rod", "node")),
    ...         Segment("both", "Approach", 15, 19, 1.5, 1.9, objects=("rod", "node"))]
    >>> [(s.channel, s.activity, s.start, s.end) for s in drop_pauses(hand, both, frozenset({"Idle"}),
    ...                                                               frozenset({"Take"}))]
    [('left', 'Take', 0, 4), ('both', 'Approach', 5, 19)]
    """
    kept, held = [], {}
    two_hand = [b for b in both_runs if b.activity not in idle]
    for s in sorted(hand_runs, key=lambda s: (s.channel, s.start)):
        pause = s.activity in take and s.object_in_hand and held.get(s.channel) == s.object_in_hand
        held[s.channel] = s.object_in_hand
        if pause:
            continue
        prev = kept[-1] if kept else None
        if (prev is not None and prev.channel == s.channel and prev.activity not in idle
                and _key(prev) == _key(s)
                and not any(b.start <= s.start - 1 and prev.end + 1 <= b.end for b in two_hand)):
            kept[-1] = _fuse(prev, s)          # the same action, resumed after a pause: one step
        else:
            kept.append(s)
    busy = [s for s in kept if s.activity not in idle]
    seq: list[Segment] = []
    for b in sorted(both_runs, key=lambda s: s.start):
        seq.append(b)
        if len(seq) >= 3:
            p, m, q = seq[-3:]
            if (m.activity in idle and p.activity not in idle and _key(p) == _key(q)
                    and p.end + 1 == m.start and m.end + 1 == q.start
                    and not any(s.start <= m.end and m.start <= s.end for s in busy)):
                seq[-3:] = [_fuse(p, q)]
    return sorted(kept + seq, key=lambda s: (s.start, s.channel))
