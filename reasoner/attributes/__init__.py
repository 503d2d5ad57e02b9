"""Per-frame attributes (paper section 3.3, tables 1 and 3), batch and streaming.

Per hand: Moving, ObjectInHand, ObjectActedOn, HandState. For two hands
holding parts: ObjectDistance, Collide-flag, Connect-flag.

Moving uses smoothed linear *and* angular speed: both are measured over a
window of ``speed_window`` seconds centred on the frame (so a frame's
attributes are known ``speed_window / 2`` seconds after it was recorded) and
switch with hysteresis (``speed_on``/``speed_off``, ``angular_on``/
``angular_off``), so tracking jitter does not flicker it and a hand that
turns a part in place still counts as moving.

Two forms give identical results (a test checks it):

- :func:`compute_attributes` (:mod:`.batch`) works on whole
  :class:`~vrdemo.reasoner.records.Chunk` s of a recording (the form
  ``vrdemo reason`` uses), one kernel call per chunk for each stage;
- :class:`StreamingAttributes` (:mod:`.streaming`) takes one frame at a time
  (a :class:`FrameInput`; :func:`frame_inputs` makes them from a chunk) and
  returns the attributes of every frame whose window has become complete.

Each rule is defined once, as a compiled step of one frame (:mod:`.speeds`:
prefix sums and speeds; :mod:`.kernels`: distances to boxes, ObjectInHand,
ObjectActedOn, Moving's hysteresis, connectors, box overlap) and the two-hand attributes
as one function of the frames of one held pair (:mod:`.pairs`); the batch
form runs them frame after frame over a chunk and the streaming form on one
frame, so their numbers are the same bits. The state carried from frame to
frame is in :mod:`.engine`, with the sub-assemblies that snaps join: a
recording's snap events, or where it logs none, the joins of the connector
mechanism (:mod:`.joins`: a connectable pair let go snaps), the same in both forms.
"""
from __future__ import annotations

from .batch import compute_attributes
from .engine import AttributeEngine
from .frames import FrameAttributes, FrameInput, empty_attributes, frame_inputs, stack_frames
from .streaming import StreamingAttributes

__all__ = ["compute_attributes", "StreamingAttributes", "FrameInput", "FrameAttributes",
           "AttributeEngine", "stack_frames", "frame_inputs", "empty_attributes"]
