"""The recording reader's messages: one line naming the file and the line, in the format's words.

Never the decoder's words (``(char 0)``, ``Expecting value``, msgspec's `` `$.t` ``), Python's (a repr,
an exception name, an identifier such as ``allow_truncated``) or zlib's (``Error -3``): what is wrong,
where, and, for a cut-off file, the command line's ``--allow-truncated``.
"""
import gzip
import json
import re

import pytest

from recording_cases import HEADER, frames, write
from vrdemo.cli import main
from vrdemo.reasoner.recording import RecordingError, open_recording, read_recording

#: What in a message is the code's: identifiers with underscores (not the ids of the test's header),
#: reprs, exception names, errno, the JSON decoder's positions and words, msgspec's paths, zlib's codes.
_CODE = re.compile(r"\b[a-z][a-z0-9]*(?:_[a-z0-9]+)+\b|\{'|\['|<class|\b[A-Z]\w*(?:Error|Exception)\b|Errno"
                   r"|Traceback|\(char \d+\)|Expecting|Unterminated|`|\$\.|Error -\d|\bNone\b|\bTrue\b|\bFalse\b")
_USERS = ("rod_1", "node_1")


def code_words(msg: str) -> list:
    text = re.sub(r"\S*/\S*", " ", msg)                 # paths are the user's
    for w in _USERS:
        text = text.replace(w, " ")
    return _CODE.findall(text)


def refused(path, **kw) -> str:
    """The message of reading ``path`` (all of it), checked to be one line, naming the file, in the user's words."""
    with pytest.raises(RecordingError) as ei:
        read_recording(path, **kw)
    msg = str(ei.value)
    assert "\n" not in msg and msg.startswith(f"{path}: "), msg
    assert code_words(msg) == [], msg
    return msg


def lines_of(n=4):
    return [json.dumps(f) for f in frames(n)]


# ---------------------------------------------------------------- the header

def test_a_header_that_is_not_json_says_so_and_what_a_header_is(tmp_path):
    p = tmp_path / "rec.jsonl"
    p.write_text("hello\n" + "\n".join(lines_of(2)) + "\n")
    assert refused(p) == f"{p}: line 1: not JSON (the header must be a JSON object, see docs/recording-format.md)"
    p.write_text("\n\n{oops\n")                          # after blank lines: the header's own line
    assert refused(p) == f"{p}: line 3: not JSON (the header must be a JSON object, see docs/recording-format.md)"


def test_a_header_that_is_not_text_or_too_deep_is_named_by_line(tmp_path):
    p = tmp_path / "rec.jsonl"
    p.write_bytes(b"\x80\x81garbage\n")
    msg = refused(p)
    assert msg.startswith(f"{p}: line 1: not UTF-8 text") and "docs/recording-format.md" in msg
    p.write_text("[" * 100_000 + "\n")
    msg = refused(p)
    assert msg.startswith(f"{p}: line 1: nested too deeply") and "the header must be a JSON object" in msg


def test_an_empty_recording_says_what_a_recording_starts_with(tmp_path):
    p = tmp_path / "rec.jsonl"
    p.write_text("")
    msg = refused(p)
    assert "empty file: no header line" in msg and "a header first" in msg and "docs/recording-format.md" in msg


@pytest.mark.parametrize("change, said", [
    ({"format": {"a": 1}}, 'format: expected "vr-demonstration", got {"a": 1}'),
    ({"format": 5}, 'format: expected "vr-demonstration", got 5'),
    ({"version": True}, "version: unsupported version true (this vrdemo reads version 1)"),
    ({"version": None}, "version: unsupported version null (this vrdemo reads version 1)"),
    ({"version": [1]}, "version: unsupported version [1] (this vrdemo reads version 1)"),
    ({"axes": None}, 'axes: expected "z-up" or "unity", got null'),
    ({"hands": ["left", ["x"]]}, 'hands[1]: expected "left" or "right", got ["x"]'),
])
def test_header_values_are_shown_as_json_not_python(tmp_path, change, said):
    p = write(tmp_path, [], header=dict(HEADER, **change))
    assert refused(p) == f"{p}: line 1: {said}"


# ---------------------------------------------------------------- frames

def test_a_frame_that_is_not_json_names_its_line_and_column(tmp_path):
    lines = lines_of(4)
    lines[1] = '{"t": 0.02, "ha'                       # line 3 of the file
    p = write(tmp_path, lines)
    assert refused(p) == (f"{p}: line 3: not valid JSON at column 13; each frame is one JSON object on one line "
                          "(docs/recording-format.md)")
    _, c, r = read_recording(p, skip_bad_frames=True)
    assert len(c) == 3 and [s.line for s in r.skipped] == [3]
    assert r.skipped[0].reason.startswith("not valid JSON at column 13;") and code_words(r.skipped[0].reason) == []


