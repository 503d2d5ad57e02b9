"""The sending side of the live protocol: a recording played to a live server at its own rate.

A stand-in for a headset (``vrdemo online --send``) and the tests' client:
it sends the recording's lines unchanged, each frame when its ``t`` is due
(``speed`` times faster than recorded), after a ``TOKEN`` line when given,
and collects the server's reply lines (docs/live-protocol.md) on a thread of
its own, so that an ``error:`` the server sends mid-recording stops the
sending at once instead of after the whole file.
"""
from __future__ import annotations

import gzip
import math
import socket
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Iterator

import msgspec

__all__ = ["SendOptions", "SendResult", "send", "send_lines", "recording_lines", "pace"]

_GZIP_MAGIC = b"\x1f\x8b"
# Lines due at once are sent in one write, up to this many bytes.
_WRITE_BYTES = 64 * 1024


@dataclass(frozen=True)
class SendOptions:
    """How to send: ``speed`` times the recording's rate (0 or infinity: as fast as the server takes it).

    ``token`` is sent as the first line when given. ``wait_ok`` waits for
    the server's ``ok`` after the header before any frame, as a headset
    would to learn the lookahead. ``reply_timeout_s`` bounds each wait for a
    reply (the ``end`` comes once the session's files are written, which
    takes seconds).
    """
    speed: float = 1.0
    token: str | None = field(default=None, repr=False)    # never shown, not even in a repr
    wait_ok: bool = True
    connect_timeout_s: float = 10.0
    reply_timeout_s: float = 120.0
    log: Callable[[str], None] | None = None


@dataclass(frozen=True)
class SendResult:
    """What happened: the lines sent, the server's replies, and what they said.

    ``ok`` is true when the server ended the session normally (an ``end``
    reply); ``error`` is the server's ``error:`` text, or what went wrong on
    this side (a refused connection, a reset); ``frames`` and ``files`` are
    the ``end`` reply's.
    """
    lines_sent: int
    replies: tuple[str, ...]
    session: str | None = None
    lookahead_s: float | None = None
    frames: int | None = None
    files: str | None = None
    error: str | None = None
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.error is None and self.frames is not None


class _T(msgspec.Struct):
    """A frame's time, all the pacing needs (the other fields are skipped undecoded)."""
    t: float


_decode_t = msgspec.json.Decoder(_T)


def _frame_time(line: bytes) -> float | None:
    """The line's ``t``, or None for a line that has none (the header, a blank or broken line)."""
    try:
        t = _decode_t.decode(line).t
    except (msgspec.DecodeError, msgspec.ValidationError):
        return None
    return t if math.isfinite(t) else None


def recording_lines(path: str | Path) -> Iterator[bytes]:
    """The lines of a recording file (gzip or not, by its first bytes), each ending in a newline."""
    with open(path, "rb") as fh:
        gz = fh.read(2) == _GZIP_MAGIC
    opener = gzip.open if gz else open
    with opener(path, "rb") as fh:
        for line in fh:
            yield line if line.endswith(b"\n") else line + b"\n"


