"""The scanning frame path (reasoner/recording/scan.py) against the msgspec paths it stands in for.

The scanner must be invisible: its numbers are the correctly rounded floats
msgspec (and Python's ``float``) give, its chunks are the msgspec paths',
and every line it does not read goes to those paths, so that their result or
their error (same message) is what the reader gives.

The msgspec-only path is :func:`~vrdemo.reasoner.recording.iter_chunks`
over a file's lines (the scanner reads only buffers of bytes, as
:func:`~vrdemo.reasoner.recording.read_recording` gives it); so each case is
read both ways and compared.
"""
import copy
import glob
import json
import math
import pathlib
import struct

import msgspec
import numpy as np
import pytest

from recording_cases import HEADER, chunks_equal, frame, mixed_frames, write
from vrdemo.reasoner.recording import RecordingError, concat_chunks, iter_chunks, parse_header, read_recording
from vrdemo.reasoner.recording.fast import FrameDecoder
from vrdemo.reasoner.recording.files import file_lines
from vrdemo.reasoner.recording.scan import parse_number
from vrdemo.reasoner.records import ReadReport

ROOT = pathlib.Path(__file__).parent.parent
SHIPPED = sorted(glob.glob(str(ROOT / "sim" / "examples" / "*.jsonl.gz"))) + sorted(
    glob.glob(str(ROOT / "tests" / "data" / "recordings" / "*.jsonl*")))

_as_float = msgspec.json.Decoder(float).decode


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def _parse(text: str):
    buf = np.frombuffer(text.encode(), np.uint8)
    return parse_number(buf, 0, len(buf))


def _is_integer(text: str) -> bool:
    return not any(c in text for c in ".eE")


def _expected(text: str) -> float:
    """What msgspec gives a float field: an integer is its value (so ``-0`` is 0.0), anything else
    Python's correctly rounded ``float``."""
    return float(int(text)) if _is_integer(text) else float(text)


# ---------------------------------------------------------------- numbers, bit for bit

HARD = [
    "0", "-0", "0.0", "-0.0", "0e0", "-0e-5", "0.000", "1", "-1", "9", "10", "1.5", "-1.5", "0.1", "0.2", "0.3",
    "1e0", "1E0", "1e+0", "1e-0", "1E+2", "1e-2", "2.5e-3", "123.456e-7", "-123.456E+7",
    "1e22", "1e23", "1e-22", "1e-23", "9007199254740992", "9007199254740993", "9007199254740993.0",
    "9007199254740993e0", "4503599627370496.5", "4503599627370497.5", "123456789012345678",
    "1234567890123456789", "18446744073709551615", "12345678901234567890", "-9223372036854775809",
    "0.1234567890123456789", "0.12345678901234567890", "1.00000000000000000000000", "7.2057594037927933e16",
    "2.2250738585072014e-308", "2.2250738585072011e-308", "2.2250738585072012e-308", "4.9e-324",
    "5e-324", "2.4703282292062327e-324", "1e-310", "1.7976931348623157e308", "1.7976931348623158e308",
    "8.98846567431158e307", "1e308", "1e-307", "1e-320", "1e-340", "1e-400", "1e400", "-1e400", "1e99999",
    "1e-99999", "0.00000", "0.26578", "-0.32245", "0.90419", "11.08848", "3599.98889", "0.000001",
    "100000000000000000000000", "1.4142135623730951", "3.141592653589793", "2.718281828459045",
    "0.30000000000000004", "1.7976931348623157e-308", "6.02214076e23", "6.62607015e-34",
    "1.0000000000000002", "0.9999999999999999", "4.35e-5", "89255.0e-22", "8.589973e9",
]


def _check(texts):
    """Each text read by the kernel is msgspec's float and Python's, bit for bit; returns how many
    the kernel left to msgspec (status 2)."""
    left = 0
    for text in texts:
        status, value, end = _parse(text)
        assert status in (0, 2), text
        if status == 2:
            left += 1
            continue
        assert end == len(text), text
        assert _bits(value) == _bits(_expected(text)), (text, value, _expected(text))
        assert _bits(value) == _bits(_as_float(text.encode())), (text, value)
    return left


