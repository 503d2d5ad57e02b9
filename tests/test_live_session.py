"""A live session says, as it goes, what the batch pipeline says of the whole recording; it keeps what it was given.

Every shipped example and the tests' own recording are fed line by line:
the label events, the segments and the plan steps published live are the
batch pipeline's labels, segments and plan (frame by frame, step by step),
with and without ``min_frames``; the online recogniser's attributes and
which stage refined each label are the batch's; a frame's labels come out
within the stated look-ahead. Faults keep what came before them.
"""
import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from vrdemo.live.session import LiveSession, SessionOptions, step_key
from vrdemo.reasoner.online import OnlineRecogniser
from vrdemo.reasoner.pipeline import reason
from vrdemo.reasoner.recording import RecordingError, open_recording
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.taskgraph import plan_to_dict, task_graph_from_results
from vrdemo.reasoner.tree import load_model

ROOT = Path(__file__).parent.parent
EXAMPLES = sorted((ROOT / "sim" / "examples").glob("*.jsonl.gz"))
TINY = ROOT / "tests" / "data" / "recordings" / "tiny.jsonl"
RECORDINGS = EXAMPLES + [TINY]
MODEL = load_model(None, load_rules())


def lines_of(path) -> list[bytes]:
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rb") as f:
        return f.read().splitlines(keepends=True)


def labels_from_events(events, frames: int) -> dict:
    """Each channel's label per frame, rebuilt from the label events (a run from each change on)."""
    out = {}
    for ch in ("left", "right", "both"):
        col = [None] * frames
        changes = [e for e in events if e["event"] == "label" and e["channel"] == ch]
        for a, b in zip(changes, changes[1:] + [None]):
            col[a["frame"]:b["frame"] if b else frames] = [a["activity"]] * ((b["frame"] if b else frames) - a["frame"])
        out[ch] = col
    return out


def live(path, min_frames=1, out_dir=None, batch=1):
    events = []
    session = LiveSession(MODEL, SessionOptions("live-1", out_dir, min_frames), publish=events.append)
    lines = lines_of(path)
    for k in range(0, len(lines), batch):
        session.feed_lines(lines[k:k + batch])
    return session.close(), events


@pytest.mark.parametrize("min_frames", [1, 6])
@pytest.mark.parametrize("path", RECORDINGS, ids=lambda p: p.name.split(".")[0])
def test_online_recogniser_gives_the_batch_labels_attributes_and_provenance(path, min_frames):
    res = reason(path, MODEL, min_frames=min_frames)
    rec = open_recording(path)
    online = OnlineRecogniser(rec.header, MODEL, min_frames)
    labels, segs = [], []
    for c in rec.chunks():
        lab, s = online.push_chunk(c)
        labels += lab
        segs += s
    lab, s = online.flush()
    labels += lab
    segs += s
    assert [x.line for x in labels] == res.line.tolist()
    for h, hand in enumerate(rec.header.hands):
        assert [x.hands[h] for x in labels] == res.labels(hand)
        assert [x.refined[h] for x in labels] == res.refined(hand)
        assert np.array_equal([x.in_hand[h] for x in labels], res.in_hand[:, h])
        assert np.array_equal([x.acted_on[h] for x in labels], res.acted_on[:, h])
    assert [x.both for x in labels] == res.labels("both")
    assert [x.refined[-1] for x in labels] == res.refined("both")
    key = lambda g: (g.channel, g.start)
    assert sorted(segs, key=key) == sorted(res.segments, key=key)
    assert online.snaps == res.snaps


@pytest.mark.parametrize("path", RECORDINGS, ids=lambda p: p.name.split(".")[0])
def test_a_live_session_says_the_batch_labels_segments_and_plan(path):
    """Frame by frame and step by step; every step said live is a step of the final plan, goal and all."""
    res = reason(path, MODEL)
    summary, events = live(path)
    assert summary.frames == res.frames and summary.reason is None and summary.revised == []
    rebuilt = labels_from_events(events, res.frames)
    for ch in ("left", "right", "both"):
        assert rebuilt[ch] == res.labels(ch), ch
    assert summary.segments == res.segments
    said = [e for e in events if e["event"] == "segment"]
    assert len(said) == len(res.segments)
    final = plan_to_dict(task_graph_from_results([res], MODEL.rules))
    goals = {step_key(s): s["goal"] for s in final["steps"]}
    steps = [e for e in events if e["event"] == "step"]
    assert len(steps) == len(final["steps"]) == len(summary.steps)
    assert all(goals[step_key(s)] == s["goal"] for s in summary.steps)
    ids = [s["id"] for s in steps]
    for e in steps:                      # a step's dependencies were said before it
        assert all(ids.index(d) < ids.index(e["id"]) for d in e["needs"])
    assert [e["event"] for e in events][0] == "session" and events[-1]["event"] == "end"


