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

import numpy as np

from ..records import Chunk, Header, ReadReport
from .chunks import Batch, ChunkBuilder, Columns
from .errors import BadField, BadFrames, RecordingError
from .fast import FrameDecoder
from .names import HeaderNames
from .scan import END, FULL, FrameScanner

__all__ = ["iter_chunks", "chunks_of_blocks", "chunks_of_buffers", "LineReader"]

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
    r = _Reader(header, report, start_line=start_line, allow_truncated=allow_truncated,
                skip_bad_frames=skip_bad_frames, chunk_frames=chunk_frames, path=path)
    for group in groups:
        yield from r.lines(group)
    yield from r.end()


def chunks_of_buffers(buffers: Iterable[bytes], header: Header, report: ReadReport | None, *, start_line: int,
                      allow_truncated: bool, skip_bad_frames: bool, chunk_frames: int,
                      path: str | None) -> Iterator[Chunk]:
    """:func:`iter_chunks` over a file's bytes: buffers of whole lines, each ending with a newline
    but the last (a file's last line need not end with one).

    The frame lines are read by the scanner (:mod:`.scan`) where it can,
    and by the block and line paths where it cannot; every path gives the
    same chunks, and errors are the line paths'. Parameters and what it
    yields and raises are those of :func:`iter_chunks`.
    """
    r = _Reader(header, report, start_line=start_line, allow_truncated=allow_truncated,
                skip_bad_frames=skip_bad_frames, chunk_frames=chunk_frames, path=path)
    for buf in buffers:
        yield from r.buffer(buf)
    yield from r.end()


class LineReader:
    """Frame lines pushed as they arrive (a live session): each push gives the frames it completed.

    The checks and messages are :func:`iter_chunks`' (time strictly
    increasing across pushes, poses carried forward, ids known). Lines
    pushed together are read together (a socket's lines that arrived at
    once); every whole frame line pushed comes back from that push. A line
    that is not JSON is held back until the next line or :meth:`end`, as in a
    file: an error, unless it was the last (a cut-off recording).

    >>> from vrdemo.reasoner.records import Header
    >>> r = LineReader(Header(90.0, ("left",), ()), path="live")
    >>> f = b'{"t": %.1f, "hands": {"left": {"pos": [0, 0, 1], "quat": [0, 0, 0, 1], "grip": 0}}}'
    >>> [(int(k.line[0]), float(k.t[0])) for k in r.push([f % 0])], list(r.push([b""]))
    ([(2, 0.0)], [])
    >>> [k.line.tolist() for k in r.push([f % 1, f % 2])]
    [[4, 5]]
    >>> try:
    ...     list(r.push([f % 2]))
    ... except RecordingError as e:
    ...     print(e)
    live: line 6: t: not strictly increasing (2.0 after 2.0)
    """

    def __init__(self, header: Header, report: ReadReport | None = None, *, start_line: int = 2,
                 allow_truncated: bool = False, path: str | None = None, chunk_frames: int = 4096):
        self._r = _Reader(header, report, start_line=start_line, allow_truncated=allow_truncated,
                          skip_bad_frames=False, chunk_frames=chunk_frames, path=path)

    @property
    def report(self) -> ReadReport:
        return self._r.report

    @property
    def holding(self) -> bool:
        """Whether a line that is not JSON is held back (an error unless it turns out to be the last)."""
        return self._r.pending is not None

    def push(self, raws: list) -> Iterator[Chunk]:
        """Lines (bytes or str, newlines optional; a blank line counts as a line): the frames read,
        as chunks. A bad line raises; frames of lines pushed with it and before it may come out
        first (those checked apart from it) or not (those checked together with it)."""
        r = self._r
        yield from r.lines(raws)
        if r.raws:
            yield from r.flush(r.nums, r.raws)
            r.nums, r.raws = [], []
        yield from r.full()

    def push_frames(self, raws: list) -> Iterator:
        """:meth:`push`, its frames as the streaming form takes them
        (:class:`~vrdemo.reasoner.attributes.FrameInput`); one line with nothing to say about it
        is read without building a chunk (:meth:`~.chunks.ChunkBuilder.finish_one`)."""
        from ..attributes.frames import FrameInput, frame_inputs
        r = self._r
        if len(raws) == 1 and r.pending is None and not r.raws and not len(r.b) and not r.cols.n:
            raw = raws[0]
            if raw.__class__ is str:
                raw = raw.encode("utf-8", "surrogateescape")
            if raw.strip(_WS):
                line = r.line + 1
                b = r.b
                if r.dec.add(b, line, raw) is None:       # else the careful path finds and says it
                    r.line = line
                    f = r.builder.finish_one(b)
                    if f is None:                         # something to say: the chunk path says it
                        for c in r.full():
                            yield from frame_inputs(c)
                        return
                    held, contacts, conn, events = b.held[0], b.contacts[0], b.connectable[0], b.events[0]
                    b.__init__()
                    yield FrameInput(*f, held, contacts, conn, tuple(events), line)
                    return
        for c in self.push(raws):
            yield from frame_inputs(c)

    def end(self) -> list[Chunk]:
        """The input has ended: the frames held back; a held-back line that is not JSON is a cut-off
        last line (an error unless ``allow_truncated``)."""
        return list(self._r.end())


