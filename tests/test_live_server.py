"""The live TCP server and its client, over real sockets on loopback, with the real LiveSession.

Each test starts a server on 127.0.0.1 port 0 in a thread and talks to it
as a headset would (``send_lines``) or as a broken one would (a raw socket
that cuts a line, sends garbage, stalls or floods). What is asserted is what
a user sees: the reply lines, the log lines, and the files in each session's
folder, the received recording byte for byte the lines that were sent whole.
Recordings are cut to a few hundred frames and sent fast, to keep the file
within a minute.
"""
import asyncio
import csv
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from vrdemo.live.client import SendOptions, recording_lines, send, send_lines
from vrdemo.live.hub import Hub
from vrdemo.live.server import (TOKEN_REQUIRED, LiveServer, ServerError, ServerOptions, _Lines,
                                check_options, is_loopback, serve)
from vrdemo.live.session import LiveSession
from vrdemo.reasoner.pipeline import reason
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.tree import load_model

EXAMPLES = Path(__file__).parent.parent / "sim" / "examples"
FAST = 200.0


@pytest.fixture(scope="module")
def model():
    return load_model(None, load_rules())


def head(name: str, frames: int) -> list[bytes]:
    """The header and first ``frames`` frame lines of an example recording."""
    out = []
    for line in recording_lines(EXAMPLES / f"{name}.jsonl.gz"):
        out.append(line)
        if len(out) > frames:
            break
    return out


class Running:
    """A server running in a thread: its address, its log lines, and a way to stop it."""

    def __init__(self, model, tmp_path: Path, runner=None, **options):
        self.out = tmp_path / "live"
        self.options = ServerOptions(out_dir=self.out, png=False, **options)
        self.logs: list[str] = []
        self.hub = Hub()
        self.stop_event = threading.Event()
        self.summaries = None
        started = threading.Event()

        def ready(host, port):
            self.host, self.port = host, port
            started.set()

        def run():
            if runner is None:
                self.summaries = serve(model, self.options, hub=self.hub, stop=self.stop_event, ready=ready,
                                       log=self.logs.append)
            else:
                self.summaries = runner(self.options, self.stop_event, ready, self.logs.append)

        self.thread = threading.Thread(target=run, daemon=True)
        self.thread.start()
        assert started.wait(30), "the server did not start"

    def stop(self, timeout: float = 60) -> None:
        self.stop_event.set()
        self.thread.join(timeout)
        assert not self.thread.is_alive(), "the server did not stop"

    def wait_log(self, text: str, timeout: float = 30) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for line in list(self.logs):
                if text in line:
                    return line
            time.sleep(0.02)
        raise AssertionError(f"no log line with {text!r}: {self.logs}")

    def folder(self, name: str) -> Path:
        return self.out / name

    def recording(self, name: str) -> bytes:
        return (self.out / name / f"{name}.jsonl").read_bytes()


@pytest.fixture
def running(model, tmp_path):
    servers = []

    def start(**options):
        s = Running(model, tmp_path, **options)
        servers.append(s)
        return s
    yield start
    for s in servers:
        if s.thread.is_alive():
            s.stop()


def raw_client(port: int, chunks: list[bytes], end: str = "eof", pause: float = 0.0, timeout: float = 60):
    """Send ``chunks`` on a plain socket, then end as told; the reply lines.

    ``end``: ``eof`` shuts the writing side (the normal end) and reads the
    replies; ``close`` drops the connection without reading (a client gone);
    ``wait`` sends nothing more and reads until the server closes.
    """
    sock = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    try:
        for c in chunks:
            sock.sendall(c)
            if pause:
                time.sleep(pause)
        if end == "close":
            return []
        if end == "eof":
            sock.shutdown(socket.SHUT_WR)
        data = b""
        while True:
            got = sock.recv(65536)
            if not got:
                break
            data += got
        return data.decode().splitlines()
    finally:
        sock.close()


def labels(csv_path: Path) -> list[tuple]:
    with open(csv_path, newline="") as fh:
        return [(r["t"], r["left"], r["right"], r["both"]) for r in csv.DictReader(fh)]


# --- one session, several at once ----------------------------------------------------------------

