"""Recognition after the attributes, one object for a file and a stream; the online recogniser.

:class:`Recogniser` runs the stages after the attributes (the compiled
trees, the onset refinement, the pair's Moving, the segmenter) over chunks
of attributes (:func:`~.pipeline.reason` feeds a whole recording so) or
one frame at a time (:class:`OnlineRecogniser`, beside a headset or a
robot: the attributes' streaming form, then the same object). A frame's
labels come out ``speed_window / 2 + onset_max_back`` seconds (and a frame)
after it went in (:attr:`OnlineRecogniser.lookahead_s`): the centred speed
window needs that much of the future, and a movement's first frames are only
known to be its onset once the movement is recognised. The labels, the hand
attributes (as the attribute stage made them), which labels the onset stage
refined and the segments are the same either way (tests/test_online.py).
"""
from __future__ import annotations

from collections import deque
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from .attributes import FrameInput, StreamingAttributes, frame_inputs
from .onsets import OnsetRefiner, hand_attributes, moving_of, pair_moving
from .records import Attributes, Chunk, Header, Segment
from .segments import Segmenter
from .tree import ActivityModel, both_code, hand_code

__all__ = ["Recogniser", "OnlineRecogniser", "FrameLabels", "FrameInput", "REFINED_BY"]

#: The stage that may give a frame another label than the definitions give its attributes (the
#: trees' label), per kind of channel: where a hand's movement begins and ends (:mod:`.onsets`), and
#: so where the pair moves.
REFINED_BY = {"hand": "onsets", "both": "onsets"}


class FrameLabels(NamedTuple):
    """The activities of one frame, its hand attributes, and which labels a later stage decided.

    A named tuple: made once per frame, so it must be cheap. The hand
    attributes are the frame's as the attribute stage made them, as the
    batch pipeline writes them; ``refined`` says, per hand and then for the
    two-hand channel, the stage that gave the frame its label
    (:data:`~.pipeline.REFINED_BY`), or None where the label is the
    definitions' of the frame's attributes.
    """
    line: int
    t: float
    hands: tuple            # activity name per hand
    both: str | None        # two-hand activity, or None
    moving: tuple           # per hand: Moving is Move
    in_hand: tuple          # per hand: the object index in hand, -1 Null
    acted_on: tuple         # per hand: the object index acted on, -1 Null
    closed: tuple           # per hand: HandState is Close
    refined: tuple          # per hand, then the two hands: the refining stage's name, or None


# FrameLabels(...) runs the named tuple's generated __new__, a Python function that binds each field
# by name; a frame's labels are a full row, so the tuple is made directly: the same value, half the cost.
_labels = tuple.__new__


