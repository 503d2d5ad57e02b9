"""Live: eight headsets at 90 Hz over TCP, from a frame's arrival to its labels being final.

Eight clients, in a process of their own, send the example recordings
truss_p1 to truss_p8 (eight people; 2 hands, 3 parts), one each, line by
line at their own rate to the live server
(:class:`vrdemo.live.server.LiveServer`, on loopback, in a thread), each
for ``seconds`` of demonstration. Every line's send time is kept; the
sessions are the real :class:`~vrdemo.live.session.LiveSession` s, noting
when each frame's labels came out and which arriving frame released them.
The delay of a frame is then (labels out) minus (the send of the frame that
released them): the look-ahead (frames the recogniser must wait for) is not
in it, the server's queueing, reading and recognition are.

Baseline, in the same run: the same eight clients sending the same lines to a
bare asyncio server that only splits them into lines and decodes each with
``json.loads`` (what any line-based server pays). Target: p99 <= 5 ms, no
frame lost or reordered.
"""
from __future__ import annotations

import asyncio
import gc
import gzip
import socket
import threading
import time
from pathlib import Path

import numpy as np

import common as C
from vrdemo.options import fewer_collections

NAME = "live"
TARGET_P99 = 5e-3
CLIENTS = 8
EXAMPLE = Path(__file__).resolve().parent.parent / "sim" / "examples" / "truss_p1.jsonl.gz"


def _lines(seconds: float, k: int = 0) -> list[bytes]:
    """The first ``seconds`` of example truss_p{k+1}: each client is another person."""
    lines = gzip.open(EXAMPLE.parent / f"truss_p{k % 8 + 1}.jsonl.gz", "rb").read().splitlines(keepends=True)
    return lines[:1 + int(seconds * 90)]


def _client(port: int, lines: list[bytes], sent: list, start: float, replies: list) -> None:
    """Send the header, then each frame at its time (the recording's 90 Hz) from ``start``; keep each
    send time."""
    import json
    t0 = json.loads(lines[1])["t"]
    with socket.create_connection(("127.0.0.1", port)) as s:
        s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        s.sendall(lines[0])
        for line in lines[1:]:
            due = start + json.loads(line)["t"] - t0
            wait = due - time.perf_counter()
            if wait > 0:
                time.sleep(wait)
            sent.append(time.perf_counter())
            s.sendall(line)
        s.shutdown(socket.SHUT_WR)
        buf = b""
        while True:
            data = s.recv(65536)
            if not data:
                break
            buf += data
        replies.append(buf.decode())


# The clients run in a process of their own (the server's process is the one measured), started with
# the port, the number of clients and the seconds to send; they print each client's send times as
# JSON. time.perf_counter is the system's monotonic clock on Linux, the same in both processes.
_CLIENTS = r"""
import json, sys, threading, time
sys.path.insert(0, sys.argv[4])
import bench_live as B
port, clients, seconds = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
sent = [[] for _ in range(clients)]
replies = []
start = time.perf_counter() + 0.5
threads = []
for k in range(clients):            # connected one after the other: the server's k-th session is client k
    # headsets are not in step with each other: client k sends k / clients of a frame's interval later
    t = threading.Thread(target=B._client, args=(port, B._lines(seconds, k), sent[k], start + k / (clients * 90.0),
                                                 replies))
    t.start()
    threads.append(t)
    time.sleep(0.05)
for t in threads:
    t.join()
print(json.dumps({"sent": sent, "replies": replies}))
"""


def _send_from_another_process(port: int, clients: int, seconds: float) -> tuple[list, list]:
    import json
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-c", _CLIENTS, str(port), str(clients), str(seconds),
                          str(Path(__file__).resolve().parent)], capture_output=True, text=True, timeout=600)
    if out.returncode != 0:
        raise RuntimeError(out.stderr[-2000:])
    got = json.loads(out.stdout.strip().splitlines()[-1])
    return got["sent"], got["replies"]


