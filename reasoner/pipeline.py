"""One pass over a recording: read, attributes, tree, onsets, segments, and the outputs.

The batch form of the stages, chunk by chunk: the attributes
(:func:`~.attributes.compute_attributes`), the trees' labels
(:meth:`~.model.ActivityModel.label_codes`), the onsets
(:class:`~.onsets.OnsetRefiner`), the pair's rests
(:class:`~.rests.RestRefiner`) and the segments
(:class:`~.segments.Segmenter`). The online recogniser
(:mod:`.online`) runs the same stages one frame at a time. The recording is
streamed (memory stays bounded however long it is); only per-frame activity
codes and object indices (a few bytes a frame) are kept, for the result.
"""
from __future__ import annotations

import csv
from collections import deque
from dataclasses import dataclass, field
from itertools import chain
from pathlib import Path

import numpy as np

from .atomic import AtomicFile
from .attributes import AttributeEngine, compute_attributes
from .onsets import HAND_FIELDS, OnsetRefiner, hand_attributes, with_hand_attributes
from .rests import PAIR_FLAGS, RestRefiner, pair_flags, pair_rest, with_pair_flags
from .tree import ActivityModel
from .recording import open_recording
from .records import Header, ReadReport, Segment
from .segments import Segmenter, sort_segments

__all__ = ["ReasonResult", "reason", "FRAME_COLUMNS", "recording_id"]


def recording_id(path) -> str:
    """A recording's name in the facts and task graph IRIs: its file name up to the first dot.

    >>> recording_id("/data/truss_p1.jsonl.gz")
    'truss_p1'
    """
    return Path(str(path)).name.split(".")[0]


@dataclass
class ReasonResult:
    header: Header
    report: ReadReport
    classes: list[str]
    t: np.ndarray                    # (n,)
    line: np.ndarray                 # (n,)
    hand_codes: np.ndarray           # (n, H) index into classes
    both_codes: np.ndarray           # (n,) index into classes, -1: none
    in_hand: np.ndarray              # (n, H) object index, -1: none (as the onset stage wrote it)
    acted_on: np.ndarray             # (n, H) likewise
    segments: list[Segment]
    snaps: list[dict]
    truth: dict | None = None        # channel -> list of activity name or None, when present
    source: str = ""
    withdrawn: list[dict] = field(default_factory=list)   # joins derived, then withdrawn (:mod:`.attributes.engine`)

    @property
    def frames(self) -> int:
        return len(self.t)

    def labels(self, channel: str) -> list:
        """Activity names (or None) per frame of one channel."""
        if channel == "both":
            codes = self.both_codes
        elif channel in self.header.hands:
            codes = self.hand_codes[:, self.header.hands.index(channel)]
        else:
            return [None] * self.frames
        names = self.classes + [None]
        return [names[c] for c in codes.tolist()]


FRAME_COLUMNS = ["t", "left", "right", "both", "line"]


def _frame_header(hands) -> list[str]:
    cols = list(FRAME_COLUMNS)
    for h in hands:
        cols += [f"{h}_Moving", f"{h}_ObjectInHand", f"{h}_ObjectActedOn", f"{h}_HandState",
                 f"{h}_speed", f"{h}_angular_speed"]
    cols += ["ObjectDistance", "CollideFlag", "ConnectFlag", "distance"]
    return cols


def _fmt_float(x: float) -> str:
    return "" if x != x else f"{x:.4f}"