@pytest.mark.parametrize("path", EXAMPLES[:3], ids=lambda p: p.name.split(".")[0])
def test_smoothed_segments_and_plan_live_are_the_batch_ones(path):
    res = reason(path, MODEL, min_frames=6)
    summary, _ = live(path, min_frames=6, batch=7)        # lines arriving several at a time
    assert summary.segments == res.segments and summary.revised == []
    final = plan_to_dict(task_graph_from_results([res], MODEL.rules))
    assert sorted(map(step_key, summary.steps)) == sorted(map(step_key, final["steps"]))


def test_labels_come_out_within_the_stated_lookahead():
    from vrdemo.reasoner.attributes import frame_inputs
    path = EXAMPLES[0]
    rec = open_recording(path)
    online = OnlineRecogniser(rec.header, MODEL)
    late, t = [], []
    for c in rec.chunks():
        for f in frame_inputs(c):
            labels, _ = online.push(f)
            late += [f.t - x.t for x in labels]
            t.append(f.t)
    # the look-ahead is said at the nominal rate; the recording's frames come a little irregularly,
    # and the onset stage's frames are frames: at most its longest interval each
    nominal = 1 / rec.header.rate_hz
    longest = float(np.diff(t).max())
    extra = (online.stages.onsets.max_back + 1) * (longest - nominal)
    assert max(late) <= online.lookahead_s + extra + 1e-9
    assert max(late) >= online.lookahead_s - 2 * nominal          # the bound is tight


def test_the_received_recording_is_kept_byte_for_byte_and_the_files_are_reasons(tmp_path):
    path = EXAMPLES[0]
    summary, events = live(path, out_dir=tmp_path / "s", batch=5)
    names = sorted(p.name for p in summary.files)
    assert names == sorted(["live-1.jsonl", "live-1.frames.csv", "live-1.segments.json", "live-1.facts.nt",
                            "live-1.taskgraph.json", "live-1.timeline.png"])
    assert (tmp_path / "s" / "live-1.jsonl").read_bytes() == gzip.open(path).read()
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == names          # nothing else left
    res = reason(path, MODEL, frames_csv=tmp_path / "batch.csv")
    assert (tmp_path / "s" / "live-1.frames.csv").read_bytes() == (tmp_path / "batch.csv").read_bytes()
    assert summary.plan == json.loads((tmp_path / "s" / "live-1.taskgraph.json").read_text())
    assert events[-1]["files"] == [p.name for p in summary.files]


def test_a_bad_line_ends_the_session_with_what_came_before_it(tmp_path):
    lines = lines_of(EXAMPLES[0])
    events = []
    session = LiveSession(MODEL, SessionOptions("bad", tmp_path, 1), publish=events.append)
    session.feed_lines(lines[:300])
    with pytest.raises(RecordingError, match=r"^bad: line 302: t: not strictly increasing"):
        session.feed_lines([lines[300], lines[299]])        # time goes back on line 302
    summary = session.close("line 302 was bad")
    # the lines read with the bad one are checked together: the frames kept are those before them,
    # and the recording kept is those frames' lines, so the files say what the session said
    assert summary.reason == "line 302 was bad" and summary.frames == 299
    kept = (tmp_path / "bad.jsonl").read_bytes()
    assert kept == b"".join(lines[:300])
    assert reason(tmp_path / "bad.jsonl", MODEL).frames == 299
    assert events[-1] == {**events[-1], "event": "end", "reason": "line 302 was bad", "frames": 299}
    with pytest.raises(Exception, match="ended"):
        session.feed(lines[302])
    assert session.close() is summary                              # closing twice: the same


def test_a_cut_off_last_line_is_said_and_left_out(tmp_path):
    lines = lines_of(EXAMPLES[0])
    session = LiveSession(MODEL, SessionOptions("cut", tmp_path, 1))
    session.feed_lines(lines[:200])
    session.feed(lines[200][:40])                                  # the connection dropped mid-frame
    summary = session.close()
    assert "line 201: the last line is not JSON (cut off?)" in summary.reason
    assert summary.frames == 199
    assert (tmp_path / "cut.jsonl").read_bytes() == b"".join(lines[:200])


def test_a_bad_header_is_refused_in_one_line_and_leaves_nothing(tmp_path):
    session = LiveSession(MODEL, SessionOptions("hdr", tmp_path / "hdr", 1))
    with pytest.raises(RecordingError, match=r"^hdr: line 1: format: missing field"):
        session.feed(b'{"version": 1}\n')
    summary = session.close("bad header")
    assert summary.files == [] and summary.frames == 0
    assert not (tmp_path / "hdr").exists()                          # no folder for a session that never began
