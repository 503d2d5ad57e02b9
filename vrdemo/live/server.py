"""The TCP live input: headsets send recordings line by line, each connection one live session.

docs/live-protocol.md is the protocol this module implements: UTF-8 JSON
lines exactly as a recording file (the header, then frames), an optional
``TOKEN <token>`` line before them, and one-line replies (``ok``, ``end``,
``error:``). The server's job is only the connection: it names the session
(never from the client's input, so no client can reach another's folder),
frames the bytes into lines with a bounded buffer, feeds them to the
:class:`~vrdemo.live.session.LiveSession` off the event loop, and ends every
session, however its connection ends, with one line to the client, one line
in the log and ``session.close(reason)``, which writes what it had whole.

Memory stays bounded whatever a client sends: the server reads at most
:data:`READ_CHUNK` bytes at a time, keeps at most ``max_line_bytes`` of a
line not yet ended, and does not read again until the session has taken the
lines it already has, so a client that sends faster than its session is
served is held back by TCP itself (its sends block) instead of filling the
server's memory.
"""
from __future__ import annotations

import asyncio
import hmac
import json
import ipaddress
import signal
import socket
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Protocol

from vrdemo.reasoner.errors import VrdemoError

__all__ = ["ServerOptions", "ServerError", "LiveServer", "serve", "is_loopback", "check_token", "check_options",
           "READ_CHUNK", "TOKEN_REQUIRED"]

#: The most bytes one read takes from a connection (asyncio's stream buffer holds at most twice it).
READ_CHUNK = 64 * 1024

#: The reply to a connection whose first line is not the server's ``TOKEN`` line.
TOKEN_REQUIRED = "a token is required (TOKEN <token> as the first line)"

# How long the server goes on reading (and dropping) what a client still sends after the
# server's last reply, so that closing with unread data does not reset the connection and
# lose that reply before the client reads it.
_LINGER_S = 1.0
_LINGER_BYTES = 8 * 1024 * 1024
# How long a reply may wait for a client that does not read.
_REPLY_TIMEOUT_S = 5.0
# Lines read at once up to this many bytes are fed to their session on the loop's own thread (a few
# frames: well under a millisecond of recognition each); more go to a worker thread.
_FEED_HERE_BYTES = 16 * 1024
# How often the server looks at the ``stop`` event.
_STOP_POLL_S = 0.05


class ServerError(VrdemoError):
    """The server cannot start as asked (an unsafe address, a bad token), said in one line."""


@dataclass(frozen=True)
class ServerOptions:
    """How the live server listens and what it allows each connection.

    ``port`` 0 picks a free port (``serve``'s ``ready`` callable is told
    which). ``out_dir`` holds one folder per session, ``out_dir/<name>/``;
    None writes nothing. ``token``, when given, must be each connection's
    first line as ``TOKEN <token>``; listening beyond loopback requires one.
    ``max_line_bytes`` bounds one line (a longer one ends the session),
    ``idle_timeout_s`` the time a connection may go without a complete line,
    ``max_sessions`` the connections served at once (more are refused);
    ``png`` whether each session's files include the timeline picture (the
    slowest of them to make).
    """
    host: str = "127.0.0.1"
    port: int = 0
    out_dir: Path | None = None
    token: str | None = field(default=None, repr=False)    # never shown, not even in a repr
    min_frames: int = 1
    max_line_bytes: int = 1024 * 1024
    idle_timeout_s: float = 30.0
    max_sessions: int = 32
    png: bool = True


class Session(Protocol):
    """What the server needs of a live session (``LiveSession`` is one).

    A session that also has ``feed_lines(list)`` is given the lines that
    arrived together in one call.
    """

    header: Any
    frames: int
    lookahead_s: float | None

    def feed(self, raw: bytes) -> None: ...

    def close(self, reason: str | None = None) -> Any: ...


#: Makes a session: ``(SessionOptions, publish) -> Session``.
SessionFactory = Callable[[Any, "Callable[[dict], None] | None"], Session]


def is_loopback(host: str) -> bool:
    """Whether every address ``host`` names is this machine's own (127.0.0.0/8, ::1).

    A name is resolved; the empty host and the wildcard addresses listen
    on every interface, so they are not loopback.

    >>> is_loopback("127.0.0.1"), is_loopback("::1"), is_loopback("0.0.0.0"), is_loopback("192.0.2.7")
    (True, True, False, False)
    """
    if host in ("", "0.0.0.0", "::"):
        return False
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        pass
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except socket.gaierror:
        return False
    return bool(infos) and all(ipaddress.ip_address(i[4][0].split("%")[0]).is_loopback for i in infos)


