"""One pass over a recording: read, attributes, tree, onsets, segments, and the outputs.

The batch form, chunk by chunk: the attributes
(:func:`~.attributes.compute_attributes`), then the one
:class:`~.online.Recogniser` of the stages after them (the trees' labels,
the onsets, the segments) fed those chunks; the online recogniser feeds the
same object one frame at a time. The recording is
streamed (memory stays bounded however long it is); only per-frame activity
codes and object indices (a few bytes a frame) are kept, for the result.

The attributes are written as the attribute stage made them: what the
recording gives, as given, and the rest as the rules derive it. A frame's
label is the trees' (its attributes' activity, by the definitions) unless a
later stage gave it another, and then the frames CSV and the facts say which
stage (:data:`REFINED_BY`).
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
from .online import REFINED_BY, Recogniser
from .tree import ActivityModel
from .recording import open_recording
from .records import Header, ReadReport, Segment
from .segments import sort_segments

__all__ = ["ReasonResult", "reason", "FRAME_COLUMNS", "REFINED_BY", "recording_id"]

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
    in_hand: np.ndarray              # (n, H) object index, -1: none (ObjectInHand as given or derived)
    acted_on: np.ndarray             # (n, H) likewise (ObjectActedOn)
    segments: list[Segment]
    snaps: list[dict]
    truth: dict | None = None        # channel -> list of activity name or None, when present
    source: str = ""
    withdrawn: list[dict] = field(default_factory=list)   # joins derived, then withdrawn (:mod:`.attributes.engine`)
    hand_defined: np.ndarray | None = None   # (n, H) the trees' hand codes (the definitions'), before the onsets
    both_defined: np.ndarray | None = None   # (n,) likewise for the two-hand channel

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

    def refined(self, channel: str) -> list:
        """Per frame of one channel: the stage that gave the frame its label (:data:`REFINED_BY`),
        or None where the label is the definitions' (the trees' label of its attributes)."""
        if channel == "both" and self.both_defined is not None:
            final, defined, by = self.both_codes, self.both_defined, REFINED_BY["both"]
        elif channel in self.header.hands and self.hand_defined is not None:
            k = self.header.hands.index(channel)
            final, defined, by = self.hand_codes[:, k], self.hand_defined[:, k], REFINED_BY["hand"]
        else:
            return [None] * self.frames
        return [by if x else None for x in (final != defined).tolist()]


FRAME_COLUMNS = ["t", "left", "right", "both", "line"]
#: Where a frame's value of an attribute came from, in the frames CSV's ``*_source`` columns.
GIVEN, DERIVED = "given", "derived"


def _frame_header(hands) -> list[str]:
    cols = list(FRAME_COLUMNS)
    cols += [f"{ch}_refined_by" for ch in (*hands, "both")]
    for h in hands:
        cols += [f"{h}_Moving", f"{h}_ObjectInHand", f"{h}_ObjectInHand_source", f"{h}_ObjectActedOn",
                 f"{h}_HandState", f"{h}_speed", f"{h}_angular_speed"]
    cols += ["ObjectDistance", "CollideFlag", "CollideFlag_source", "ConnectFlag", "ConnectFlag_source", "distance"]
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

    def write(self, a, hand_codes, both_codes, hand_defined, both_defined):
        hands = self.header.hands
        names, ids = self.names, self.ids
        H = len(hands)
        col = {h: k for k, h in enumerate(hands)}
        hc, bc = hand_codes.tolist(), both_codes.tolist()
        hby = (hand_codes != hand_defined).tolist()
        bby = (both_codes != both_defined).tolist()
        by_hand, by_both = REFINED_BY["hand"], REFINED_BY["both"]
        mv, ih, ao, cl = a.moving.tolist(), a.in_hand.tolist(), a.acted_on.tolist(), a.closed.tolist()
        sp, an = a.speed.tolist(), a.angular.tolist()
        bv, cs, co, cn, di = (a.both_valid.tolist(), a.close.tolist(), a.collide.tolist(),
                              a.connect.tolist(), a.distance.tolist())
        hg, cg, ng = a.held_given.tolist(), a.collide_given.tolist(), a.connect_given.tolist()
        src = (DERIVED, GIVEN)
        rows = []
        for k in range(len(a)):
            r = [f"{a.t[k]:.6f}",
                 names[hc[k][col["left"]]] if "left" in col else "",
                 names[hc[k][col["right"]]] if "right" in col else "",
                 names[bc[k]], int(a.line[k])]
            r += [by_hand if hby[k][h] else "" for h in range(H)]
            r.append(by_both if bby[k] else "")
            for h in range(H):
                r += ["Move" if mv[k][h] else "NotMove", ids[ih[k][h]], src[hg[k]], ids[ao[k][h]],
                      "Close" if cl[k][h] else "Open", f"{sp[k][h]:.4f}", f"{an[k][h]:.4f}"]
            if bv[k]:
                r += ["close" if cs[k] else "far", str(co[k]), src[cg[k]], str(cn[k]), src[ng[k]],
                      _fmt_float(di[k])]
            else:
                r += ["", "", "", "", "", ""]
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
    acc = {k: [] for k in ("t", "line", "hand", "both", "in_hand", "acted", "hand_defined", "both_defined")}
    truth_q: deque = deque()
    truth_all: list = []
    has_truth = False
    names = model.classes + [None]
    sink = _FramesCsv(frames_csv, header, model.classes) if frames_csv else None
    stages = Recogniser(header, model, min_frames)
    segments: list[Segment] = []

    def chunks():
        for c in rec.chunks():
            truth_q.append(c.truth)
            yield c

    def labelled():
        nonlocal has_truth
        done = 0
        for a in chain(compute_attributes(header, chunks(), rules.thresholds, engine), [None]):
            final, segs = stages.push_chunk(a)       # None: the recording has ended
            segments.extend(segs)
            for a0, hc, bc, hd, bd in final:
                tr = truth_q.popleft()
                has_truth = has_truth or any(x is not None for x in tr)
                truth_all.extend(tr)
                acc["t"].append(a0.t)
                acc["line"].append(a0.line)
                acc["hand"].append(hc.astype(np.int16))
                acc["both"].append(bc)
                acc["hand_defined"].append(hd.astype(np.int16))
                acc["both_defined"].append(bd.astype(np.int16))
                acc["in_hand"].append(a0.in_hand.astype(np.int16))
                acc["acted"].append(a0.acted_on.astype(np.int16))
                if sink is not None:
                    sink.write(a0, hc, bc, hd, bd)
                done += len(a0)
                if progress is not None:
                    progress(done)
                yield a0, hc, bc, hd, bd

    def finish() -> ReasonResult:
        if acc["t"]:
            cat = {k: np.concatenate(v) for k, v in acc.items()}
        else:                                   # no frame: empty columns of the right shapes
            cat = {"t": np.zeros(0), "line": np.zeros(0, np.int64), "both": np.zeros(0, np.int16),
                   "both_defined": np.zeros(0, np.int16),
                   **{k: np.zeros((0, H), np.int16) for k in ("hand", "in_hand", "acted", "hand_defined")}}
        t, hand, both, ih, ao = cat["t"], cat["hand"], cat["both"], cat["in_hand"], cat["acted"]
        segs = sort_segments(segments, header.hands)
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
                            list(engine.snaps), truth, str(path), list(engine.withdrawn),
                            cat["hand_defined"], cat["both_defined"])

    result = None
    try:
        if facts:
            from .knowledge.facts import write_facts
            labels: deque = deque()        # each chunk's labels, handed over in step

            read_all = False

            def attrs_iter():
                nonlocal read_all
                for a, hc, bc, hd, bd in labelled():
                    labels.append({
                        **{h: [names[c] for c in hc[:, k].tolist()] for k, h in enumerate(header.hands)},
                        "both": [names[c] for c in bc.tolist()],
                        "defined": {**{h: [names[c] for c in hd[:, k].tolist()] for k, h in enumerate(header.hands)},
                                    "both": [names[c] for c in bd.tolist()]}})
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
