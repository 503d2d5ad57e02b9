"""Lines read as they arrive (a live session) give the frames, and the errors, a file's reading gives."""
import gzip
from pathlib import Path

import numpy as np
import pytest

from vrdemo.reasoner.attributes import frame_inputs
from vrdemo.reasoner.recording import LineReader, RecordingError, open_recording, parse_header

ROOT = Path(__file__).parent.parent
RECORDINGS = sorted((ROOT / "sim" / "examples").glob("*.jsonl.gz")) + [ROOT / "tests" / "data" / "recordings" / "tiny.jsonl"]


def lines_of(path) -> list[bytes]:
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rb") as f:
        return f.read().splitlines(keepends=True)


def same_frames(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert (x.line, x.t, x.grip, x.held, x.contacts, x.connectable, x.events) == \
               (y.line, y.t, y.grip, y.held, y.contacts, y.connectable, y.events)
        for k in ("hand_pos", "hand_quat", "obj_pos", "obj_quat"):       # bit for bit
            assert np.array_equal(getattr(x, k), getattr(y, k)) and getattr(x, k).dtype == np.float64, k


@pytest.mark.parametrize("path", RECORDINGS, ids=lambda p: p.name.split(".")[0])
def test_a_line_at_a_time_gives_the_files_frames_bit_for_bit(path):
    import json
    lines = lines_of(path)
    reader = LineReader(parse_header(json.loads(lines[0])), path=path.name)
    live = [f for raw in lines[1:] for f in reader.push_frames([raw])]
    live += [f for c in reader.end() for f in frame_inputs(c)]
    filed = [f for c in open_recording(path).chunks() for f in frame_inputs(c)]
    same_frames(live, filed)
    assert reader.report.frames == len(filed)


def test_lines_in_bunches_and_one_by_one_agree():
    import json
    path = RECORDINGS[0]
    lines = lines_of(path)
    header = parse_header(json.loads(lines[0]))
    one, some = LineReader(header), LineReader(header)
    a = [f for raw in lines[1:] for f in one.push_frames([raw])]
    b = [f for k in range(1, len(lines), 5) for f in some.push_frames(lines[k:k + 5])]
    same_frames(a, b)


BAD = [
    (b'{"t": 0.05, "hands": {"left": {"pos": [0, 0, NaN], "quat": [0, 0, 0, 1], "grip": 0}}}', "NaN"),
    (b'{"t": 0.0, "hands": {"left": {"pos": [0, 0, 1], "quat": [0, 0, 0, 1], "grip": 0}, '
     b'"right": {"pos": [0, 0, 1], "quat": [0, 0, 0, 1], "grip": 0}}}', "not strictly increasing"),
    (b'{"t": 9.0, "hands": {"left": {"pos": [0, 0, 1], "quat": [0, 0, 0, 0], "grip": 0}, '
     b'"right": {"pos": [0, 0, 1], "quat": [0, 0, 0, 1], "grip": 0}}}', "quat"),
    (b'{"t": 9.0, "hands": {"left": {"pos": [0, 0, 1], "quat": [0, 0, 0, 1], "grip": 3}, '
     b'"right": {"pos": [0, 0, 1], "quat": [0, 0, 0, 1], "grip": 0}}}', "grip"),
    (b'{"t": 9.0, "hands": {"left": {"pos": [0, 0, 1], "quat": [0, 0, 0, 1], "grip": 0}}}', "right"),
]


@pytest.mark.parametrize("bad, word", BAD, ids=["nan", "time", "zero-quat", "grip", "hand-missing"])
def test_a_bad_line_is_said_as_a_file_says_it(tmp_path, bad, word):
    """The line-at-a-time path declines what it cannot vouch for; the careful path says it, as for a file."""
    import json
    lines = lines_of(RECORDINGS[-1])
    reader = LineReader(parse_header(json.loads(lines[0])), path="rec")
    for raw in lines[1:]:
        list(reader.push_frames([raw]))
    n = len(lines) + 1
    with pytest.raises(RecordingError) as live:
        list(reader.push_frames([bad]))
        list(reader.end())
    f = tmp_path / "rec"
    f.write_bytes(b"".join(lines) + bad + b"\n")
    with pytest.raises(RecordingError) as filed:
        for _ in open_recording(f).chunks():
            pass
    assert str(live.value).replace("rec:", "") == str(filed.value).replace(str(f) + ":", "")
    assert f"line {n}" in str(live.value) and word in str(live.value)


def test_a_first_frame_that_leaves_an_object_out_is_refused_as_in_a_file():
    import json
    lines = lines_of(RECORDINGS[0])
    header = json.loads(lines[0])
    first = json.loads(lines[1])
    first["objects"].pop(next(iter(first["objects"])))
    reader = LineReader(parse_header(header), path="rec")
    with pytest.raises(RecordingError, match="the first frame must give every object"):
        list(reader.push_frames([json.dumps(first).encode()]))