def _timed_session(model, out: list):
    """Sessions that note, for each frame whose labels came out, when and how many frames were in."""
    from vrdemo.live.session import LiveSession

    class Timed(LiveSession):
        closing = False

        def _take(self, labels, segs):
            if labels and not self.closing:        # the last frames' labels are released by the end, not a frame
                out.append((time.perf_counter(), self._rec.pushed, len(labels)))
            if labels:                             # every frame's labels, in order, once
                lines = [x.line for x in labels]
                out.append(("lines", lines))
            super()._take(labels, segs)

        def close(self, reason=None):
            self.closing = True
            return super().close(reason)

    def make(options, publish):
        return Timed(model, options, publish)
    return make


def _live(model, clients: int, seconds: float):
    from vrdemo.live.server import LiveServer, ServerOptions
    from vrdemo.live.session import warm_up
    warm_up(model)                               # as vrdemo online --listen does before it listens
    outs = [[] for _ in range(clients)]
    made = iter(range(clients))
    factory = {}

    def make(options, publish):                  # sessions in order of connection, each its own log
        k = next(made)
        factory[options.name] = k
        return _timed_session(model, outs[k])(options, publish)

    ready = threading.Event()
    stop = threading.Event()
    where = {}

    def listening(h, p):
        where["port"] = p
        ready.set()
    server = LiveServer(model, ServerOptions(port=0, png=False), session_factory=make)
    th = threading.Thread(target=lambda: asyncio.run(server.run(stop, listening)), daemon=True)
    gc_was = gc.get_threshold()
    with fewer_collections():                    # as every vrdemo command runs (vrdemo.cli.main)
        th.start()
        ready.wait(30)
        sent, replies = _send_from_another_process(where["port"], clients, seconds)
        stop.set()
        th.join(60)
    assert gc.get_threshold() == gc_was
    delays, lost = [], 0
    for k in range(clients):
        labelled = []
        for entry in outs[k]:
            if entry[0] == "lines":
                labelled += entry[1]
                continue
            wall, pushed, m = entry
            delays += [wall - sent[k][pushed - 1]] * m
        # every frame sent labelled once, in the order sent (frame lines 2, 3, ...)
        lost += len(sent[k]) - len(labelled) if labelled == list(range(2, len(labelled) + 2)) else len(sent[k])
    ok_replies = sum(r.strip().splitlines()[-1].startswith("end ") for r in replies if r.strip())
    return np.sort(np.array(delays)), lost, ok_replies


async def _bare_server(port_box: dict, stop: asyncio.Event, got: list):
    """Each connection's lines split and decoded; when each arrived, per connection in order of connection."""
    import json

    async def handle(reader, writer):
        mine: list = []
        got.append(mine)
        await reader.readline()                  # the header
        while True:
            line = await reader.readline()
            if not line:
                break
            json.loads(line)
            mine.append(time.perf_counter())
        writer.close()
    server = await asyncio.start_server(handle, "127.0.0.1", 0)
    port_box["port"] = server.sockets[0].getsockname()[1]
    async with server:
        await stop.wait()


def _bare(clients: int, seconds: float):
    got: list = []
    box: dict = {}
    loop = asyncio.new_event_loop()
    stop = asyncio.Event()
    th = threading.Thread(target=lambda: loop.run_until_complete(_bare_server(box, stop, got)), daemon=True)
    th.start()
    while "port" not in box:
        time.sleep(0.01)
    sent, _ = _send_from_another_process(box["port"], clients, seconds)
    loop.call_soon_threadsafe(stop.set)
    th.join(10)
    return np.sort(np.concatenate([np.array(g) - np.array(s) for g, s in zip(got, sent)]))