def test_one_session_replies_files_and_labels(running, model, tmp_path):
    """A headset's whole session: ``ok`` after the header, ``end`` after EOF, the batch pipeline's labels."""
    srv = running()
    lines = head("truss_p1", 300)
    res = send_lines(lines, srv.host, srv.port, SendOptions(speed=FAST))
    folder = srv.folder("session-001")
    assert res.ok, res
    assert res.replies[0].startswith("ok session-001 lookahead ")
    assert res.replies[0].endswith(" s") and float(res.replies[0].split()[3]) == pytest.approx(res.lookahead_s)
    assert res.replies[1:] == (f"end session-001 frames 300 files {folder}",)
    assert (res.session, res.frames, res.lines_sent) == ("session-001", 300, 301)
    assert srv.recording("session-001") == b"".join(lines)
    sent = tmp_path / "sent.jsonl"
    sent.write_bytes(b"".join(lines))
    reason(sent, model, frames_csv=tmp_path / "batch.csv")
    assert labels(folder / "session-001.frames.csv") == labels(tmp_path / "batch.csv")
    assert {"session-001.frames.csv", "session-001.segments.json", "session-001.taskgraph.json"} <= {
        p.name for p in folder.iterdir()}
    assert srv.wait_log("session-001 started: tcp 127.0.0.1:")
    assert srv.wait_log("session-001 ended (client ended): 300 frames")
    events = [e["event"] for e in srv.hub.history("session-001")]
    assert events[0] == "session" and events[-1] == "end"


def test_send_plays_a_file_at_its_rate(running, tmp_path):
    """``send`` reads a gzip recording and paces it by the frames' ``t``: 90 frames at speed 10 take ~0.1 s."""
    srv = running()
    rec = tmp_path / "short.jsonl"
    rec.write_bytes(b"".join(head("truss_p1", 91)))
    res = send(rec, srv.host, srv.port, SendOptions(speed=10.0))
    assert res.ok and res.frames == 91
    assert srv.recording("session-001") == rec.read_bytes()
    t_last = json.loads(head("truss_p1", 91)[-1])["t"]
    assert res.seconds >= t_last / 10.0


def test_three_clients_at_once_each_their_own_session(running):
    """Concurrent clients get distinct names and folders, in order of connection, each its own lines only."""
    srv = running()
    recs = {"truss_p1": head("truss_p1", 250), "truss_p2": head("truss_p2", 250), "screw_p1": head("screw_p1", 250)}
    results = {}

    def one(name):
        results[name] = send_lines(recs[name], srv.host, srv.port, SendOptions(speed=40.0))

    threads = [threading.Thread(target=one, args=(n,)) for n in recs]
    for t in threads:
        t.start()
        time.sleep(0.05)
    for t in threads:
        t.join(60)
    assert all(r.ok for r in results.values()), results
    names = {r.session for r in results.values()}
    assert names == {"session-001", "session-002", "session-003"}
    for rec, r in results.items():
        assert srv.recording(r.session) == b"".join(recs[rec])
        assert sorted(p.name for p in srv.folder(r.session).iterdir()) == sorted(
            f"{r.session}{e}" for e in (".jsonl", ".frames.csv", ".segments.json", ".facts.nt", ".taskgraph.json"))


def test_names_never_reuse_an_earlier_runs_folder(running, tmp_path):
    """A second server on the same folder goes on after the sessions on disk, so it overwrites none."""
    (tmp_path / "live" / "session-001").mkdir(parents=True)
    srv = running()
    res = send_lines(head("truss_p1", 20), srv.host, srv.port, SendOptions(speed=FAST))
    assert res.session == "session-002" and res.ok
    assert list((tmp_path / "live" / "session-001").iterdir()) == []


def test_a_connection_without_lines_is_no_session(running):
    """A probe that connects and ends without a line gets one error line and leaves no folder, no name used."""
    srv = running()
    assert raw_client(srv.port, []) == ["error: the connection ended before the header"]
    assert srv.wait_log("closed before any line").startswith("tcp 127.0.0.1:")
    res = send_lines(head("truss_p1", 5), srv.host, srv.port, SendOptions(speed=FAST))
    assert res.session == "session-001" and sorted(p.name for p in srv.out.iterdir()) == ["session-001"]


# --- the token ----------------------------------------------------------------------------------

