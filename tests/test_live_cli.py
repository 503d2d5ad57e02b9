"""``vrdemo online`` as a user runs it: a recording played here, a server and a headset over TCP."""
import gzip
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from builders import run_cli
from vrdemo.reasoner.pipeline import reason
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.tree import load_model

ROOT = Path(__file__).parent.parent
EX = ROOT / "sim" / "examples" / "truss_p1.jsonl.gz"
MODEL = load_model(None, load_rules())


def short_recording(path, frames=400) -> Path:
    """The example's first ``frames`` frames, as a file of the test's."""
    lines = gzip.open(EX, "rb").read().splitlines(keepends=True)
    path.write_bytes(b"".join(lines[:frames + 1]))
    return path


def test_a_recording_played_here_prints_its_events_and_leaves_reasons_files(tmp_path, capsys):
    rec = short_recording(tmp_path / "short.jsonl")
    code, out, err = run_cli(capsys, "online", rec, "--speed", "0", "--out", tmp_path / "live", "--no-png")
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("short: live, 2 hands") and "labels final 0.561 s after their frame" in lines[0]
    assert lines[-1] == "short: ended: 400 frames"
    assert any(" step L0 " in x for x in lines) and any(" segment " in x for x in lines)
    folder = tmp_path / "live" / "short"
    assert sorted(p.name for p in folder.iterdir()) == [
        "short.events.jsonl", "short.facts.nt", "short.frames.csv", "short.jsonl", "short.segments.json",
        "short.taskgraph.json"]
    events = [json.loads(x) for x in (folder / "short.events.jsonl").read_text().splitlines()]
    assert events[0]["event"] == "session" and events[-1]["event"] == "end" and events[-1]["reason"] is None
    assert all(e["session"] == "short" and e["wall"] > 0 for e in events)
    res = reason(rec, MODEL)
    last = {e["channel"]: e["activity"] for e in events if e["event"] == "label"}
    assert last == {ch: res.labels(ch)[-1] for ch in ("left", "right", "both")}
    assert (folder / "short.jsonl").read_bytes() == rec.read_bytes()


def test_played_at_its_rate_it_takes_the_recordings_time(tmp_path, capsys):
    rec = short_recording(tmp_path / "r.jsonl", frames=90)          # one second of demonstration
    started = time.perf_counter()
    code, out, err = run_cli(capsys, "online", rec, "--speed", "2")
    took = time.perf_counter() - started
    assert code == 0, err
    assert 0.45 <= took <= 5.0                                      # half a second of frames at 2x, and the rest


def test_a_bad_line_is_one_error_and_the_session_keeps_what_came_before(tmp_path, capsys):
    lines = gzip.open(EX, "rb").read().splitlines(keepends=True)
    rec = tmp_path / "bad.jsonl"
    rec.write_bytes(b"".join(lines[:201]) + b'{"t": 0.5, "hands": {}}\n' + b"".join(lines[201:260]))
    code, out, err = run_cli(capsys, "online", rec, "--speed", "0", "--out", tmp_path / "live", "--no-png")
    assert code == 2
    assert err.startswith("vrdemo: error: bad: line 202: ") and err.count("\n") == 1, err
    assert "bad: ended (bad: line 202" in out
    kept = tmp_path / "live" / "bad" / "bad.jsonl"
    assert kept.read_bytes() == b"".join(lines[:201])
    assert (tmp_path / "live" / "bad" / "bad.frames.csv").read_text().count("\n") == 201   # header + 200 frames


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _vrdemo(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "vrdemo", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def test_a_server_and_two_headsets_then_sigterm_stops_it_cleanly(tmp_path):
    port = _free_port()
    server = _vrdemo("online", "--listen", f"127.0.0.1:{port}", "--out", tmp_path / "live", "--no-png")
    try:
        deadline = time.time() + 60
        while time.time() < deadline:                      # listening once it accepts
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                time.sleep(0.2)
        recs = [short_recording(tmp_path / f"h{k}.jsonl", 150 + 50 * k) for k in range(2)]
        senders = [_vrdemo("online", "--send", r, f"127.0.0.1:{port}", "--speed", "0") for r in recs]
        results = [s.communicate(timeout=120) + (s.returncode,) for s in senders]
    finally:
        server.send_signal(signal.SIGTERM)
        out, err = server.communicate(timeout=60)
    for (sout, serr, code) in results:
        assert code == 0, serr
        replies = sout.splitlines()
        assert replies[0].startswith("ok session-00") and replies[-1].startswith("end session-00")
    assert server.returncode == 0, err
    sessions = sorted(p.name for p in (tmp_path / "live").iterdir() if p.is_dir())
    assert len(sessions) == 3 or len(sessions) == 2                # the probe's connection may be one
    frames = sorted(len((tmp_path / "live" / s / f"{s}.frames.csv").read_text().splitlines()) - 1
                    for s in sessions if (tmp_path / "live" / s / f"{s}.frames.csv").exists())
    assert frames == [150, 200]
    assert f"listening on 127.0.0.1:{port}" in out


def test_a_stacking_played_live_says_at_its_end_what_no_known_activity_explains(tmp_path, capsys):
    from test_unknown import ON_BLOCK_1, blocks_recording
    rec = blocks_recording(tmp_path / "stack.jsonl", ON_BLOCK_1)
    code, out, err = run_cli(capsys, "online", rec, "--speed", "0", "--out", tmp_path / "live", "--no-png")
    assert code == 0, err
    said = [x for x in out.splitlines() if " unknown " in x]
    assert len(said) == 1 and "on_top_of(block_2, block_1)" in said[0] and said[0].endswith("(vrdemo learn stack.jsonl)")
    events = [json.loads(x) for x in (tmp_path / "live" / "stack" / "stack.events.jsonl").read_text().splitlines()]
    assert [e["effect"]["objects"] for e in events if e["event"] == "unknown"] == [["block_2", "block_1"]]