#: Of HARD, the numbers the kernel leaves to msgspec (a line holding one goes to the msgspec paths).
LEFT_TO_MSGSPEC = {
    # subnormal, or below the normal range before rounding
    "4.9e-324", "5e-324", "2.4703282292062327e-324", "1e-310", "1e-320", "1e-340", "1e-400", "1e-99999",
    "1.7976931348623157e-308", "2.2250738585072011e-308", "2.2250738585072012e-308",
    # too large for a double
    "1e400", "-1e400", "1e99999",
    # an integer of more than 19 digits
    "12345678901234567890", "18446744073709551615", "100000000000000000000000",
    # on or too near a tie for Eisel-Lemire to tell
    "1e23", "4503599627370496.5", "4503599627370497.5"}


def test_hard_numbers_are_python_floats_bit_for_bit():
    assert _check(HARD) == len(LEFT_TO_MSGSPEC)
    assert {t for t in HARD if _parse(t)[0] == 2} == LEFT_TO_MSGSPEC
    assert _bits(_parse("-0")[1]) == _bits(0.0) and _bits(_parse("-0.0")[1]) == _bits(-0.0)


def test_a_seeded_sample_of_float_reprs_is_read_bit_for_bit():
    rng = np.random.default_rng(20261222)
    bits = rng.integers(0, 2 ** 63, size=12_000, dtype=np.int64).view(np.float64)    # every exponent
    anywhere = [repr(float(x)) for x in bits if math.isfinite(x)]
    anywhere += [repr(-float(x)) for x in bits[:2000] if math.isfinite(x)]
    poses = rng.uniform(-3, 3, 8000)
    near = [f"{x:.{p}f}" for x, p in zip(poses, rng.integers(0, 10, len(poses)))]
    near += [f"{x:.{p}e}" for x, p in zip(poses, rng.integers(0, 17, len(poses)))]
    near += [repr(float(x)) for x in poses] + [f"{x:.17g}" for x in poses]
    ints = [str(int(x)) for x in rng.integers(-2 ** 62, 2 ** 62, 2000)]
    near += ints
    # a pose-like number (a few digits, normal range) is always read, never left to msgspec
    assert _check(near) == 0
    # of numbers anywhere in the range, it leaves subnormals to msgspec, and a few where
    # Eisel-Lemire cannot tell (exact values of 17 digits, such as 341721565388560.75)
    left = _check(anywhere)
    subnormal = sum(1 for t in anywhere if 0 < abs(float(t)) < 2.2250738585072014e-308)
    assert subnormal <= left <= subnormal + len(anywhere) // 500, (left, subnormal)
    assert len(anywhere) + len(near) > 40_000


@pytest.mark.parametrize("text", ["01", "-01", "1.", ".5", "-", "+1", "1e", "1e+", "--1", "-.5", "NaN",
                                  "Infinity", "-Infinity", "0x10", "", "e5", "1.e5", "1e-"])
def test_what_is_not_a_json_number_is_refused(text):
    status, _, end = _parse(text)
    assert status == 1 or end < len(text), text          # "0x10": the number 0, then what is no number


# ---------------------------------------------------------------- the two paths, compared

def _msgspec_path(path, **kw):
    """The file read line by line by the msgspec paths: (chunk, report) or the error's message."""
    rep = ReadReport(str(path))
    lines = list(file_lines(str(path), rep, kw.get("allow_truncated", False)))
    k = next(i for i, r in enumerate(lines) if r.strip())
    header = parse_header(json.loads(lines[k]), k + 1, path=str(path), report=rep)
    try:
        chunks = list(iter_chunks(lines[k + 1:], header, rep, start_line=k + 2, path=str(path), **kw))
    except RecordingError as e:
        return str(e)
    return concat_chunks(chunks, header), rep


def _scanned_path(path, **kw):
    try:
        _, c, rep = read_recording(path, **kw)
    except RecordingError as e:
        return str(e)
    return c, rep


class _Count:
    """How many lines the msgspec paths were given (by the scanner's reader, here)."""

    def __init__(self, monkeypatch):
        self.lines = 0
        block, line = FrameDecoder.add_block, FrameDecoder.add

        def add_block(dec, b, lines, raws):
            self.lines += len(raws)
            return block(dec, b, lines, raws)

        def add(dec, b, number, raw):
            self.lines += 1
            return line(dec, b, number, raw)

        monkeypatch.setattr(FrameDecoder, "add_block", add_block)
        monkeypatch.setattr(FrameDecoder, "add", add)