def test_token_refused_then_accepted_and_never_shown(running):
    """Without the right first line: the one refusal; with it: a session. The token is in no log, reply or file."""
    token = "Tk-9f3a77c1e2"
    srv = running(token=token)
    lines = head("truss_p1", 30)
    none = raw_client(srv.port, lines)
    wrong = raw_client(srv.port, [b"TOKEN not-" + token.encode() + b"\n"] + lines)
    assert none == wrong == [f"error: {TOKEN_REQUIRED}"]
    good = send_lines(lines, srv.host, srv.port, SendOptions(speed=FAST, token=token))
    assert good.ok and good.session == "session-001", good
    assert srv.recording("session-001") == b"".join(lines)           # the TOKEN line is not the recording's
    srv.stop()
    assert len([x for x in srv.logs if x.endswith(" refused: no valid token")]) == 2
    shown = "\n".join(srv.logs + none + wrong + list(good.replies) + [repr(srv.options), repr(good)])
    assert token not in shown
    for p in srv.out.rglob("*"):
        if p.is_file():
            assert token.encode() not in p.read_bytes(), p


def test_a_token_line_to_a_server_without_token_is_dropped(running):
    """A client set up with a token still works against a loopback server that asks none."""
    srv = running()
    lines = head("truss_p1", 20)
    res = send_lines(lines, srv.host, srv.port, SendOptions(speed=FAST, token="abc"))
    assert res.ok and srv.recording("session-001") == b"".join(lines)


def test_listening_beyond_loopback_needs_a_token(model):
    """Refused before any socket is opened; loopback needs no token, any address is fine with one."""
    with pytest.raises(ServerError, match="without a token"):
        serve(model, ServerOptions(host="0.0.0.0", port=0))
    with pytest.raises(ServerError, match="without a token"):
        serve(model, ServerOptions(host="", port=0))
    check_options(ServerOptions(host="0.0.0.0", token="x1"))
    check_options(ServerOptions(host="127.0.0.1"))
    with pytest.raises(ServerError, match="one word"):
        check_options(ServerOptions(token="two words"))
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        with pytest.raises(ServerError, match="cannot listen on 127.0.0.1:"):
            serve(model, ServerOptions(port=taken.getsockname()[1]))
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("") and not is_loopback("192.0.2.1")


# --- faults ---------------------------------------------------------------------------------------

def test_disconnect_mid_line_keeps_the_whole_lines(running):
    """The cut-off line is dropped and logged as cut off; the lines before it are written whole."""
    srv = running()
    lines = head("truss_p1", 60)
    raw_client(srv.port, [b"".join(lines[:51]), lines[51][:40]], end="close")
    log = srv.wait_log("session-001 ended")
    assert "line 52 cut off (40 bytes dropped)" in log and "50 frames" in log
    assert srv.recording("session-001") == b"".join(lines[:51])
    assert (srv.folder("session-001") / "session-001.frames.csv").exists()


def test_garbage_line_ends_the_session_naming_it(running):
    """A line that is not JSON: ``error:`` naming its line; the frames before it are written."""
    srv = running()
    lines = head("truss_p1", 40)
    # each part in a read of its own: the session holds the garbage back until the next line shows it is no last line
    replies = raw_client(srv.port, [b"".join(lines[:21]), b"this is not json\n", b"".join(lines[21:])], pause=0.2)
    assert replies[0].startswith("ok session-001 ")
    assert len(replies) == 2 and replies[1].startswith("error: line 22") and "JSON" in replies[1]
    assert srv.recording("session-001") == b"".join(lines[:21])
    assert "line 22" in srv.wait_log("session-001 ended")
    replies = raw_client(srv.port, [b"".join(lines[:21]), b"{not json either\n"])     # the last line, whole
    assert replies[1:] == ["error: line 22: not valid JSON; each frame is one JSON object on one line"]
    assert srv.recording("session-002") == b"".join(lines[:21])
    assert (srv.folder("session-002") / "session-002.frames.csv").exists()


def test_a_second_header_is_a_bad_frame(running):
    """The header sent twice: the second is line 2, a frame without its fields."""
    srv = running()
    lines = head("truss_p1", 5)
    replies = raw_client(srv.port, [lines[0], lines[0]] + lines[1:])
    assert replies[0].startswith("ok session-001 ")
    assert len(replies) == 2 and replies[1].startswith("error: line 2"), replies
    assert srv.recording("session-001") == lines[0]