def check_token(token: str | None) -> None:
    """Refuse a token that cannot travel as the word after ``TOKEN`` on one line."""
    if token is None:
        return
    if not token or any(c.isspace() for c in token) or not token.isprintable():
        raise ServerError("the token must be one word of printable characters, without spaces")


def check_options(options: ServerOptions) -> None:
    """Refuse, before listening, what would be unsafe or cannot work.

    Listening beyond loopback without a token would let anyone who can
    reach the port start sessions and fill ``out_dir``.
    """
    check_token(options.token)
    if options.token is None and not is_loopback(options.host):
        raise ServerError(f"refusing to listen on {options.host or 'every interface'} without a token: "
                          "anyone who can reach it could send sessions; give a token, or listen on 127.0.0.1")
    if options.max_line_bytes < 1024:
        raise ServerError(f"max_line_bytes must be at least 1024, got {options.max_line_bytes}")
    if not options.idle_timeout_s > 0:
        raise ServerError(f"idle_timeout_s must be above 0, got {options.idle_timeout_s}")
    if options.max_sessions < 1:
        raise ServerError(f"max_sessions must be at least 1, got {options.max_sessions}")


def _seconds(x: float) -> str:
    """Seconds as the replies write them: ``0.5``, ``30``, ``0.367``."""
    return f"{round(float(x), 3):g}"


def _describe(e: BaseException) -> str:
    """One line for the client and the log: ``line N: field: reason`` for a recording error.

    Built from the error's parts where it has them, so that no server path
    (the recording error's ``path``) reaches the client.
    """
    reason = getattr(e, "reason", None)
    if isinstance(reason, str):
        parts = []
        if getattr(e, "line", None) is not None:
            parts.append(f"line {e.line}")
        if getattr(e, "field", None):
            parts.append(str(e.field))
        parts.append(reason)
        text = ": ".join(parts)
    else:
        text = str(e) or type(e).__name__
    return " ".join(text.split())


class _Fault(Exception):
    """A connection's end other than the client's clean EOF: the reply and close reason."""

    def __init__(self, reply: str, log: str | None = None):
        super().__init__(reply)
        self.reply = reply
        self.log = log or reply


class _CutOff(_Fault):
    """The connection ended inside a line: the complete lines count, the cut-off one does not."""


@dataclass
class _Lines:
    """Splits a connection's bytes into lines, holding at most ``max_line_bytes`` of an unfinished one."""
    max_line_bytes: int
    partial: bytearray = field(default_factory=bytearray)
    ended: int = 0                  # complete lines taken so far (a TOKEN line included)
    too_long: int | None = None     # the connection's line number of a line over the limit, once one came

    def take(self, data: bytes) -> list[bytes]:
        """The complete lines ``data`` finishes, each with its newline; the rest is kept.

        At a line over the limit it stops: the lines before it are returned
        (they are whole, so they count) and ``too_long`` names it.
        """
        out: list[bytes] = []
        start = 0
        while self.too_long is None:
            nl = data.find(b"\n", start)
            if nl < 0:
                self.partial += data[start:]
                if len(self.partial) > self.max_line_bytes:
                    self._refuse(out)
                break
            if len(self.partial) + nl - start > self.max_line_bytes:
                self._refuse(out)
                break
            if self.partial:
                self.partial += data[start:nl + 1]
                out.append(bytes(self.partial))
                self.partial.clear()
            else:
                out.append(data[start:nl + 1])
            start = nl + 1
        self.ended += len(out)
        return out

    def _refuse(self, out: list[bytes]) -> None:
        self.too_long = self.ended + len(out) + 1
        self.partial.clear()