class _Replies:
    """The server's reply lines, read on a thread as they come; the first ``error:`` or ``end`` is kept."""

    def __init__(self, sock: socket.socket, log: Callable[[str], None] | None):
        self._file = sock.makefile("rb")
        self._log = log
        self.lines: list[str] = []
        self.closed = threading.Event()          # the server closed its side (or the socket failed)
        self._cond = threading.Condition()
        self.failure: str | None = None
        self._thread = threading.Thread(target=self._run, name="live-replies", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            for raw in self._file:
                line = raw.decode("utf-8", "replace").rstrip("\r\n")
                if self._log is not None:
                    self._log(f"server: {line}")
                with self._cond:
                    self.lines.append(line)
                    self._cond.notify_all()
        except OSError as e:
            self.failure = f"the connection failed: {_os_reason(e)}"
        finally:
            with self._cond:
                self.closed.set()
                self._cond.notify_all()

    def ended(self) -> bool:
        """Whether the server said its last word (an ``error:`` or ``end`` line, or closed)."""
        with self._cond:
            return self.closed.is_set() or any(_final(x) for x in self.lines)

    def wait(self, want: Callable[[str], bool], timeout: float) -> str | None:
        """The first reply ``want`` accepts, waiting up to ``timeout`` s; None if none came."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                for x in self.lines:
                    if want(x):
                        return x
                left = deadline - time.monotonic()
                if self.closed.is_set() or left <= 0:
                    return None
                self._cond.wait(left)

    def close(self, timeout: float) -> None:
        """Let the reading thread end (the socket is shut by then), and release the reading file."""
        self._thread.join(timeout)
        self._file.close()


def _final(line: str) -> bool:
    return line.startswith("error:") or line.startswith("end ")


def _os_reason(e: OSError) -> str:
    """An operating system's error in words, without its number (``connection refused``)."""
    return (e.strerror or str(e) or type(e).__name__).lower()


def pace(lines: Iterable[bytes], speed: float) -> Iterator[tuple[float, bytes]]:
    """Each line with the wall-clock offset (s from the first frame) it is due at.

    A line without a ``t`` is due with the line before it; ``speed`` 0 or
    infinite makes every line due at once.
    """
    fast = not speed or math.isinf(speed)
    t0 = None
    due = 0.0
    for line in lines:
        if not fast:
            t = _frame_time(line)
            if t is not None:
                if t0 is None:
                    t0 = t
                due = max(due, (t - t0) / speed)
        yield due, line


def send_lines(lines: Iterable[bytes], host: str, port: int, options: SendOptions = SendOptions(),
               stop: threading.Event | None = None) -> SendResult:
    """Send a recording's ``lines`` (each ending in a newline) to a live server; what it answered.

    The first line (the header) goes alone, and with ``wait_ok`` the frames
    follow once the server said ``ok``. Frames go when due; sending stops
    early at the server's ``error:`` or when ``stop`` is set. The writing side
    is then shut, which tells the server the recording has ended, and the
    server's last reply is awaited.
    """
    started = time.monotonic()
    try:
        sock = socket.create_connection((host, port), timeout=options.connect_timeout_s)
    except OSError as e:
        return SendResult(0, (), error=f"cannot connect to {host}:{port}: {_os_reason(e)}")
    sock.settimeout(None)
    replies = _Replies(sock, options.log)
    sent = 0
    failure = None
    try:
        sent, failure = _send_all(sock, lines, options, replies, stop)
        try:
            sock.shutdown(socket.SHUT_WR)
        except OSError:
            pass
        replies.wait(_final, options.reply_timeout_s)
    finally:
        try:
            sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        replies.close(1.0)
        sock.close()
    return _result(sent, replies, failure or replies.failure, time.monotonic() - started)


def _send_all(sock: socket.socket, lines: Iterable[bytes], options: SendOptions, replies: _Replies,
              stop: threading.Event | None) -> tuple[int, str | None]:
    """Write the token, the header and the frames as they fall due: lines sent, and a failure or None."""
    sent = 0
    it = iter(lines)
    try:
        if options.token is not None:
            sock.sendall(b"TOKEN " + options.token.encode("utf-8") + b"\n")
        header = next(it, None)
        if header is None:
            return 0, None
        sock.sendall(header)
        sent = 1
        if options.wait_ok:
            got = replies.wait(lambda x: x.startswith("ok ") or _final(x), options.reply_timeout_s)
            if got is None or not got.startswith("ok "):
                return sent, None if got is not None else "no reply to the header"
        t_start = time.monotonic()
        buf: list[bytes] = []
        size = 0
        for due, line in pace(it, options.speed):
            wait = t_start + due - time.monotonic()
            if (wait > 0 and buf) or size >= _WRITE_BYTES:
                sock.sendall(b"".join(buf))
                sent += len(buf)
                buf, size = [], 0
            if replies.ended() or (stop is not None and stop.is_set()):
                return sent, None
            if wait > 0:
                time.sleep(wait)
            buf.append(line)
            size += len(line)
        if buf:
            sock.sendall(b"".join(buf))
            sent += len(buf)
    except OSError as e:
        return sent, f"the connection failed: {_os_reason(e)}"
    return sent, None


def _result(sent: int, replies: _Replies, failure: str | None, seconds: float) -> SendResult:
    """The replies read into a :class:`SendResult`."""
    lines = tuple(replies.lines)
    session = lookahead = frames = files = error = None
    for x in lines:
        words = x.split()
        if x.startswith("ok ") and len(words) >= 4:
            session = words[1]
            try:
                lookahead = float(words[3])
            except ValueError:
                pass
        elif x.startswith("end ") and len(words) >= 6:
            session = words[1]
            frames = int(words[3])
            files = x.split(" files ", 1)[1]
        elif x.startswith("error:") and error is None:
            error = x[len("error:"):].strip()
    if error is None and frames is None:
        error = failure or "the server closed without a last reply"
    return SendResult(sent, lines, session, lookahead, frames, files, error, seconds)


def send(path: str | Path, host: str, port: int, options: SendOptions = SendOptions(),
         stop: threading.Event | None = None) -> SendResult:
    """Play the recording at ``path`` (gzip or not) to a live server at its own rate; what it answered."""
    return send_lines(recording_lines(path), host, port, options, stop)