def test_a_stalled_client_is_ended_with_what_it_sent(running):
    """No line for ``idle_timeout_s``: one error line, the session closed with its frames."""
    srv = running(idle_timeout_s=0.5)
    lines = head("truss_p1", 30)
    started = time.monotonic()
    replies = raw_client(srv.port, [b"".join(lines), lines[1][:30]], end="wait")
    assert time.monotonic() - started >= 0.5
    assert replies[0].startswith("ok session-001 ") and replies[1:] == ["error: no line for 0.5 s"]
    assert srv.recording("session-001") == b"".join(lines)
    assert "no line for 0.5 s" in srv.wait_log("session-001 ended") and "30 frames" in srv.logs[-1]


def test_a_line_over_the_limit_ends_the_session(running):
    """A line longer than ``max_line_bytes``, with or without its newline: refused, never held whole."""
    srv = running(max_line_bytes=2048)
    lines = head("truss_p1", 10)
    huge = b'{"t": 9, "pad": "' + b"x" * 100_000
    replies = raw_client(srv.port, [b"".join(lines), huge])
    assert replies[1:] == ["error: line 12: longer than 2048 bytes"], replies
    assert srv.recording("session-001") == b"".join(lines)
    replies = raw_client(srv.port, [b"".join(lines[:3]) + huge + b'"}\n'])
    assert replies[1:] == ["error: line 4: longer than 2048 bytes"], replies
    assert srv.recording("session-002") == b"".join(lines[:3])


def test_line_splitting_holds_at_most_one_line():
    """However the bytes come, the unfinished line kept never exceeds the limit."""
    s = _Lines(1024)
    assert s.take(b'{"a": 1}\n{"b"') == [b'{"a": 1}\n']
    assert s.take(b': 2}\n') == [b'{"b": 2}\n'] and s.ended == 2
    for _ in range(100):
        s.take(b"y" * 100)
        assert len(s.partial) <= 1024
    assert s.too_long == 3 and s.take(b"\n{}\n") == []


def test_faults_leave_other_sessions_and_the_server_going(running):
    """While one headset streams, others cut off, send garbage and a second header: it is not disturbed."""
    srv = running()
    lines = head("truss_p1", 300)
    result = {}
    good = threading.Thread(target=lambda: result.update(r=send_lines(lines, srv.host, srv.port,
                                                                      SendOptions(speed=4.0))))
    good.start()
    srv.wait_log("session-001 started")
    raw_client(srv.port, [b"".join(lines[:11]), lines[11][:10]], end="close")
    raw_client(srv.port, [b"".join(lines[:5]), b"\x00\xff garbage\n", lines[5]])
    raw_client(srv.port, [lines[0], lines[0]])
    good.join(60)
    r = result["r"]
    assert r.ok and r.session == "session-001" and r.frames == 300, r
    assert srv.recording("session-001") == b"".join(lines)
    for name in ("session-002", "session-003", "session-004"):
        assert "frames" in srv.wait_log(f"{name} ended (")


def test_too_many_sessions_at_once_are_refused(running):
    srv = running(max_sessions=1, idle_timeout_s=5)
    lines = head("truss_p1", 3)
    first = socket.create_connection((srv.host, srv.port))
    try:
        first.sendall(lines[0])
        srv.wait_log("session-001 started")
        assert raw_client(srv.port, lines) == ["error: too many sessions at once (1); try again later"]
    finally:
        first.close()


class _SlowSession(LiveSession):
    """The real session, made to take each line slowly while ``slow`` is set (a busy recogniser)."""
    slow = threading.Event()
    fed = 0

    def feed_lines(self, raws):
        if _SlowSession.slow.is_set():
            time.sleep(0.005 * len(raws))
        _SlowSession.fed += len(raws)
        super().feed_lines(raws)