class _Reader:
    """The state of one pass over frame lines: decoders, the chunk being filled, a held-back line."""

    # lines the block and line paths read after the scanner stops at one, before it is tried
    # again; doubled (up to the most) each time it stops again at once
    _AFTER_STOP, _AFTER_STOP_MOST = _LINES_PER_BLOCK, 64 * _LINES_PER_BLOCK

    def __init__(self, header: Header, report: ReadReport | None, *, start_line: int, allow_truncated: bool,
                 skip_bad_frames: bool, chunk_frames: int, path: str | None):
        if chunk_frames < 1:
            raise ValueError("chunk_frames must be at least 1")
        if report is None:
            report = ReadReport(path or "<input>")
        self.report = report
        self.path = path or report.path
        self.allow_truncated = allow_truncated
        self.skip_bad_frames = skip_bad_frames
        self.chunk_frames = chunk_frames
        self.H, self.O = len(header.hands), len(header.objects)
        self.names = names = HeaderNames(header)
        self.reject = BadFrames(report, self.path, skip_bad_frames)
        self.dec = FrameDecoder(header, names, report)
        self.builder = ChunkBuilder(header, names, report, self.reject)
        self.header = header
        self.scanner = None                     # made on first use (a buffer)
        self.cols = Columns(self.H, self.O, chunk_frames)
        self.b = Batch()                        # frames of the block and line paths, not yet in cols
        self.pending: tuple[int, BadField] | None = None     # a non-JSON line: truncated if it is the last
        self.line = start_line - 1              # the last line read
        self.nums: list[int] = []               # lines not yet in a block (lists of lines), and their numbers
        self.raws: list[bytes] = []
        self.after_stop = self._AFTER_STOP

    def rows(self) -> int:
        return self.cols.n + len(self.b)

    def chunk(self) -> Chunk | None:
        """The frames so far as a chunk (None: none), and a new chunk begun."""
        cols = self.cols
        cols.take(self.b)
        self.cols = Columns(self.H, self.O, self.chunk_frames)
        return self.builder.finish(cols)

    def before_error(self):
        """The frames before a bad line, as a chunk, unless bad lines are skipped (it raises next)."""
        if not self.skip_bad_frames:
            c = self.chunk()
            if c is not None:
                yield c

    def line_by_line(self, block_lines, block_raw):
        """The careful path: every line on its own, errors found and said."""
        for line, raw in zip(block_lines, block_raw):
            if self.pending is not None:
                pl, pe = self.pending
                self.pending = None
                yield from self.before_error()
                self.reject(pl, pe.field, f"{pe.reason}; {_A_FRAME_IS}")
            err = self.dec.add(self.b, line, raw)
            if err is not None:
                if err.not_json:
                    self.pending = (line, err)
                    continue
                yield from self.before_error()
                self.reject(line, err.field, err.reason)

    def flush(self, block_lines, block_raw):
        """Add a block of lines (decoded at once when every line is sound); a full chunk is yielded."""
        if self.pending is not None or not self.dec.add_block(self.b, block_lines, block_raw):
            yield from self.line_by_line(block_lines, block_raw)
        if self.rows() >= self.chunk_frames:
            yield from self.full()

    def full(self):
        c = self.chunk()
        self.report.skipped.sort(key=lambda s: s.line)
        if c is not None:
            yield c

    def limit(self) -> int:
        """How many lines the next block may have: it never takes the chunk past ``chunk_frames``."""
        return min(_LINES_PER_BLOCK, self.chunk_frames - self.rows())

    def lines(self, group: list):
        """Read a list of consecutive lines (blocks of the block and line paths)."""
        # blocks of 16 lines: one decode call for many lines, and few enough that
        # their frames are still in the CPU cache when the columns are built
        # (measured: 16 to 32 lines read fastest, 1,024 as slowly as one line at
        # a time); a block never takes the batch past ``chunk_frames``
        nums, raws = self.nums, self.raws
        if any(r.__class__ is str for r in group):
            group = [r.encode("utf-8", "surrogateescape") if r.__class__ is str else r for r in group]
        first = self.line + 1
        self.line += len(group)
        if all(map(bytes.strip, group, itertools.repeat(_WS))):      # no blank line: the usual case
            nums += range(first, self.line + 1)
            raws += group
        else:
            for k, r in enumerate(group, first):
                if r.strip(_WS):
                    nums.append(k)
                    raws.append(r)
        i = 0
        limit = self.limit()
        while len(raws) - i >= limit:
            yield from self.flush(nums[i:i + limit], raws[i:i + limit])
            i += limit
            limit = self.limit()
        del nums[:i], raws[:i]

    def buffer(self, buf: bytes):
        """Read a buffer of whole lines: by the scanner, and the lines it stops at by blocks."""
        if self.nums:                           # lines given as lists before: read them first
            yield from self.flush(self.nums, self.raws)
            self.nums, self.raws = [], []
        if self.scanner is None:
            self.scanner = FrameScanner(self.header, self.names, self.dec)
        arr = np.frombuffer(buf, np.uint8)
        pos, end = 0, len(buf)
        while pos < end:
            if self.rows() >= self.chunk_frames:
                yield from self.full()
            if self.pending is None:
                self.cols.take(self.b)
                before = self.cols.n
                status, pos, self.line = self.scanner.scan(self.cols, buf, arr, pos, end, self.line)
                if status == FULL:
                    yield from self.full()
                    continue
                if status == END:
                    break
                self.after_stop = (self._AFTER_STOP if self.cols.n > before
                                   else min(2 * self.after_stop, self._AFTER_STOP_MOST))
            # the block and line paths: the line the scanner stopped at, and some after it
            todo = self.after_stop
            while todo > 0 and pos < end:
                nums, raws = [], []
                want = min(self.limit(), todo)
                while len(raws) < want and pos < end:
                    j = buf.find(b"\n", pos, end)
                    if j < 0:
                        j = end
                    self.line += 1
                    r = buf[pos:j]
                    pos = j + 1
                    if r.strip(_WS):
                        nums.append(self.line)
                        raws.append(r)
                todo -= len(raws)
                if raws:
                    yield from self.flush(nums, raws)

    def end(self):
        """The last chunk, and the held-back line: a cut-off last line, or an error."""
        if self.raws:
            yield from self.flush(self.nums, self.raws)
            self.nums, self.raws = [], []
        c = self.chunk()
        self.report.skipped.sort(key=lambda s: s.line)
        if c is not None:
            yield c
        if self.pending is not None:
            pl, pe = self.pending
            if not self.allow_truncated:
                raise RecordingError(self.path, pl, None,
                                     f"truncated last line ({pe.reason}); "
                                     "--allow-truncated reads the frames before it")
            self.report.truncated = True
        self.report.complete = True
