"""Online recognition: one frame in, labels and finished segments out.

The streaming counterpart of :func:`~.pipeline.reason`, for a recogniser
running beside a headset or a robot: attributes (streaming form), the
compiled trees (table look-ups), the onset refinement and the segmenter,
one frame at a time. A frame's labels come out ``speed_window / 2 +
onset_max_back`` seconds after it went in: the centred speed window needs
that much of the future, and a movement's first frames are only known to be
its onset once the movement is recognised. The labels, the hand attributes
(as the attribute stage made them), which labels the onset stage refined and
the segments are the same as :func:`~.pipeline.reason` gives for the whole
recording.
"""
from __future__ import annotations

from collections import deque
from typing import NamedTuple

from .attributes import FrameInput, StreamingAttributes, frame_inputs
from .onsets import OnsetRefiner, moving_of, pair_moving
from .pipeline import REFINED_BY
from .records import Chunk, Header, Segment
from .segments import Segmenter
from .tree import ActivityModel, both_code, hand_code

__all__ = ["OnlineRecogniser", "FrameLabels", "FrameInput"]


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


class OnlineRecogniser:
    """Streaming attributes, trees, onsets and segments of one recording, frame by frame.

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
    >>> sum(len(lab) for lab, _ in out), len(labels)      # a frame comes out 50 frames after it went in
    (220, 50)
    >>> labels[-1].hands, [(s.channel, s.activity, s.frames) for s in segments]
    (('Idle', 'Idle'), [('left', 'Idle', 270), ('right', 'Idle', 270)])
    """

    def __init__(self, header: Header, model: ActivityModel, min_frames: int = 1):
        self.attrs = StreamingAttributes(header, model.rules.thresholds)
        self.seg = Segmenter(model.classes, header.hands, tuple(o.id for o in header.objects),
                             min_frames)
        self.hand_table = model.code_tables["hand"].tolist()
        self.both_table = model.code_tables["both"].tolist()
        self.names = model.classes + [None]     # code -1 (no activity) picks None
        self.onsets = OnsetRefiner.from_rules(model.rules, model.classes, header.rate_hz, len(header.hands))
        self.held: deque = deque()        # frames waiting for their onset decision, with the trees' codes
        self.moves = moving_of(model.rules, model.classes)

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

    def _run(self, attrs, flush: bool):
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
        return labels, segs

    def push(self, frame: FrameInput) -> tuple[list[FrameLabels], list[Segment]]:
        """One frame in; the labels of the frames now known and the segments that ended."""
        return self._run(self.attrs.push(frame), flush=False)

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
        labels, segs = self._run(self.attrs.flush(), flush=True)
        segs += self.seg.flush()
        return labels, segs
