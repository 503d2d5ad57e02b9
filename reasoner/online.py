"""Online recognition: one frame in, labels and finished segments out.

The streaming counterpart of :func:`~.pipeline.reason`, for a recogniser
running beside a headset or a robot: attributes (streaming form), the
compiled trees (table look-ups), the onset refinement, the pair's rests and
the segmenter, one frame at a time. A frame's labels come out
``speed_window / 2 + onset_max_back + 2 * rest_shift`` seconds after it went
in: the centred speed window needs that much of the future, a movement's
first frames are only known to be its onset once the movement is
recognised, and a change of two-hand activity moves to the pair's rest
within ``rest_shift`` either way (:mod:`.rests`). The labels, the hand attributes
(as the onset stage rewrote them: every label true of its frame's
attributes, :mod:`.onsets`) and the segments are the same as
:func:`~.pipeline.reason` gives for the whole recording.
"""
from __future__ import annotations

from collections import deque
from typing import NamedTuple

from .attributes import FrameInput, StreamingAttributes, frame_inputs
from .onsets import OnsetRefiner
from .rests import RestRefiner, pair_rest
from .records import Chunk, Header, Segment
from .segments import Segmenter
from .tree import ActivityModel, both_code, hand_code

__all__ = ["OnlineRecogniser", "FrameLabels", "FrameInput"]


class FrameLabels(NamedTuple):
    """The activities of one frame and the hand attributes they are true of.

    A named tuple: made once per frame, so it must be cheap. The hand
    attributes are the frame's as the onset stage left them (a frame it gave
    to a movement moves, and acts on the movement's object where the
    movement's definition needs one), as the batch pipeline writes them.
    """
    line: int
    t: float
    hands: tuple            # activity name per hand
    both: str | None        # two-hand activity, or None
    moving: tuple           # per hand: Moving is Move
    in_hand: tuple          # per hand: the object index in hand, -1 Null
    acted_on: tuple         # per hand: the object index acted on, -1 Null
    closed: tuple           # per hand: HandState is Close


# FrameLabels(...) runs the named tuple's generated __new__, a Python function that binds each field
# by name; a frame's labels are a full row, so the tuple is made directly: the same value, half the cost.
_labels = tuple.__new__


class OnlineRecogniser:
    """Streaming attributes, trees, onsets, the pair's rests and segments of one recording, frame by frame.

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
    >>> sum(len(lab) for lab, _ in out), len(labels)      # a frame comes out 140 frames after it went in
    (130, 140)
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
        self.rests = RestRefiner.from_rules(model.rules, model.classes, header.rate_hz)
        self.th = model.rules.thresholds
        self.held: deque = deque()        # frames waiting for their onset decision
        self.resting: deque = deque()     # frames waiting for their two-hand label's rest decision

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
        return hc, bc, rows, a.speed

    def _onset_done(self, a, bc, hc, attrs):
        """A frame the onset stage has finished: its two-hand label, into the rest stage."""
        mv, ih, ao, cl = attrs
        if type(attrs) is not tuple:
            # Rewritten by the onset stage (or flushed): lists. Where it made a hand move, the
            # pair's Moving is its hands' (either moves). A frame it left is still the attribute
            # stage's tuples, whose pair's Moving is its hands' already.
            mv, ih, ao, cl = tuple(mv), tuple(ih), tuple(ao), tuple(cl)
            if a.both_valid and any(mv) != a.both_moving:
                bc = self.both_table[both_code(True, a.close, a.collide, a.connect)]
        self.resting.append((a, hc, mv, ih, ao, cl))
        rest, speed = pair_rest(a.speed, a.angular, self.th)
        return self.rests.push(bc, speed, rest, (a.close, a.collide, a.connect))

    def _finish(self, bc) -> tuple[FrameLabels, list[Segment]]:
        a, hc, mv, ih, ao, cl = self.resting.popleft()
        segs = self.seg.push(a.t, hc, bc, ih, ao)
        names = self.names
        return _labels(FrameLabels, (a.line, a.t, tuple([names[c] for c in hc]), names[bc],
                                     mv, ih, ao, cl)), segs

    def _run(self, attrs, flush: bool):
        labels, segs = [], []
        if not attrs and not flush:
            return labels, segs
        onsets = self.onsets
        final = []                        # hand codes and attributes of the frames whose onsets are known
        for a in attrs:
            hc, bc, at, sp = self._codes(a)
            self.held.append((a, bc))
            done = onsets.push(hc, sp, at)
            if done is not None:
                final.append(done)
        if flush:
            final += onsets.flush_frames()
        done = []                         # the two-hand codes of the frames whose rests are known
        for codes, at in final:
            d = self._onset_done(*self.held.popleft(), codes, at)
            if d is not None:
                done.append(d[0])
        if flush:
            done += [c for c, _ in self.rests.flush_frames()]
        for bc in done:
            lab, s = self._finish(bc)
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