class _FramesCsv:
    def __init__(self, path, header: Header, classes):
        self.w = AtomicFile(path, "w", newline="", buffering=1 << 20)
        self.header = header
        self.names = list(classes) + [""]
        self.ids = [o.id for o in header.objects] + [""]
        self.csv = csv.writer(self.w.f, lineterminator="\n")
        self.csv.writerow(_frame_header(header.hands))

    def write(self, a, hand_codes, both_codes):
        hands = self.header.hands
        names, ids = self.names, self.ids
        H = len(hands)
        col = {h: k for k, h in enumerate(hands)}
        hc, bc = hand_codes.tolist(), both_codes.tolist()
        mv, ih, ao, cl = a.moving.tolist(), a.in_hand.tolist(), a.acted_on.tolist(), a.closed.tolist()
        sp, an = a.speed.tolist(), a.angular.tolist()
        bv, cs, co, cn, di = (a.both_valid.tolist(), a.close.tolist(), a.collide.tolist(),
                              a.connect.tolist(), a.distance.tolist())
        rows = []
        for k in range(len(a)):
            r = [f"{a.t[k]:.6f}",
                 names[hc[k][col["left"]]] if "left" in col else "",
                 names[hc[k][col["right"]]] if "right" in col else "",
                 names[bc[k]], int(a.line[k])]
            for h in range(H):
                r += ["Move" if mv[k][h] else "NotMove", ids[ih[k][h]], ids[ao[k][h]],
                      "Close" if cl[k][h] else "Open", f"{sp[k][h]:.4f}", f"{an[k][h]:.4f}"]
            if bv[k]:
                r += ["close" if cs[k] else "far", str(co[k]), str(cn[k]), _fmt_float(di[k])]
            else:
                r += ["", "", "", ""]
            rows.append(r)
        self.csv.writerows(rows)


def reason(path, model: ActivityModel, *, allow_truncated: bool = False,
           skip_bad_frames: bool = False, frames_csv=None, facts=None, rec_id: str | None = None,
           min_frames: int = 1, progress=None, chunk_frames: int = 4096) -> ReasonResult:
    """Recognise the activities of one recording.

    ``frames_csv`` and ``facts`` are optional output paths written during the
    same pass; each appears only when the whole run succeeds. ``progress`` is
    called with the number of frames done so far, now and then.
    """
    rules = model.rules
    rec = open_recording(path, allow_truncated=allow_truncated, skip_bad_frames=skip_bad_frames,
                         chunk_frames=chunk_frames)
    header = rec.header
    engine = AttributeEngine(header, rules.thresholds)
    H = len(header.hands)
    acc = {k: [] for k in ("t", "line", "hand", "both", "in_hand", "acted")}
    truth_q: deque = deque()
    truth_all: list = []
    has_truth = False
    names = model.classes + [None]
    sink = _FramesCsv(frames_csv, header, model.classes) if frames_csv else None
    segmenter = Segmenter(model.classes, header.hands, tuple(o.id for o in header.objects), min_frames)
    segments: list[Segment] = []

    def chunks():
        for c in rec.chunks():
            truth_q.append(c.truth)
            yield c

    def labelled():
        nonlocal has_truth
        done = 0
        attrs = compute_attributes(header, chunks(), rules.thresholds, engine)
        for a, hc, bc in _refined(attrs, model, header):
            tr = truth_q.popleft()
            has_truth = has_truth or any(x is not None for x in tr)
            truth_all.extend(tr)
            acc["t"].append(a.t)
            acc["line"].append(a.line)
            acc["hand"].append(hc.astype(np.int16))
            acc["both"].append(bc)
            acc["in_hand"].append(a.in_hand.astype(np.int16))
            acc["acted"].append(a.acted_on.astype(np.int16))
            segments.extend(segmenter.push_chunk(a.t, hc, bc, a.in_hand, a.acted_on))
            if sink is not None:
                sink.write(a, hc, bc)
            done += len(a)
            if progress is not None:
                progress(done)
            yield a, hc, bc

    def finish() -> ReasonResult:
        if acc["t"]:
            cat = {k: np.concatenate(v) for k, v in acc.items()}
        else:                                   # no frame: empty columns of the right shapes
            cat = {"t": np.zeros(0), "line": np.zeros(0, np.int64), "both": np.zeros(0, np.int16),
                   **{k: np.zeros((0, H), np.int16) for k in ("hand", "in_hand", "acted")}}
        t, hand, both, ih, ao = cat["t"], cat["hand"], cat["both"], cat["in_hand"], cat["acted"]
        segs = sort_segments(segments + segmenter.flush(), header.hands)
        truth = None
        if has_truth:
            # the reader hands out one dict per distinct truth value, repeated
            # frame after frame: look each run up once
            rows = []
            prev, r = object(), None            # no truth dict is this object
            for tr in truth_all:
                if tr is not prev:
                    prev, d = tr, tr or {}
                    r = (d.get("left"), d.get("right"), d.get("both"))
                rows.append(r)
            truth = {ch: list(col) for ch, col in zip(("left", "right", "both"), zip(*rows))}
        return ReasonResult(header, rec.report, model.classes, t, cat["line"], hand, both, ih, ao, segs,
                            list(engine.snaps), truth, str(path), list(engine.withdrawn))

    result = None
    try:
        if facts:
            from .knowledge.facts import write_facts
            labels: deque = deque()        # each chunk's labels, handed over in step

            read_all = False

            def attrs_iter():
                nonlocal read_all
                for a, hc, bc in labelled():
                    labels.append({
                        **{h: [names[c] for c in hc[:, k].tolist()] for k, h in enumerate(header.hands)},
                        "both": [names[c] for c in bc.tolist()]})
                    yield a
                read_all = True

            def labels_iter():
                while labels:
                    yield labels.popleft()

            def segments_iter():           # write_facts asks for them after every frame
                nonlocal result
                if not read_all:
                    raise RuntimeError("segments asked for before the last frame was read")
                result = finish()
                yield from result.segments

            write_facts(facts, header, attrs_iter(), labels_iter(), segments_iter(),
                        rec_id or recording_id(path))
        else:
            for _ in labelled():
                pass
        if result is None:
            result = finish()
        if sink is not None:
            sink.w.commit()
            sink = None
    finally:
        if sink is not None:
            sink.w.abort()
    return result