def _same(path, **kw):
    """Read both ways; both must give the same chunks and report, or the same error."""
    a, b = _scanned_path(path, **kw), _msgspec_path(path, **kw)
    if isinstance(b, str):
        assert a == b
        return a
    assert not isinstance(a, str), a
    (ca, ra), (cb, rb) = a, b
    chunks_equal(ca, cb)
    assert (ra.frames, ra.truncated, ra.complete, ra.unknown_fields) == (
        rb.frames, rb.truncated, rb.complete, rb.unknown_fields)
    assert ra.skipped == rb.skipped
    return ca, ra


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: pathlib.Path(p).name)
def test_every_shipped_recording_is_scanned_to_the_msgspec_paths_arrays(path, monkeypatch):
    count = _Count(monkeypatch)
    c, rep = _scanned_path(path)
    assert count.lines == 0 and len(c) > 0          # the scanner read every frame line itself
    count.lines = 0
    c2, rep2 = _msgspec_path(path)
    assert count.lines == rep2.frames
    chunks_equal(c, c2)
    assert (rep.frames, rep.unknown_fields, rep.skipped) == (rep2.frames, rep2.unknown_fields, rep2.skipped)
    # chunk bounds (the scanner's chunk filled mid-buffer) change nothing either
    chunks_equal(_scanned_path(path, chunk_frames=333)[0], c)


# lines the kernel does not read; each is put among sound frames, alone and with others
def _odd_lines(t):
    f = frame(t)
    pose = json.dumps(f["hands"]["left"])
    yield "escaped key", json.dumps(f).replace('"hands"', '"h\\u0061nds"')
    yield "escaped object id", json.dumps(f).replace('"rod_1"', '"rod\\u005f1"')
    yield "unknown frame field", json.dumps(dict(f, debug={"a": [1, 2]}))
    yield "unknown hand field", json.dumps(f).replace(pose, pose[:-1] + ', "battery": 0.5}')
    yield "unknown pose field", json.dumps(f).replace('"quat": [0, 0, 0, 1]}}', '"quat": [0, 0, 0, 1], "v": 1}}')
    yield "fields in another order", json.dumps({k: f[k] for k in reversed(list(f))})
    yield "pose fields in another order", json.dumps(f).replace(pose, json.dumps(
        {"grip": 1, "quat": [0, 0, 0, 1], "pos": [0.1, 0.2, 0.9]}))
    yield "white space everywhere", json.dumps(f, indent=None, separators=(" , ", " : ")).replace("[", "[ \t")
    yield "nulls", json.dumps(dict(f, objects=None, held=None, contacts=None, connectable=None, events=None,
                                   truth=None))
    yield "no optional field", json.dumps({"t": f["t"], "hands": f["hands"]})
    yield "an object left out", json.dumps(dict(f, objects={"node_1": f["objects"]["node_1"]}))
    yield "empty objects", json.dumps(dict(f, objects={}))
    yield "not JSON", '{"t": 0.5, "hands": '
    yield "two frames on a line", json.dumps(f) + json.dumps(f)
    yield "a string for a number", json.dumps(f).replace('"grip": 1', '"grip": "1"')
    yield "a time that is a string", json.dumps(dict(f, t="0.5"))
    yield "a vector too short", json.dumps(f).replace("[0.1, 0.2, 0.9]", "[0.1, 0.2]", 1)
    yield "a quaternion too long", json.dumps(f).replace("[0, 0, 0, 1]", "[0, 0, 0, 1, 0]", 1)
    yield "held a list", json.dumps(dict(f, held=["rod_1"]))
    yield "held an unknown object", json.dumps(dict(f, held={"left": "nope"}))
    yield "held an unknown hand", json.dumps(dict(f, held={"middle": "rod_1"}))
    yield "a contact with three parts", json.dumps(dict(f, contacts=[["rod_1", "node_1", "rod_1"]]))
    yield "truth a name the rules lack (read as given)", json.dumps(dict(f, truth={"left": "Juggle"}))
    yield "an event of no known type (read as given)", json.dumps(dict(f, events=[{"type": "explode"}]))
    yield "an unknown object", json.dumps(dict(f, objects={"ghost": f["objects"]["rod_1"]}))
    yield "a hand left out", json.dumps(dict(f, hands={"left": f["hands"]["left"]}))
    yield "a repeated key", json.dumps(f)[:-1] + ', "t": 9}'
    yield "a number too big", json.dumps(f).replace("0.88", "1e999")
    yield "a subnormal", json.dumps(f).replace("0.88", "4.9e-324")
    yield "a number of 25 digits", json.dumps(f).replace("0.88", "0.8800000000000000000000001")
    yield "nan", json.dumps(f).replace("0.88", "NaN")
    yield "a zero quaternion", json.dumps(f).replace("[0, 0, 0, 1]", "[0, 0, 0, 0]", 1)
    yield "a grip of 2", json.dumps(f).replace('"grip": 1', '"grip": 2')
    yield "a bad string", json.dumps(dict(f, truth={"left": "Take"})).replace('"Take"', '"Ta\\qke"')
    yield "a wrong kind of frame", "[1, 2, 3]"
    yield "a line that is a number", "17"


