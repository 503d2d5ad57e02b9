"""A recording file's lines, block by block: plain or gzip, whole or cut off.

Whether a file is gzip is decided by its first two bytes, not its name.
Gzip streams may hold several members and zero padding after the last; a
stream that ends inside a member is a cut-off file (an error, or
``report.truncated`` when that is allowed), and a corrupt one is an error
naming the line reached.
"""
from __future__ import annotations

import gzip
import re
import zlib
from typing import Iterator

from ..records import ReadReport
from .errors import RecordingError

__all__ = ["gunzip_blocks", "file_blocks", "file_buffers", "file_lines", "gzip_cut_short"]

_BLOCK = 1 << 20


def _zlib_reason(e: zlib.error) -> str:
    """What zlib found wrong, without its error number (``invalid block type``).

    >>> _zlib_reason(zlib.error("Error -3 while decompressing data: incorrect header check"))
    'the compressed data is damaged (incorrect header check)'
    """
    detail = re.sub(r"^Error -?\d+ while [\w ]+?: ", "", str(e)).strip()
    return f"the compressed data is damaged ({detail})" if detail else "the compressed data is damaged"


def gzip_cut_short(path) -> bool:
    """Whether a .gz file's compressed stream ends early (read to its end to know)."""
    if not str(path).endswith(".gz"):
        return False
    try:
        with gzip.open(path, "rb") as f:
            while f.read(1 << 20):
                pass
    except EOFError:
        return True
    except (OSError, zlib.error):
        return False
    return False


def gunzip_blocks(fh) -> Iterator[bytes]:
    """Decompress a (multi-member) gzip stream block by block.

    Raises ``EOFError`` when the stream ends inside a member (cut-off file)
    and ``zlib.error`` when it is corrupt (bad data, CRC or length); what was
    decompressed before is yielded first.
    """
    d = zlib.decompressobj(wbits=31)
    fed = False
    while True:
        data = fh.read(_BLOCK)
        if not data:
            break
        while data:
            if not fed and not data.strip(b"\x00"):     # zero padding after the last member
                return
            fed = True
            out = d.decompress(data)
            if out:
                yield out
            if d.eof:
                data = d.unused_data
                d = zlib.decompressobj(wbits=31)
                fed = False
            else:
                data = b""
    if fed:
        tail = d.flush()
        if tail:
            yield tail
        if not d.eof:
            raise EOFError("compressed stream ends early")


def file_lines(path: str, report: ReadReport, allow_truncated: bool) -> Iterator[bytes]:
    """Yield the lines of a plain or gzip file (without newlines), streaming."""
    for block in file_blocks(path, report, allow_truncated):
        yield from block


def file_blocks(path: str, report: ReadReport, allow_truncated: bool) -> Iterator[list[bytes]]:
    """The lines of a plain or gzip file (without newlines), a list per block read, streaming.

    Parameters, what it raises and when are those of :func:`file_buffers`.
    """
    for buf in file_buffers(path, report, allow_truncated):
        parts = buf.split(b"\n")
        if parts[-1]:
            yield parts                          # the last line, without a newline
        elif len(parts) > 1:
            parts.pop()
            yield parts


def file_buffers(path: str, report: ReadReport, allow_truncated: bool) -> Iterator[bytes]:
    """A plain or gzip file's bytes, streaming, in buffers of whole lines.

    Each buffer ends with a newline, but the last when the file's last line
    has none.

    Parameters
    ----------
    path : str
    report : ReadReport
        ``report.truncated`` is set when a gzip stream is cut off and
        ``allow_truncated`` is true.
    allow_truncated : bool

    Raises
    ------
    RecordingError
        A cut-off (unless allowed) or corrupt gzip stream, at the line
        reached (after the buffers before it).
    """
    count = 0
    rest = b""
    with open(path, "rb") as fh:
        is_gz = fh.read(2) == b"\x1f\x8b"
        fh.seek(0)
        blocks = gunzip_blocks(fh) if is_gz else iter(lambda: fh.read(_BLOCK), b"")
        while True:
            try:
                block = next(blocks, None)
            except EOFError:
                if not allow_truncated:
                    raise RecordingError(path, count + 1, None,
                                         "corrupt gzip: compressed stream ends early (truncated file); "
                                         "--allow-truncated reads the frames before it") from None
                report.truncated = True
                break
            except zlib.error as e:
                raise RecordingError(path, count + 1, None, f"corrupt gzip: {_zlib_reason(e)}") from None
            if block is None:
                break
            cut = block.rfind(b"\n") + 1
            if not cut:
                rest += block
                continue
            if is_gz:                            # lines counted for the messages of a damaged stream
                count += block.count(b"\n", 0, cut)
            yield rest + block[:cut] if rest else block[:cut]
            rest = block[cut:]
    if rest:
        yield rest