def _refined(attrs, model: ActivityModel, header: Header):
    """Attribute chunks as the onsets and the pair's rests refined them, with their labels, each held back
    until it is final.

    A movement recognised at the start of one chunk may give its onset
    frames back into the end of the chunk before (:class:`.onsets.OnsetRefiner`),
    so a chunk is yielded once its frames are final: ``onset_max_back``
    seconds of frames follow it. A chunk comes out with the hand attributes
    the onset stage gave its relabelled frames (every label true of its
    frame's attributes), the pair's Moving following its hands', and the
    model's two-hand labels of these attributes, their changes moved to the
    pair's rests (:mod:`.rests`, another ``2 * rest_shift`` seconds later)
    with the two-hand flags that stage wrote; everything written downstream
    (frames CSV, facts, segments, the result) takes them.
    """
    rests = RestRefiner.from_rules(model.rules, model.classes, header.rate_hz)
    th = model.rules.thresholds
    pending: deque = deque()                   # refined chunks whose two-hand labels are not final yet
    final_b = np.zeros(0, np.int64)            # final two-hand codes and flags of their first frames
    final_f = np.zeros((0, len(PAIR_FLAGS)), np.int64)
    for item in chain(_onsets_refined(attrs, model, header), [None]):
        if item is not None:
            a, hc, bc = item
            pending.append((a, hc))
            rest, speed = pair_rest(a.speed, a.angular, th)
            b, f = rests.push_chunk(bc, speed, rest, pair_flags(a))
        else:
            b, f = rests.flush()
        final_b, final_f = np.concatenate([final_b, b]), np.concatenate([final_f, f])
        while pending and len(final_b) >= len(pending[0][0]):
            a0, hc = pending.popleft()
            n = len(a0)
            yield with_pair_flags(a0, final_f[:n]), hc, final_b[:n].astype(np.int16)
            final_b, final_f = final_b[n:], final_f[n:]


def _onsets_refined(attrs, model: ActivityModel, header: Header):
    """Attribute chunks as the onsets refined them, with their labels (see :func:`_refined`)."""
    H = len(header.hands)
    onsets = OnsetRefiner.from_rules(model.rules, model.classes, header.rate_hz, H)
    pending: deque = deque()                   # attributes not final yet
    final_c = np.zeros((0, H), np.int64)       # refined hand codes and attributes of their first frames
    final_a = np.zeros((0, len(HAND_FIELDS), H), np.int64)
    for a in chain(attrs, [None]):
        if a is not None:
            hc, _ = model.label_codes(a)
            pending.append(a)
            c, at = onsets.push_chunk(hc, a.speed, hand_attributes(a))
        else:                                  # the recording has ended: every frame is final
            c, at = onsets.flush()
        final_c, final_a = np.concatenate([final_c, c]), np.concatenate([final_a, at])
        while pending and len(final_c) >= len(pending[0]):
            a0 = pending.popleft()
            n = len(a0)
            a0 = with_hand_attributes(a0, final_a[:n])
            yield a0, final_c[:n], model.label_codes(a0)[1]
            final_c, final_a = final_c[n:], final_a[n:]