def test_a_cut_off_last_line_names_the_command_lines_option(tmp_path):
    lines = lines_of(4)
    lines[-1] = '{"t": 99, "ha'
    p = write(tmp_path, lines, end="")
    assert refused(p) == (f"{p}: line 5: truncated last line (not valid JSON at column 11); "
                          "--allow-truncated reads the frames before it")
    _, c, r = read_recording(p, allow_truncated=True)
    assert len(c) == 3 and r.truncated


def test_a_cut_off_gzip_stream_names_the_command_lines_option(tmp_path):
    p = write(tmp_path, frames(50), name="rec.jsonl.gz", gz=True)
    data = p.read_bytes()
    p.write_bytes(data[: len(data) - 30])
    msg = refused(p)
    assert re.match(rf"{re.escape(str(p))}: line \d+: corrupt gzip: compressed stream ends early \(truncated file\); "
                    r"--allow-truncated reads the frames before it$", msg), msg


def test_corrupt_gzip_says_the_data_is_damaged_without_zlibs_error_number(tmp_path):
    p = write(tmp_path, frames(50), name="rec.jsonl.gz", gz=True)
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0xFF
    data[len(data) // 2 + 1] ^= 0xFF
    p.write_bytes(bytes(data))
    assert re.match(rf"{re.escape(str(p))}: line \d+: corrupt gzip: the compressed data is damaged \(\w[\w ]*\)$",
                    refused(p))


def test_a_frame_nested_too_deeply_says_so(tmp_path):
    lines = lines_of(3)
    lines[1] = lines[1][:-1] + ', "x": ' + "[" * 100_000 + "]" * 100_000 + "}"
    p = write(tmp_path, lines)
    assert refused(p).startswith(f"{p}: line 3: not valid JSON: nested too deeply to read; ")


def test_a_frame_the_fast_decoder_refuses_is_said_in_the_formats_words(tmp_path):
    # a lone surrogate escape: json.loads takes it, msgspec does not ("Input data was truncated")
    lines = lines_of(3)
    lines[1] = lines[1][:-1] + ', "truth": {"left": "\\ud800"}}'
    p = write(tmp_path, lines)
    msg = refused(p)
    assert msg.startswith(f"{p}: line 3: ") and "docs/recording-format.md" in msg and "truncated" not in msg


@pytest.mark.parametrize("change, said", [
    ({"hands": {"left": {"pos": [0, 0, 0], "quat": [0, 0, 0, 1], "grip": 2},
                "right": {"pos": [0, 0, 0], "quat": [0, 0, 0, 1], "grip": 0}}},
     "hands.left.grip: expected 0 or 1, got 2"),
    ({"held": {"left": "ghost"}}, 'held.left: unknown object "ghost" (not in the header)'),
    ({"contacts": [["rod_1", "rod_1"]]}, 'contacts[0]: "rod_1" paired with itself'),
    ({"connectable": [["rod_1.a", "rod_1"]]},
     'connectable[0][1]: malformed connector "rod_1" (expected "object.connector")'),
    ({"connectable": [["rod_1.a", "rod_1.z"]]}, 'connectable[0][1]: unknown connector "rod_1.z"'),
    ({"truth": {"middle": "Take"}}, 'truth.middle: unknown key (expected a hand of the header or "both")'),
])
def test_frame_values_are_shown_as_json_not_python(tmp_path, change, said):
    fr = frames(3)
    fr[1].update(change)
    p = write(tmp_path, fr)
    assert refused(p) == f"{p}: line 3: {said}"


# ---------------------------------------------------------------- on the command line

def test_the_command_line_says_allow_truncated_and_it_reads_the_frames_before(tmp_path, capsys):
    lines = lines_of(4)
    lines[-1] = '{"t": 99, "ha'
    p = write(tmp_path, lines, end="")
    code = main(["reason", str(p)])
    _, err = capsys.readouterr()
    assert code == 2 and err == (f"vrdemo: error: {p}: line 5: truncated last line (not valid JSON at column 11); "
                                 "--allow-truncated reads the frames before it\n")
    assert main(["reason", str(p), "--allow-truncated"]) == 0


def test_open_recording_refuses_a_bad_header_before_any_frame(tmp_path):
    p = tmp_path / "rec.jsonl.gz"
    p.write_bytes(gzip.compress(b'{"format": oops\n'))
    with pytest.raises(RecordingError, match=r"rec\.jsonl\.gz: line 1: not JSON \(the header must be"):
        open_recording(p)