AT = 40                                       # the odd line's place among 120 sound frames
ODD = dict(_odd_lines((AT - 0.5) / 90))           # its time falls between its neighbours'


def _recording(tmp_path, name):
    """120 sound frames (mixed_frames) with the odd line ``name`` as frame ``AT``."""
    fr = [json.dumps(f) for f in mixed_frames(120)]
    fr.insert(AT, ODD[name])
    return write(tmp_path, fr)


@pytest.mark.parametrize("name", list(ODD))
def test_a_line_the_kernel_does_not_read_gives_the_msgspec_paths_result_or_error(tmp_path, name):
    p = _recording(tmp_path, name)
    _same(p)
    _same(p, skip_bad_frames=True, allow_truncated=True)
    _same(p, chunk_frames=41)                # the odd line first in a chunk, the kernel's chunk full before it


def test_the_odd_lines_do_stop_the_kernel(tmp_path, monkeypatch):
    """The cases above are the fallback's: each line but those the kernel reads itself goes to msgspec."""
    read_by_kernel = {"fields in another order", "pose fields in another order", "white space everywhere",
                      "nulls", "no optional field", "an object left out", "empty objects",
                      "truth a name the rules lack (read as given)", "an event of no known type (read as given)",
                      "a zero quaternion", "a grip of 2"}      # numbers read, then refused by the numbers check
    count = _Count(monkeypatch)
    for name in ODD:
        count.lines = 0
        _scanned_path(_recording(tmp_path, name), skip_bad_frames=True, allow_truncated=True)
        assert (count.lines == 0) == (name in read_by_kernel), name


def test_a_last_line_cut_off_and_odd_lines_deep_in_a_long_recording(tmp_path):
    fr = [json.dumps(f) for f in mixed_frames(2600)]
    fr[700] = fr[700].replace('"hands"', '"h\\u0061nds"')
    fr[1900] = json.dumps(dict(json.loads(fr[1900]), extra=1))
    fr[2100] = fr[2100].replace("[0, 0, 0, 1]", "[0, 0, 0, 0]", 1)
    fr[2599] = fr[2599][:37]                  # cut off
    for gz in (False, True):
        p = write(tmp_path, fr, gz=gz)
        assert "line 2102: hands.left.quat" in _same(p)
        assert "truncated last line" in _same(p, skip_bad_frames=True)
        c, rep = _same(p, allow_truncated=True, skip_bad_frames=True, chunk_frames=1000)
        assert rep.truncated and len(c) == 2598 and [s.line for s in rep.skipped] == [2102]
        assert rep.unknown_fields == {"frame.extra"}


def test_unity_axes_blank_lines_and_carried_poses_are_alike(tmp_path):
    h = copy.deepcopy(HEADER)
    h["axes"] = "unity"
    fr = [json.dumps(f) for f in mixed_frames(300)]
    fr[10:10] = ["", "   ", "\t"]
    p = write(tmp_path, fr, header=h, end="")
    c, _ = _same(p, chunk_frames=64)
    assert len(c) == 300


def test_crlf_line_ends_are_alike(tmp_path):
    fr = [json.dumps(f) + "\r" for f in mixed_frames(200)]
    c, _ = _same(write(tmp_path, fr), chunk_frames=50)
    assert len(c) == 200