class _Connection:
    """One client: its streams, its session once it has one, and what the server replied."""

    def __init__(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter, options: ServerOptions):
        self.reader = reader
        self.writer = writer
        peer = writer.get_extra_info("peername")
        self.source = f"tcp {peer[0]}:{peer[1]}" if isinstance(peer, tuple) else "tcp"
        self.lines = _Lines(options.max_line_bytes)
        self.token_lines = 0            # 1 when the first line was a TOKEN line (it is not the recording's)
        self.session: Session | None = None
        self.name: str | None = None
        self.folder: Path | None = None
        self.said_ok = False
        self.pending: asyncio.Future | None = None   # the feed running in a worker thread
        self.early: list[bytes] = []    # lines that came in the same read as the TOKEN line
        self.last: tuple[int, bytes] | None = None   # the last non-blank line fed: its number, its bytes
        self.finishing = False          # past reading: the server's stop no longer interrupts it

    def recording_line(self, k: int) -> int:
        """The recording's line number of the connection's ``k``-th line (1-based), past any TOKEN line."""
        return k - self.token_lines

    async def reply(self, text: str) -> None:
        """Write one reply line; a client that has gone or does not read is not waited for long."""
        if self.writer.is_closing():
            return
        try:
            self.writer.write(text.encode("utf-8") + b"\n")
            await asyncio.wait_for(self.writer.drain(), _REPLY_TIMEOUT_S)
        except (OSError, asyncio.TimeoutError, RuntimeError):
            pass

    async def hang_up(self) -> None:
        """Close after the last reply, reading (and dropping) what the client still sends for a moment.

        Closing a socket that has unread bytes resets the connection, and the
        client may then lose the reply before it reads it; ending our side
        first and draining a little lets the reply arrive.
        """
        try:
            if self.writer.can_write_eof():
                self.writer.write_eof()
        except (OSError, RuntimeError):
            pass
        deadline = time.monotonic() + _LINGER_S
        dropped = 0
        try:
            while dropped < _LINGER_BYTES:
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                data = await asyncio.wait_for(self.reader.read(READ_CHUNK), left)
                if not data:
                    break
                dropped += len(data)
        except (OSError, asyncio.TimeoutError, asyncio.IncompleteReadError):
            pass
        self.writer.close()
        try:
            await asyncio.wait_for(self.writer.wait_closed(), _REPLY_TIMEOUT_S)
        except (OSError, asyncio.TimeoutError):
            pass


def _default_factory(model) -> SessionFactory:
    """Sessions of the real recogniser (imported here: the session module is the heavy part)."""
    from .session import LiveSession

    def make(options, publish):
        return LiveSession(model, options, publish)
    return make


def _session_options(**kw):
    from .session import SessionOptions
    return SessionOptions(**kw)


def _feed_lines(session: Session, lines: list[bytes]) -> tuple[bool, BaseException | None]:
    """Feed ``lines`` in order (in a worker thread): whether the header came in them, and the error or None.

    Lines that arrived together go in together when the session can take
    them so (``feed_lines``: read as one block, much faster than one by one).
    """
    had_header = session.header is not None
    try:
        many = getattr(session, "feed_lines", None)
        if many is not None:
            many(lines)
        else:
            for raw in lines:
                session.feed(raw)
    except Exception as e:         # a bad line, or a fault of the session: this session ends, no other
        return (not had_header and session.header is not None), e
    return (not had_header and session.header is not None), None