class Recogniser:
    """The stages after the attributes, for a file and for a stream: trees, onsets, the pair, segments.

    One object, two ways in on the same state: :meth:`push_chunk` takes a
    chunk of attributes (the batch pipeline, :func:`~.pipeline.reason`, feeds
    a recording this way, the stages compiled over whole chunks) and
    :meth:`push_frame` one frame's (the online recogniser). Either way a
    frame comes out once its labels are final: the onset stage may give a
    movement's first frames back (``onset_max_back`` frames), so a frame
    waits for that many after it. Each frame comes out with the trees'
    codes (the definitions' labels of its attributes) beside the final ones;
    where they differ, the onset stage decided (:data:`~.pipeline.REFINED_BY`).
    ``min_frames`` > 1 smooths the segments (each then comes out up to that
    many frames later).
    """

    def __init__(self, header: Header, model: ActivityModel, min_frames: int = 1):
        self.model = model
        H = len(header.hands)
        self.seg = Segmenter(model.classes, header.hands, tuple(o.id for o in header.objects), min_frames)
        self.onsets = OnsetRefiner.from_rules(model.rules, model.classes, header.rate_hz, H)
        self.moves = moving_of(model.rules, model.classes)
        self.hand_table = model.code_tables["hand"].tolist()
        self.both_table = model.code_tables["both"].tolist()
        self.names = model.classes + [None]     # code -1 (no activity) picks None
        self.held: deque = deque()        # frames waiting for their onset decision, with the trees' codes
        self._final_c = np.zeros((0, H), np.int64)   # refined hand codes of the held chunks' first frames

    # --- a chunk at a time (the batch pipeline) --------------------------------------------------

    def push_chunk(self, a: Attributes | None) -> tuple[list[tuple], list[Segment]]:
        """A chunk of attributes (None: the recording has ended): the chunks now final, each ``(attributes,
        hand codes, two-hand codes, the trees' hand codes, the trees' two-hand codes)``, and the
        segments that ended.

        The attributes come out as the attribute stage made them; where the
        onset stage gave a hand's frame another label, the hand codes differ
        from the trees', and the two-hand code is the trees' for the pair's
        Moving as the hands' labels have it (:func:`.onsets.pair_moving`).
        """
        model, onsets = self.model, self.onsets
        if a is not None:
            hc, bc = model.label_codes(a)
            self.held.append((a, hc, bc))
            c, _ = onsets.push_chunk(hc, a.edge_speed, a.edge_angular, hand_attributes(a))
        else:                                  # every frame is final
            c, _ = onsets.flush()
        self._final_c = final_c = np.concatenate([self._final_c, c])
        out, segs = [], []
        while self.held and len(final_c) >= len(self.held[0][0]):
            a0, hd, bd = self.held.popleft()
            n = len(a0)
            c = final_c[:n]
            paired = replace(a0, both_moving=pair_moving(c, a0.moving, self.moves))   # for the label, not written
            both = model.label_codes(paired)[1]
            out.append((a0, c, both, hd, bd.astype(np.int16)))
            segs += self.seg.push_chunk(a0.t, c, both, a0.in_hand, a0.acted_on)
            final_c = final_c[n:]
        self._final_c = final_c
        if a is None:
            segs += self.seg.flush()
        return out, segs

    # --- a frame at a time (the stream) ----------------------------------------------------------

    def _codes(self, a):
        mv, ih, ao, cl = rows = a.moving, a.in_hand, a.acted_on, a.closed
        ht = self.hand_table
        hc = [ht[hand_code(mv[h], ih[h], ao[h], cl[h])] for h in range(len(mv))]
        if a.both_valid:
            bc = self.both_table[both_code(a.both_moving, a.close, a.collide, a.connect)]
        else:
            bc = -1
        return hc, bc, rows, a.edge_speed, a.edge_angular

    def _finish(self, a, bd, hd, hc) -> tuple[FrameLabels, list[Segment]]:
        """A frame the onset stage has finished: its hand codes ``hc``, the trees' ``hd`` and ``bd``."""
        bc = bd
        if a.both_valid and hc != hd:             # the pair moves as the hands' labels have it
            bc = self.both_table[both_code(pair_moving(hc, a.moving, self.moves), a.close, a.collide, a.connect)]
        segs = self.seg.push(a.t, hc, bc, a.in_hand, a.acted_on)
        names = self.names
        by, by_both = REFINED_BY["hand"], REFINED_BY["both"]
        refined = tuple([by if x != y else None for x, y in zip(hc, hd)]) + (by_both if bc != bd else None,)
        return _labels(FrameLabels, (a.line, a.t, tuple([names[c] for c in hc]), names[bc],
                                     a.moving, a.in_hand, a.acted_on, a.closed, refined)), segs

    def push_frames(self, attrs, flush: bool = False) -> tuple[list[FrameLabels], list[Segment]]:
        """Frames' attributes (:class:`~.attributes.FrameAttributes`, in order; ``flush``: the recording
        has ended): the labels of the frames now final, and the segments that ended."""
        labels, segs = [], []
        if not attrs and not flush:
            return labels, segs
        onsets = self.onsets
        final = []                        # hand codes and attributes of the frames whose onsets are known
        for a in attrs:
            hc, bc, at, sp, an = self._codes(a)
            self.held.append((a, bc, hc))
            done = onsets.push(hc, sp, an, at)
            if done is not None:
                final.append(done)
        if flush:
            final += onsets.flush_frames()
        for codes, _ in final:
            lab, s = self._finish(*self.held.popleft(), codes)
            labels.append(lab)
            segs += s
        if flush:
            segs += self.seg.flush()
        return labels, segs


