"""Opening a recording file: the header now, the frames on demand.

:func:`open_recording` reads and checks the header line and returns a
:class:`Recording`, whose :meth:`~Recording.chunks` streams the frames
through :func:`~.lines.chunks_of_buffers`; :func:`read_recording` reads a
whole (small) file into one chunk.
"""
from __future__ import annotations

import json
import os
from typing import Iterator

from ..records import Chunk, Header, ReadReport
from .chunks import concat_chunks
from .errors import RecordingError
from .files import file_buffers, file_lines, gzip_cut_short
from .header import parse_header
from .lines import chunks_of_buffers

__all__ = ["Recording", "open_recording", "read_recording"]

_CUT_HEADER = "corrupt gzip: compressed stream ends before the end of the header line"
_HEADER_IS = "the header must be a JSON object, see docs/recording-format.md"


class Recording:
    """An opened recording: the header now, the frames on demand.

    Attributes
    ----------
    path : str
    header : Header
    report : ReadReport
        Filled while :meth:`chunks` runs.
    """

    def __init__(self, path, *, allow_truncated: bool = False, skip_bad_frames: bool = False,
                 chunk_frames: int = 4096):
        self.path = os.fspath(path)
        self.allow_truncated = allow_truncated
        self.skip_bad_frames = skip_bad_frames
        self.chunk_frames = chunk_frames
        self.report = ReadReport(self.path)
        self._header_line, self.header = self._read_header()
        self._header_unknown = set(self.report.unknown_fields)

    def _read_header(self) -> tuple[int, Header]:
        line = 0
        # a gzip stream cut inside the header is reported here; cut later, by chunks()
        report = ReadReport(self.path)
        for raw in file_lines(self.path, report, True):
            line += 1
            if line == 1 and raw.startswith(b"\xef\xbb\xbf"):
                raw = raw[3:]
            if not raw.strip():
                continue
            try:
                obj = json.loads(raw)
            except UnicodeDecodeError:
                raise RecordingError(self.path, line, None, "not UTF-8 text (a binary file?); a recording is "
                                     "JSON lines, plain or gzipped (docs/recording-format.md)") from None
            except RecursionError:
                raise RecordingError(self.path, line, None, f"nested too deeply to read ({_HEADER_IS})") from None
            except ValueError:
                # a header cut by the end of a gzip stream has no line break
                if report.truncated or (not raw.endswith(b"\n") and gzip_cut_short(self.path)):
                    raise RecordingError(self.path, line, None, _CUT_HEADER) from None
                raise RecordingError(self.path, line, None, f"not JSON ({_HEADER_IS})") from None
            return line, parse_header(obj, line, path=self.path, report=self.report)
        if report.truncated:
            raise RecordingError(self.path, line or 1, None, _CUT_HEADER)
        raise RecordingError(self.path, None, None, "empty file: no header line (a recording is JSON lines, "
                                                    "a header first; docs/recording-format.md)")

    def chunks(self) -> Iterator[Chunk]:
        """Yield the frames as chunks, validating as it goes (restarts on each call).

        Yields
        ------
        Chunk
            At most ``chunk_frames`` frames each; ``report`` is renewed and
            filled as they come.

        Raises
        ------
        RecordingError
            At the first bad frame (unless ``skip_bad_frames``) or cut-off
            file (unless ``allow_truncated``).
        """
        self.report = r = ReadReport(self.path, unknown_fields=set(self._header_unknown))

        def after_header(buffers, skip=self._header_line):
            """The buffers without the first ``skip`` lines (the header and the blank lines before it)."""
            for buf in buffers:
                pos = 0
                while skip and pos < len(buf):
                    j = buf.find(b"\n", pos)
                    pos = len(buf) if j < 0 else j + 1
                    skip -= 1
                if pos < len(buf):
                    yield buf[pos:] if pos else buf

        yield from chunks_of_buffers(after_header(file_buffers(self.path, r, self.allow_truncated)), self.header,
                                     r, start_line=self._header_line + 1, allow_truncated=self.allow_truncated,
                                     skip_bad_frames=self.skip_bad_frames, chunk_frames=self.chunk_frames,
                                     path=self.path)

    def __iter__(self):
        return self.chunks()

    def __repr__(self):
        return f"Recording({self.path!r}, hands={self.header.hands}, objects={len(self.header.objects)})"


def open_recording(path, *, allow_truncated: bool = False, skip_bad_frames: bool = False,
                   chunk_frames: int = 4096) -> Recording:
    """Open a recording and read its header.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.jsonl`` or gzip-compressed file (decided by the magic bytes).
    allow_truncated : bool
        Accept a cut-off last line (or gzip stream) and deliver the frames
        before it; ``report.truncated`` tells.
    skip_bad_frames : bool
        Skip bad frame lines, listing them in ``report.skipped``, instead of
        raising. Header errors always raise.
    chunk_frames : int
        At most this many frames per chunk.

    Returns
    -------
    Recording

    Raises
    ------
    RecordingError
        When the header is bad or missing.
    """
    return Recording(path, allow_truncated=allow_truncated, skip_bad_frames=skip_bad_frames,
                     chunk_frames=chunk_frames)


def read_recording(path, **kw) -> tuple[Header, Chunk, ReadReport]:
    """Read a whole recording into one chunk (for small files and tests).

    Parameters
    ----------
    path : str or os.PathLike
    **kw
        As for :func:`open_recording`.

    Returns
    -------
    header : Header
    chunk : Chunk
        All frames.
    report : ReadReport
    """
    rec = open_recording(path, **kw)
    chunks = list(rec.chunks())
    return rec.header, concat_chunks(chunks, rec.header), rec.report
