"""Streaming reader and validator for demonstration recordings, format v1.

The contract is docs/recording-format.md. A recording is JSON Lines (plain or
gzip, decided by the magic bytes): a header line, then one frame per line.
The reader turns it into a :class:`~vrdemo.reasoner.records.Header` and a
stream of :class:`~vrdemo.reasoner.records.Chunk` s (struct-of-arrays blocks
of frames), converted to right-handed z-up axes, quaternions normalised and
left-out object poses carried forward. Every break of the format raises
:class:`RecordingError` naming the line and the field.

Layers
------
* :func:`parse_header` and :func:`iter_chunks` work on already-read values
  (a dict, an iterable of lines) and never touch the file system;
  :class:`LineReader` takes lines as they arrive (a live session).
* :func:`open_recording` and :func:`read_recording` open a file and feed
  those.

Speed
-----
Each frame line is decoded by ``msgspec`` into typed structs built for the
header (hands and objects become struct fields, so unknown ids, missing
hands, wrong types and wrong vector lengths are caught in C). Numbers are
then checked per chunk with numpy (finite, unit-able quaternions, grip in
{0, 1}, increasing time). Whenever the fast path finds anything wrong with a
line, the line is parsed again with :func:`json.loads` and checked field by
field in Python, which gives the precise message.

Modules
-------
==============  ==============================================================
``header``      the header line: :func:`parse_header`
``values``      checks of single JSON values (numbers, vectors, ...)
``names``       the header's ids, and the checks of a frame's references
``validate``    the careful frame path: one line, every field, named errors
``fast``        the msgspec decoders and the block-at-once frame path
``chunks``      numbers checked, poses carried forward, axes converted: Chunks
``lines``       frame lines into chunks (blocks, blank, bad and cut-off lines)
``files``       a file's lines block by block (plain or gzip, cut off or not)
``reader``      :func:`open_recording`, :class:`Recording`, :func:`read_recording`
``errors``      :class:`RecordingError` and where bad frames go
==============  ==============================================================
"""
from __future__ import annotations

from .chunks import concat_chunks
from .errors import RecordingError
from .header import parse_header
from .lines import LineReader, iter_chunks
from .reader import Recording, open_recording, read_recording

__all__ = ["RecordingError", "Recording", "open_recording", "read_recording",
           "parse_header", "iter_chunks", "concat_chunks", "LineReader"]
