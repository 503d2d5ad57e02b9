"""The recording reader on cut-off, corrupt and gzip files, and skipping bad frames."""
import gzip
import json

import pytest

from recording_cases import HEADER, err, frame, frames, write
from vrdemo.reasoner.recording import RecordingError, read_recording

# ---------------------------------------------------------------- truncation / skipping

def test_truncated_last_line(tmp_path):
    lines = [json.dumps(f) for f in frames(4)]
    lines[-1] = lines[-1][:25]
    err(tmp_path, lines, 5, None)
    p = write(tmp_path, lines, end="")
    _, c, r = read_recording(p, allow_truncated=True)
    assert len(c) == 3 and r.truncated and r.frames == 3 and r.complete


def test_bad_json_not_last_is_error_or_skipped(tmp_path):
    lines = [json.dumps(f) for f in frames(4)]
    lines[1] = lines[1][:25]
    e = err(tmp_path, lines, 3, None, allow_truncated=True)
    assert "not valid JSON" in str(e)
    _, c, r = read_recording(write(tmp_path, lines), skip_bad_frames=True)
    assert len(c) == 3 and r.frames == 3 and [s.line for s in r.skipped] == [3]
    assert "JSON" in r.skipped[0].reason


def test_skip_bad_frames_counts(tmp_path):
    fr = frames(8)
    fr[1]["hands"]["left"]["pos"] = [float("nan"), 0, 0]
    fr[3]["t"] = 0.0                                  # goes back
    fr[5]["hands"]["right"]["grip"] = 2
    p = write(tmp_path, fr)
    for cf in (1, 3, 4096):
        _, c, r = read_recording(p, skip_bad_frames=True, chunk_frames=cf)
        assert r.frames == 5 == len(c)
        assert [s.line for s in r.skipped] == [3, 5, 7]
        assert "hands.left.pos" in r.skipped[0].reason and "NaN" in r.skipped[0].reason
        assert r.skipped[1].reason.startswith("t:")
        assert "grip" in r.skipped[2].reason
        assert c.line.tolist() == [2, 4, 6, 8, 9]


def test_gzip_truncated_stream(tmp_path):
    p = write(tmp_path, frames(50), gz=True)
    data = p.read_bytes()
    p.write_bytes(data[: len(data) - 30])
    with pytest.raises(RecordingError, match="gzip"):
        read_recording(p)
    _, c, r = read_recording(p, allow_truncated=True)
    assert r.truncated and 0 < len(c) < 50


def test_corrupt_gzip(tmp_path):
    p = write(tmp_path, frames(50), gz=True)
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0xFF
    data[len(data) // 2 + 1] ^= 0xFF
    p.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match="gzip"):
        read_recording(p)


def test_not_gzip_at_all(tmp_path):
    p = tmp_path / "x.jsonl.gz"
    p.write_bytes(b"\x1f\x8b\x08\x00garbage")
    with pytest.raises(RecordingError, match=r"x\.jsonl\.gz: line 1: corrupt gzip"):
        read_recording(p)


def test_gzip_cut_inside_the_header(tmp_path):
    # after two blank lines: the message names the header's line, and the cut
    p = tmp_path / "cut.jsonl.gz"
    z = gzip.compress(b"\n\n" + json.dumps(HEADER).encode() + b"\n" + json.dumps(frame(0.0)).encode() + b"\n")
    p.write_bytes(z[:len(z) // 3])
    with pytest.raises(RecordingError, match=r"cut\.jsonl\.gz: line 3: corrupt gzip: .*ends before the end "
                                             r"of the header line"):
        read_recording(p)
    # a whole header that is not JSON is still said to be so
    p.write_bytes(gzip.compress(b'{"format": oops\n'))
    with pytest.raises(RecordingError, match="line 1: not JSON \\(the header must be a JSON object"):
        read_recording(p)