def test_a_flooding_client_is_held_back_not_buffered(model, tmp_path):
    """A client sending far faster than its session is served: TCP holds it back, the server's memory stays bounded.

    The server reads no more while the session is busy, so the bytes the
    client gets to send are only what the two kernels' socket buffers and
    the server's bounded reading hold: megabytes, not the gigabytes the
    client offers. Stopping the server then ends the session with what it had.
    """
    def runner(options, stop, ready, log):
        srv = LiveServer(model, options, log=log, session_factory=lambda o, p: _SlowSession(model, o, p))
        return asyncio.run(srv.run(stop, ready))

    _SlowSession.slow.set()
    srv = Running(model, tmp_path, runner=runner)
    try:
        header, first = head("truss_p1", 1)
        frame = json.loads(first)
        sock = socket.create_connection((srv.host, srv.port))
        sock.sendall(header)
        sock.setblocking(False)
        pushed, i, buf = 0, 0, b""
        deadline = time.monotonic() + 1.5
        while time.monotonic() < deadline:
            if not buf:
                frame["t"] = i / 90.0
                i += 1
                buf = json.dumps(frame).encode() + b"\n"
            try:
                n = sock.send(buf)
                pushed += n
                buf = buf[n:]
            except BlockingIOError:
                time.sleep(0.01)
        assert pushed < 48 * 1024 * 1024, pushed       # unbounded reading would take gigabytes here
        _SlowSession.slow.clear()
        srv.stop()
        sock.close()
        log = srv.wait_log("session-001 ended")
        assert "the server stopped" in log
        rec = srv.recording("session-001")
        assert rec.endswith(b"\n") and rec.count(b"\n") == _SlowSession.fed
    finally:
        _SlowSession.slow.clear()
        if srv.thread.is_alive():
            srv.stop()


# --- stopping -------------------------------------------------------------------------------------

def test_stop_event_closes_every_open_session(running):
    """Stopping mid-stream: each client told, each session's files written from what it had."""
    srv = running()
    lines = head("truss_p1", 300)
    results = {}

    def one(k):
        results[k] = send_lines(lines, srv.host, srv.port, SendOptions(speed=1.0))

    threads = [threading.Thread(target=one, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    srv.wait_log("session-002 started")
    time.sleep(0.5)
    srv.stop()
    for t in threads:
        t.join(30)
    for r in results.values():
        assert r.error == "the server stopped" and r.replies[-1] == "error: the server stopped", (r, srv.logs)
        rec = srv.recording(r.session)
        assert b"".join(lines).startswith(rec) and rec.count(b"\n") > 1
        assert (srv.folder(r.session) / f"{r.session}.frames.csv").exists()
    assert len(srv.summaries) == 2
    assert srv.logs[-1] == "stopped: 2 session(s)"


_SERVE_SCRIPT = """
import sys
from pathlib import Path
from vrdemo.live.server import serve, ServerOptions
from vrdemo.reasoner.tree import load_model
from vrdemo.reasoner.rules import load_rules
model = load_model(None, load_rules())
serve(model, ServerOptions(out_dir=Path(sys.argv[1]), png=False),
      ready=lambda h, p: print("PORT", p, flush=True), log=lambda line: print(line, flush=True))
print("RETURNED", flush=True)
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_stops_the_server_cleanly(tmp_path, sig):
    """SIGTERM or Ctrl-C: the open session is closed (its files written), the client told, exit status 0."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    proc = subprocess.Popen([sys.executable, "-c", _SERVE_SCRIPT, str(tmp_path)], stdout=subprocess.PIPE,
                            text=True, env=env)
    try:
        port = None
        for line in proc.stdout:
            if line.startswith("PORT "):
                port = int(line.split()[1])
                break
        assert port, "the server did not start"
        lines = head("truss_p1", 40)
        sock = socket.create_connection(("127.0.0.1", port), timeout=30)
        sock.sendall(b"".join(lines))
        assert sock.recv(200).startswith(b"ok session-001 ")
        proc.send_signal(sig)
        reply = b""
        while not reply.endswith(b"\n"):
            got = sock.recv(200)
            if not got:
                break
            reply += got
        sock.close()
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert reply == b"error: the server stopped\n"
    assert proc.returncode == 0
    assert "session-001 ended (the server stopped): 40 frames" in out and "RETURNED" in out
    assert (tmp_path / "session-001" / "session-001.jsonl").read_bytes() == b"".join(lines)
    assert (tmp_path / "session-001" / "session-001.frames.csv").exists()
