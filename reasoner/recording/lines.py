"""Frame lines into chunks: blank lines, blocks of lines, bad and cut-off lines.

:func:`iter_chunks` reads lines from any iterable; :func:`chunks_of_blocks`
does the work on lists of consecutive lines (a file's blocks, as
:mod:`.files` reads them). Lines are handed to the fast decoder 16 at a
time; a block with anything wrong in it is read again line by line, so
that the first problem in file order is found and said with its line
number. A line that is not JSON is held back: it is an error (or skipped)
unless it is the last line of the input, which is a cut-off recording.
"""
from __future__ import annotations

import itertools
from typing import Iterable, Iterator

from ..records import Chunk, Header, ReadReport
from .chunks import Batch, ChunkBuilder
from .errors import BadField, BadFrames, RecordingError
from .fast import FrameDecoder
from .names import HeaderNames

__all__ = ["iter_chunks", "chunks_of_blocks"]

_LINES_PER_BLOCK = 16
_WS = b" \t\r\n"
#: What a line that is not JSON should be (said after the reason, for a line that is not the last).
_A_FRAME_IS = "each frame is one JSON object on one line (docs/recording-format.md)"


def iter_chunks(lines: Iterable[bytes | str], header: Header, report: ReadReport | None = None, *,
                start_line: int = 2, allow_truncated: bool = False, skip_bad_frames: bool = False,
                chunk_frames: int = 4096, path: str | None = None) -> Iterator[Chunk]:
    """Validate frame lines and yield them as :class:`Chunk` s.

    Parameters
    ----------
    lines : iterable of bytes or str
        The lines after the header, one item per line of the file (blank
        lines included, so that line numbers stay right; trailing newlines
        are allowed).
    header : Header
        The parsed header (see :func:`parse_header`).
    report : ReadReport, optional
        Filled as reading goes; ``complete`` is set when the input is
        exhausted.
    start_line : int
        Line number of the first item of ``lines``.
    allow_truncated : bool
        A last line that is not JSON is reported (``report.truncated``)
        instead of raising.
    skip_bad_frames : bool
        A bad frame line is recorded in ``report.skipped`` instead of
        raising.
    chunk_frames : int
        At most this many frames per chunk (fewer when frames are skipped).
    path : str, optional
        Name used in messages (default ``report.path``).

    Yields
    ------
    Chunk

    Raises
    ------
    RecordingError
    """
    lines = iter(lines)
    groups = iter(lambda: list(itertools.islice(lines, 4096)), [])
    yield from chunks_of_blocks(groups, header, report, start_line=start_line, allow_truncated=allow_truncated,
                                skip_bad_frames=skip_bad_frames, chunk_frames=chunk_frames, path=path)


def chunks_of_blocks(groups: Iterable[list], header: Header, report: ReadReport | None, *, start_line: int,
                     allow_truncated: bool, skip_bad_frames: bool, chunk_frames: int,
                     path: str | None) -> Iterator[Chunk]:
    """:func:`iter_chunks` over lists of consecutive lines (a file's blocks, say).

    Parameters and what it yields and raises are those of :func:`iter_chunks`,
    with ``groups`` an iterable of lists of lines instead of lines.
    """
    if chunk_frames < 1:
        raise ValueError("chunk_frames must be at least 1")
    if report is None:
        report = ReadReport(path or "<input>")
    path = path or report.path
    names = HeaderNames(header)
    reject = BadFrames(report, path, skip_bad_frames)
    dec = FrameDecoder(header, names, report)
    builder = ChunkBuilder(header, names, report, reject)
    b = Batch()
    pending: tuple[int, BadField] | None = None     # a non-JSON line: truncated if it is the last

    def before_error():
        """The frames before a bad line, as a chunk, unless bad lines are skipped (it raises next)."""
        nonlocal b
        if not skip_bad_frames:
            c = builder.finish(b)
            b = Batch()
            if c is not None:
                yield c

    def line_by_line(block_lines, block_raw):
        """The careful path: every line on its own, errors found and said."""
        nonlocal pending
        for line, raw in zip(block_lines, block_raw):
            if pending is not None:
                pl, pe = pending
                pending = None
                yield from before_error()
                reject(pl, pe.field, f"{pe.reason}; {_A_FRAME_IS}")
            err = dec.add(b, line, raw)
            if err is not None:
                if err.not_json:
                    pending = (line, err)
                    continue
                yield from before_error()
                reject(line, err.field, err.reason)

    def flush(block_lines, block_raw):
        """Add a block of lines (decoded at once when every line is sound); a full batch is a chunk."""
        nonlocal b
        if pending is not None or not dec.add_block(b, block_lines, block_raw):
            yield from line_by_line(block_lines, block_raw)
        if len(b) >= chunk_frames:
            c = builder.finish(b)
            b = Batch()
            report.skipped.sort(key=lambda s: s.line)
            if c is not None:
                yield c

    # blocks of 16 lines: one decode call for many lines, and few enough that
    # their frames are still in the CPU cache when the columns are built
    # (measured: 16 to 32 lines read fastest, 1,024 as slowly as one line at
    # a time); a block never takes the batch past ``chunk_frames``
    nums: list[int] = []                        # lines not yet in a block, and their numbers
    raws: list[bytes] = []
    limit = min(_LINES_PER_BLOCK, chunk_frames)
    line = start_line - 1
    for group in groups:
        if any(r.__class__ is str for r in group):
            group = [r.encode("utf-8", "surrogateescape") if r.__class__ is str else r for r in group]
        first = line + 1
        line += len(group)
        if all(map(bytes.strip, group, itertools.repeat(_WS))):      # no blank line: the usual case
            nums += range(first, line + 1)
            raws += group
        else:
            for k, r in enumerate(group, first):
                if r.strip(_WS):
                    nums.append(k)
                    raws.append(r)
        i = 0
        while len(raws) - i >= limit:
            yield from flush(nums[i:i + limit], raws[i:i + limit])
            i += limit
            limit = min(_LINES_PER_BLOCK, chunk_frames - len(b))
        del nums[:i], raws[:i]
    if raws:
        yield from flush(nums, raws)
    c = builder.finish(b)
    report.skipped.sort(key=lambda s: s.line)
    if c is not None:
        yield c
    if pending is not None:
        pl, pe = pending
        if not allow_truncated:
            raise RecordingError(path, pl, None,
                                 f"truncated last line ({pe.reason}); "
                                 "--allow-truncated reads the frames before it")
        report.truncated = True
    report.complete = True