def run(quick: bool, seed: int = 0):
    model, how = C.get_model()
    seconds = 6.0 if quick else 20.0
    delays, lost, ended = _live(model, CLIENTS, seconds)
    base = _bare(CLIENTS, seconds)
    p50, p99, mx = (float(np.percentile(delays, 50)), float(np.percentile(delays, 99)), float(delays[-1]))
    b50, b99 = float(np.percentile(base, 50)), float(np.percentile(base, 99))
    rows = [[f"live server, {CLIENTS} clients at 90 Hz: labels out - releasing frame sent",
             C.ms(p50), C.ms(p99), C.ms(mx), f"{len(delays):,}"],
            [f"bare asyncio line server + json.loads, {CLIENTS} clients (baseline)",
             C.ms(b50), C.ms(b99), C.ms(float(base[-1])), f"{len(base):,}"]]
    notes = [f"model: {how}; each client sends the first {seconds:g} s of truss_p1..p8 (one each, {len(delays):,} "
             f"frames labelled before the ends) at its own rate; the server with Python's cycle collector less "
             f"often, as every vrdemo command runs it; {ended} of {CLIENTS} sessions ended with their end reply; frames lost or "
             f"unlabelled: {lost}",
             f"ratio p99 live / bare = {p99 / b99:.1f}x; p50 {p50 / b50:.1f}x",
             f"target: p99 <= {TARGET_P99 * 1e3:.0f} ms and no frame lost -> "
             f"{'PASS' if p99 <= TARGET_P99 and lost == 0 else 'FAIL'}"]
    C.table(f"live: {CLIENTS} TCP clients at 90 Hz{' (quick)' if quick else ''}",
            ["what", "p50", "p99", "max", "frames"], rows, notes)
    C.target(NAME, f"frame to labels final less the look-ahead, p99, {CLIENTS} clients", C.ms(p99), "<= 5 ms",
             p99 <= TARGET_P99 and lost == 0, f"p50 {C.ms(p50)}; bare line server p99 {C.ms(b99)}; lost {lost}")


def run_robot(quick: bool, seed: int = 0):
    """The robot following a live demonstration: from a step's end as recognised to the robot's start.

    truss_p3 is played into a live session at ``speed`` times its rate with
    the robot following (``vrdemo online --execute``); the report's delays
    are the target's measure. No baseline runs beside it: the delay is the
    waiting itself, for the steps that decide where the parts go.
    """
    from vrdemo.live.app import LiveOptions, play
    model, how = C.get_model()
    speed = 6.0 if quick else 2.0
    path = EXAMPLE.parent / "truss_p3.jsonl.gz"
    t0 = time.perf_counter()
    run = play(model, path, "truss_p3", LiveOptions(speed=speed, execute=True, png=False), lambda line: None)
    wall = time.perf_counter() - t0
    rep = run.robot
    rows = rep.rows
    delays = sorted(rep.delays)
    live = [r for r in rows if r.started_wall is not None and not r.at_finish]
    med = delays[len(delays) // 2] if delays else float("nan")
    table_rows = [["end of the demonstrated step -> robot starts it (median, max)",
                   f"{med:.3f} s", f"{delays[-1]:.3f} s" if delays else "", f"{len(delays)}"]]
    C.table(f"live robot: truss_p3 at {speed:g}x, the UR5 following{' (quick)' if quick else ''}",
            ["what", "median", "max", "steps"], table_rows,
            [f"model: {how}; {len(live)} of {len(rows)} steps started while the person demonstrated; "
             f"the robot's end state {'matches' if rep.ok else 'does NOT match'} the demonstration; "
             f"{wall:.1f} s in all",
             "the person builds the truss in the air and sets it down at the end: the robot can only "
             "decide where parts go once that put-down is final, so it waits for it"])
    C.target("live", "robot delay, end of step to start (median)", f"{med * 1e3:,.0f} ms", "<= 50 ms",
             med <= 0.05 and rep.ok, f"{len(live)} of {len(rows)} steps while demonstrating; "
                                      f"{'built' if rep.ok else 'NOT built'}")