class LiveServer:
    """The live TCP server: accepts connections, runs one session each, ends each with one reply.

    :func:`serve` is the blocking form; this class is for running the
    server inside an event loop of one's own (``await server.run(...)``).
    ``session_factory`` makes each session from its ``SessionOptions`` and
    the publish callable; by default the real ``LiveSession`` of ``model``.
    """

    def __init__(self, model, options: ServerOptions, *, publish: Callable[[dict], None] | None = None,
                 log: Callable[[str], None] | None = None, session_factory: SessionFactory | None = None):
        check_options(options)
        self.options = options
        self._publish = publish
        self._log = log or (lambda line: None)
        self._factory = session_factory or _default_factory(model)
        self._next = 1
        self._active = 0
        self._stopping = False
        self._tasks: dict[asyncio.Task, _Connection] = {}
        self._summaries: list[Any] = []
        self._pool: ThreadPoolExecutor | None = None
        self._server: asyncio.Server | None = None
        self.address: tuple[str, int] | None = None

    # -- naming -----------------------------------------------------------------------------

    def _new_name(self) -> str:
        """The next free ``session-NNN``: in order of connection, never one whose folder exists.

        Skipping names already on disk keeps a second run on the same
        ``out_dir`` from mixing its sessions into an earlier run's folders.
        """
        while True:
            name = f"session-{self._next:03d}"
            self._next += 1
            if self.options.out_dir is None or not (Path(self.options.out_dir) / name).exists():
                return name

    # -- running ----------------------------------------------------------------------------

    async def run(self, stop: threading.Event | None = None,
                  ready: Callable[[str, int], None] | None = None) -> list[Any]:
        """Serve until ``stop`` is set (or SIGINT/SIGTERM in the main thread); the sessions' summaries.

        Stopping closes every session still open (each writes its files
        and its client gets ``error: the server stopped``) before returning.
        """
        stop = stop or threading.Event()
        loop = asyncio.get_running_loop()
        self._pool = ThreadPoolExecutor(max_workers=self.options.max_sessions + 1, thread_name_prefix="live")
        signals = self._catch_signals(loop, stop)
        try:
            self._server = await self._listen()
            sock = self._server.sockets[0].getsockname()
            self.address = (sock[0], sock[1])
            if ready is not None:
                ready(self.address[0], self.address[1])
            while not stop.is_set():
                await asyncio.sleep(_STOP_POLL_S)
            await self._shut_down()
        finally:
            self._restore_signals(loop, signals)
            self._pool.shutdown(wait=True)
        self._log(f"stopped: {len(self._summaries)} session(s)")
        return list(self._summaries)

    async def _listen(self) -> asyncio.Server:
        """The listening socket; a port in use or an address not this machine's is a :class:`ServerError`."""
        try:
            return await asyncio.start_server(self._handle, self.options.host, self.options.port, limit=READ_CHUNK)
        except OSError as e:
            raise ServerError(f"cannot listen on {self.options.host}:{self.options.port}: "
                              f"{e.strerror or e}") from None

    async def _shut_down(self) -> None:
        """Stop accepting, then end every open session (their files written) and wait for them all."""
        self._server.close()
        self._stopping = True          # seen by a reader whose cancellation asyncio.wait_for lost to a read
        while self._tasks:             # a connection accepted just before the close is ended too
            tasks = list(self._tasks)
            for t in tasks:
                conn = self._tasks.get(t)
                if conn is not None and not conn.finishing:   # one already ending goes on to its reply
                    t.cancel()
            # a cancellation can be lost when it meets a step that is just completing (asyncio.wait_for,
            # before Python 3.12): those not ending soon are cancelled again
            await asyncio.wait(tasks, timeout=_STOP_POLL_S * 4)
        await self._server.wait_closed()

    @staticmethod
    def _catch_signals(loop, stop: threading.Event) -> list[int]:
        """SIGINT and SIGTERM set ``stop`` (only the main thread can take signals)."""
        if threading.current_thread() is not threading.main_thread():
            return []
        caught = []
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                loop.add_signal_handler(sig, stop.set)
                caught.append(sig)
            except (NotImplementedError, RuntimeError, ValueError):
                pass
        return caught

    @staticmethod
    def _restore_signals(loop, caught: list[int]) -> None:
        for sig in caught:
            loop.remove_signal_handler(sig)

    # -- one connection ---------------------------------------------------------------------

    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        """One connection, start to end; every way it can end goes through :meth:`_finish`."""
        task = asyncio.current_task()
        conn = _Connection(reader, writer, self.options)
        self._tasks[task] = conn
        try:
            if self._active >= self.options.max_sessions:
                await conn.reply(f"error: too many sessions at once ({self.options.max_sessions}); try again later")
                self._log(f"{conn.source}: refused: too many sessions at once ({self.options.max_sessions})")
                await conn.hang_up()
                return
            self._active += 1          # held until the session's files are written: closing is work too
            try:
                try:
                    fault = await self._serve_connection(conn)
                except asyncio.CancelledError:
                    fault = _Fault("the server stopped")
                except Exception as e:     # a fault of the server's own code: this connection ends, no other
                    fault = _Fault(f"internal error: {_describe(e)}")
                conn.finishing = True
                await self._finish(conn, fault)
            finally:
                self._active -= 1
        finally:
            self._tasks.pop(task, None)

    async def _serve_connection(self, conn: _Connection) -> _Fault | None:
        """Read lines until the client's EOF (None) or a fault (returned, not raised)."""
        try:
            if self.options.token is not None:
                if not await self._check_token(conn):
                    return _Fault(TOKEN_REQUIRED, "refused: no valid token")
            await self._pump(conn)
            return None
        except _Fault as f:
            return f

    async def _read(self, conn: _Connection, deadline: float) -> bytes:
        """The next bytes of the connection (b"" at EOF); a fault when no line ended by ``deadline``."""
        left = deadline - time.monotonic()
        try:
            if left <= 0:
                raise asyncio.TimeoutError
            return await asyncio.wait_for(conn.reader.read(READ_CHUNK), left)
        except asyncio.TimeoutError:
            raise _Fault(f"no line for {_seconds(self.options.idle_timeout_s)} s") from None
        except (ConnectionError, OSError):
            return b""                 # a reset is the client's end too; what it sent whole still counts

    async def _check_token(self, conn: _Connection) -> bool:
        """Whether the connection's first line is ``TOKEN <the token>`` (compared in constant time).

        The line's other bytes, if any came in the same read, are kept for
        the session; the token is never logged, echoed or written.
        """
        deadline = time.monotonic() + self.options.idle_timeout_s
        while True:
            try:
                data = await self._read(conn, deadline)
                lines = conn.lines.take(data)
            except _Fault:
                return False
            if lines or conn.lines.too_long is not None or not data:
                break
        if not lines:
            return False
        first, rest = lines[0], lines[1:]
        want = b"TOKEN " + self.options.token.encode("utf-8")
        if not hmac.compare_digest(first.rstrip(b"\r\n"), want):
            return False
        conn.token_lines = 1
        conn.early = rest
        return True

    def _start_session(self, conn: _Connection) -> None:
        """Name the connection's session (the server's name, never the client's) and make it."""
        conn.name = self._new_name()
        out = Path(self.options.out_dir) if self.options.out_dir is not None else None
        conn.folder = out / conn.name if out is not None else None
        opts = _session_options(name=conn.name, out_dir=conn.folder, min_frames=self.options.min_frames,
                                     source=conn.source, png=self.options.png)
        conn.session = self._factory(opts, self._publish)
        self._log(f"{conn.name} started: {conn.source}")

    async def _pump(self, conn: _Connection) -> None:
        """Feed complete lines to the session until EOF; a fault for a bad line, a stall or a flood.

        Nothing more is read while the session takes the lines already read,
        so the reading is held back to the session's pace (TCP pushes back on
        the client) and the memory held is one read and one line at most.
        """
        pending, conn.early = conn.early, []
        deadline = time.monotonic() + self.options.idle_timeout_s
        while True:
            if self._stopping:
                raise _Fault("the server stopped")
            if pending:
                if conn.session is None:       # made at the first line: a probe that sends none leaves nothing
                    self._start_session(conn)
                await self._feed(conn, pending)
                deadline = time.monotonic() + self.options.idle_timeout_s
            if conn.lines.too_long is not None:
                raise _Fault(f"line {conn.recording_line(conn.lines.too_long)}: "
                             f"longer than {self.options.max_line_bytes} bytes")
            data = await self._read(conn, deadline)
            if not data:
                if conn.lines.partial:
                    line = conn.recording_line(conn.lines.ended + 1)
                    raise _CutOff(f"line {line}: cut off (the connection ended inside it)",
                                  f"line {line} cut off ({len(conn.lines.partial)} bytes dropped): "
                                  "the client disconnected inside it")
                if conn.session is None:
                    raise _Fault("the connection ended before the header", "closed before any line")
                self._check_last_line(conn)
                return
            pending = conn.lines.take(data)
            if self.options.token is None:
                pending = self._drop_unasked_token(conn, pending)

    @staticmethod
    def _check_last_line(conn: _Connection) -> None:
        """A fault when the recording's last line is not JSON.

        The session holds such a line back (in a file it would be a cut-off
        last line); over TCP a line that ended in its newline was sent whole,
        so it is a bad frame, and the session is closed with that reason, which
        writes the lines before it.
        """
        if conn.last is None or conn.session.header is None:
            return
        number, raw = conn.last
        try:
            json.loads(raw)
        except ValueError:
            raise _Fault(f"line {conn.recording_line(number)}: not valid JSON; "
                         "each frame is one JSON object on one line") from None

    @staticmethod
    def _drop_unasked_token(conn: _Connection, lines: list[bytes]) -> list[bytes]:
        """A TOKEN line sent to a server that asks none is not the recording's: dropped, never logged."""
        if lines and conn.lines.ended == len(lines) and lines[0].startswith(b"TOKEN "):
            conn.token_lines = 1
            return lines[1:]
        return lines

    async def _feed(self, conn: _Connection, lines: list[bytes]) -> None:
        """Feed ``lines`` in a worker thread; say ``ok`` once the header is in; a fault on a bad line."""
        loop = asyncio.get_running_loop()
        for back, raw in enumerate(reversed(lines)):
            if raw.strip():
                conn.last = (conn.lines.ended - back, raw)
                break
        if sum(map(len, lines)) <= _FEED_HERE_BYTES:
            # a frame or a few, as a headset sends them: fed here, on the loop's thread; a worker thread
            # would take the interpreter's lock in turns with this one, which costs milliseconds a line
            header_now, error = _feed_lines(conn.session, lines)
        else:                          # a burst (a client catching up): off the loop, so others are served
            conn.pending = asyncio.ensure_future(loop.run_in_executor(self._pool, _feed_lines, conn.session, lines))
            header_now, error = await asyncio.shield(conn.pending)
            conn.pending = None
        if header_now and not conn.said_ok:
            conn.said_ok = True
            look = conn.session.lookahead_s
            await conn.reply(f"ok {conn.name} lookahead {_seconds(look) if look is not None else '?'} s")
        if error is not None:
            raise _Fault(_describe(error))

    async def _finish(self, conn: _Connection, fault: _Fault | None) -> None:
        """End the connection: the session closed with the reason, one reply, one log line."""
        if conn.pending is not None:                 # the server stopped while a feed ran: let it end first
            try:
                await conn.pending
            except Exception:
                pass
        if conn.session is None:
            await conn.reply(f"error: {fault.reply if fault else TOKEN_REQUIRED}")
            self._log(f"{conn.source}: {fault.log if fault else 'refused'}")
            await conn.hang_up()
            return
        reason = fault.reply if fault else None
        loop = asyncio.get_running_loop()
        try:
            summary = await loop.run_in_executor(self._pool, conn.session.close, reason)
        except Exception as e:         # the session could not write its files: said, and the server goes on
            summary = None
            reason = f"{reason + '; ' if reason else ''}closing failed: {_describe(e)}"
            fault = fault or _Fault(reason)
        if summary is not None:
            self._summaries.append(summary)
            if fault is None and getattr(summary, "reason", None):   # the session found a fault at its end
                fault = _Fault(" ".join(str(summary.reason).split()))
        frames = getattr(summary, "frames", conn.session.frames)
        folder = str(conn.folder) if conn.folder is not None else "none"
        if fault is None:
            await conn.reply(f"end {conn.name} frames {frames} files {folder}")
        else:
            await conn.reply(f"error: {fault.reply}")
        why = "client ended" if fault is None else fault.log
        self._log(f"{conn.name} ended ({why}): {frames} frames, files {folder}")
        await conn.hang_up()


def serve(model, options: ServerOptions, *, hub=None, publish: Callable[[dict], None] | None = None,
          stop: threading.Event | None = None, ready: Callable[[str, int], None] | None = None,
          log: Callable[[str], None] | None = None) -> list[Any]:
    """Run the live server until ``stop`` is set, SIGINT or SIGTERM; the summaries of its sessions.

    Blocking: runs its own asyncio loop in the calling thread. Every
    session's events go to ``hub`` (a :class:`~vrdemo.live.hub.Hub`) and to
    ``publish``, whichever are given. ``ready(host, port)`` is called once
    listening (the port chosen when ``options.port`` is 0). Raises
    :class:`ServerError` before listening when the options are unsafe (a
    non-loopback address without a token).
    """
    check_options(options)
    server = LiveServer(model, options, publish=_publisher(hub, publish), log=log)
    return asyncio.run(server.run(stop, ready))


def _publisher(hub, publish) -> Callable[[dict], None] | None:
    """One publish callable for the hub and the caller's own, whichever are given."""
    targets = [f for f in (getattr(hub, "publish", None), publish) if f is not None]
    if not targets:
        return None
    if len(targets) == 1:
        return targets[0]

    def both(event: dict) -> None:
        for f in targets:
            f(event)
    return both