class OnlineRecogniser:
    """Streaming attributes and the :class:`Recogniser` of one recording, frame by frame.

    ``min_frames`` > 1 smooths the segments as :func:`~.pipeline.reason`
    does (each segment then comes out up to that many frames later).

    >>> import numpy as np
    >>> from vrdemo.reasoner.tree import load_model
    >>> from vrdemo.reasoner.records import Header, ObjectSpec
    >>> from vrdemo.reasoner.rules import load_rules
    >>> header = Header(90.0, ("left", "right"), (ObjectSpec("rod_1", "rod", (0.02, 0.02, 0.3)),))
    >>> rec = OnlineRecogniser(header, load_model(None, load_rules()))
    >>> hands, upright = np.array([[0.0, 0.0, 1.0], [0.3, 0.0, 1.0]]), np.tile([0.0, 0.0, 0.0, 1.0], (2, 1))
    >>> rod = np.array([[0.5, 0.0, 0.8]])
    >>> out = [rec.push(FrameInput(i / 90, hands, upright, (0, 0), rod, upright[:1])) for i in range(270)]
    >>> labels, segments = rec.flush()
    >>> sum(len(lab) for lab, _ in out), len(labels), round(rec.lookahead_s * 90)   # 50 frames behind
    (220, 50, 50)
    >>> labels[-1].hands, [(s.channel, s.activity, s.frames) for s in segments]
    (('Idle', 'Idle'), [('left', 'Idle', 270), ('right', 'Idle', 270)])
    """

    def __init__(self, header: Header, model: ActivityModel, min_frames: int = 1):
        self.attrs = StreamingAttributes(header, model.rules.thresholds)
        self.stages = Recogniser(header, model, min_frames)
        self.rate_hz = header.rate_hz
        self.pushed = 0                   # frames pushed, and frames whose labels are out
        self.labelled = 0

    @property
    def lookahead_s(self) -> float:
        """How long after a frame (in the recording's time) its labels come out, at most: the centred
        speed window's half (the attributes wait for the frames after it), the onset stage's walk
        back (``onset_max_back`` frames), and the frame that completes the window. Segments come
        ``min_frames`` frames later still."""
        return self.attrs.half_w + (self.stages.onsets.max_back + 1) / self.rate_hz

    @property
    def snaps(self) -> list[dict]:
        """The joins so far, as :attr:`~.pipeline.ReasonResult.snaps` gives them: each ``t``,
        ``frame``, ``connectors`` and ``derived`` (from the connector mechanism, where the
        recording logs no snap events)."""
        return list(self.attrs.engine.snaps)

    @property
    def withdrawn(self) -> list[dict]:
        """The joins derived before the recording's first snap event, withdrawn there."""
        return list(self.attrs.engine.withdrawn)

    def push(self, frame: FrameInput) -> tuple[list[FrameLabels], list[Segment]]:
        """One frame in; the labels of the frames now known and the segments that ended."""
        self.pushed += 1
        labels, segs = self.stages.push_frames(self.attrs.push(frame))
        self.labelled += len(labels)
        return labels, segs

    def push_chunk(self, chunk: Chunk) -> tuple[list[FrameLabels], list[Segment]]:
        """Every frame of a recording's chunk, one after the other (a recording replayed online)."""
        labels, segs = [], []
        for f in frame_inputs(chunk):
            lab, s = self.push(f)
            labels += lab
            segs += s
        return labels, segs

    def flush(self) -> tuple[list[FrameLabels], list[Segment]]:
        """The recording has ended: the labels and segments still held back."""
        labels, segs = self.stages.push_frames(self.attrs.flush(), flush=True)
        self.labelled += len(labels)
        return labels, segs
