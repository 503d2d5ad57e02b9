"""Tests for the recording reader (spec/recording-v1.md)."""
import copy
import gzip
import json
import math

import numpy as np
import pytest

from vrdemo.reasoner.recording import (RecordingError, iter_chunks, open_recording, parse_header,
                                       read_recording)
from vrdemo.reasoner.records import ReadReport

HEADER = {"format": "vr-demonstration", "version": 1, "rate_hz": 90, "hands": ["left", "right"],
          "objects": [
              {"id": "rod_1", "type": "rod", "size": [0.3, 0.02, 0.02],
               "connectors": [{"id": "a", "pos": [0, 0, 0.15], "forward": [0, 0, 1], "up": [0, 1, 0]},
                              {"id": "b", "pos": [0, 0, -0.15], "forward": [0, 0, -1], "up": [0, 1, 0]}]},
              {"id": "node_1", "type": "node", "size": [0.05, 0.05, 0.05],
               "connectors": [{"id": "c0", "pos": [0, 0, 0.025], "forward": [0, 0, -1], "up": [0, 1, 0]}]}],
          "task": "truss", "source": "tests"}
I = [0, 0, 0, 1]


def frame(t, **kw):
    f = {"t": t,
         "hands": {"left": {"pos": [0.1, 0.2, 0.9], "quat": I, "grip": 1},
                   "right": {"pos": [0.4, 0.2, 0.9], "quat": I, "grip": 0}},
         "objects": {"rod_1": {"pos": [0.1, 0.2, 0.88], "quat": I},
                     "node_1": {"pos": [0.5, 0.0, 0.8], "quat": I}}}
    f.update(kw)
    return f


def frames(n=5):
    return [frame(k / 90) for k in range(n)]


def write(tmp_path, lines, name="rec.jsonl", gz=False, header=HEADER, end="\n"):
    text = "\n".join([json.dumps(header)] + [x if isinstance(x, str) else json.dumps(x) for x in lines]) + end
    p = tmp_path / name
    data = text.encode()
    p.write_bytes(gzip.compress(data) if gz else data)
    return p


def err(tmp_path, lines, line, field, header=HEADER, **kw):
    p = write(tmp_path, lines, header=header)
    with pytest.raises(RecordingError) as ei:
        read_recording(p, **kw)
    e = ei.value
    msg = str(e)
    assert "\n" not in msg
    assert f"line {line}:" in msg, msg
    assert e.line == line
    if field:
        assert field in msg, msg
        assert e.field is not None and field in e.field
    assert msg.startswith(str(p))
    return e


def chunks_equal(a, b):
    for k in ("line", "t", "hand_pos", "hand_quat", "grip", "obj_pos", "obj_quat"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
    for k in ("held", "contacts", "connectable", "events", "truth"):
        assert getattr(a, k) == getattr(b, k), k


# ---------------------------------------------------------------- good input

def test_plain_reads_shapes_and_report(tmp_path):
    h, c, r = read_recording(write(tmp_path, frames(5)))
    assert h.hands == ("left", "right") and [o.id for o in h.objects] == ["rod_1", "node_1"]
    c1 = h.objects[0].connectors[1]
    assert (c1.id, c1.pos, c1.forward, c1.up) == ("b", (0, 0, -0.15), (0, 0, -1), (0, 1, 0))
    assert len(c) == 5 and c.hand_pos.shape == (5, 2, 3) and c.obj_quat.shape == (5, 2, 4)
    assert c.grip.dtype == np.int8 and c.grip.tolist() == [[1, 0]] * 5
    assert c.line.tolist() == [2, 3, 4, 5, 6]
    np.testing.assert_allclose(c.obj_pos[0, 1], [0.5, 0.0, 0.8])
    assert r.frames == 5 and r.complete and not r.truncated and r.skipped == [] and r.unknown_fields == set()


def test_gzip_same_as_plain_by_magic_not_name(tmp_path):
    fr = frames(7)
    _, a, _ = read_recording(write(tmp_path, fr, "a.jsonl"))
    _, b, _ = read_recording(write(tmp_path, fr, "b.jsonl", gz=True))      # gzip without .gz
    _, c, _ = read_recording(write(tmp_path, fr, "c.jsonl.gz", gz=False))  # plain with .gz
    chunks_equal(a, b)
    chunks_equal(a, c)


def test_fixture_file(tmp_path):
    import pathlib
    p = pathlib.Path(__file__).parent / "data" / "recordings" / "tiny.jsonl"
    h, c, r = read_recording(p)
    assert len(c) == 3 and r.complete
    assert c.held[0] == (0, -1)
    assert c.contacts[1] == frozenset({(0, 1)})
    assert c.connectable[2] == frozenset({((0, 0), (1, 0))})
    assert c.events[2][0]["type"] == "snap"
    assert c.truth[0] == {"left": "Take", "right": "Idle", "both": None}


def test_blank_lines_and_no_final_newline(tmp_path):
    lines = [json.dumps(f) for f in frames(3)]
    p = write(tmp_path, [lines[0], "", "   ", lines[1], lines[2]], end="")
    _, c, r = read_recording(p)
    assert c.line.tolist() == [2, 5, 6] and r.frames == 3


def test_unity_conversion(tmp_path):
    h = copy.deepcopy(HEADER)
    h["axes"] = "unity"
    s = math.sqrt(0.5)
    # Unity yaw of +90 degrees about its up (y) axis
    yaw = [0, s, 0, s]
    f = frame(0.0)
    f["hands"]["left"] = {"pos": [1, 2, 3], "quat": yaw, "grip": 0}
    f["objects"]["rod_1"] = {"pos": [0, 0, 1], "quat": [0, 0, 0, 2]}
    hdr, c, _ = read_recording(write(tmp_path, [f], header=h))
    np.testing.assert_allclose(c.hand_pos[0, 0], [3, -1, 2])
    np.testing.assert_allclose(c.obj_pos[0, 0], [1, 0, 0])      # Unity forward -> FLU x
    q = c.hand_quat[0, 0]
    assert abs(np.linalg.norm(q) - 1) < 1e-12
    # Unity: yaw +90 turns forward (0,0,1) to right (1,0,0); in FLU: x -> -y
    np.testing.assert_allclose(rotate(q, [1, 0, 0]), [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(rotate(c.obj_quat[0, 0], [1, 2, 3]), [1, 2, 3], atol=1e-12)
    np.testing.assert_allclose(c.obj_quat[0, 0], [0, 0, 0, -1])
    con = hdr.objects[0].connectors[0]
    assert con.pos == pytest.approx((0.15, 0, 0)) and con.forward == pytest.approx((1, 0, 0))
    assert con.up == pytest.approx((0, 0, 1))
    assert hdr.objects[0].size == pytest.approx((0.02, 0.3, 0.02))


def rotate(q, v):
    x, y, z, w = q
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return R @ np.asarray(v, float)


def test_quaternions_normalised(tmp_path):
    f = frame(0.0)
    f["hands"]["right"]["quat"] = [0, 0, 3, 4]
    _, c, _ = read_recording(write(tmp_path, [f]))
    np.testing.assert_allclose(c.hand_quat[0, 1], [0, 0, 0.6, 0.8])


def test_forward_fill_across_chunks(tmp_path):
    fr = frames(6)
    for k in range(1, 6):
        del fr[k]["objects"]["node_1"]
    fr[3]["objects"]["rod_1"]["pos"] = [9, 9, 9]
    del fr[4]["objects"]
    for cf in (1, 2, 4096):
        _, c, _ = read_recording(write(tmp_path, fr), chunk_frames=cf)
        np.testing.assert_allclose(c.obj_pos[:, 1], [[0.5, 0.0, 0.8]] * 6)
        np.testing.assert_allclose(c.obj_pos[:, 0, 0], [0.1, 0.1, 0.1, 9, 9, 0.1])


def test_chunk_boundaries_do_not_change_results(tmp_path):
    rng = np.random.default_rng(1)
    fr = []
    for k in range(23):
        f = frame(k * 0.01)
        f["objects"]["rod_1"]["pos"] = rng.random(3).tolist()
        if k % 3:
            del f["objects"]["node_1"]
        if k % 4 == 0:
            f["held"] = {"left": "rod_1"}
            f["contacts"] = [["node_1", "rod_1"]]
        fr.append(f)
    p = write(tmp_path, fr)
    _, a, _ = read_recording(p, chunk_frames=1)
    _, b, _ = read_recording(p, chunk_frames=4096)
    _, c, _ = read_recording(p, chunk_frames=5)
    chunks_equal(a, b)
    chunks_equal(a, c)
    rec = open_recording(p, chunk_frames=5)
    assert [len(x) for x in rec.chunks()] == [5, 5, 5, 5, 3]


def _mixed_frames(n=300, seed=3):
    """Frames with everything a block must turn into columns: objects left out,
    given out of header order or not at all, held/contacts/connectable/truth
    that change now and then, events, integer coordinates."""
    rng = np.random.default_rng(seed)
    fr = []
    for k in range(n):
        f = frame(k / 90)
        f["objects"]["rod_1"]["pos"] = rng.random(3).round(5).tolist()
        if k % 3 == 1:
            del f["objects"]["node_1"]
        elif k % 7 == 2:
            f["objects"] = {"node_1": f["objects"]["node_1"], "rod_1": f["objects"]["rod_1"]}
        elif k % 11 == 5:
            del f["objects"]
        if k % 5 == 0:
            f["held"] = {"left": "rod_1"} if k % 10 else {"left": None, "right": "node_1"}
            f["contacts"] = [["node_1", "rod_1"]] if k % 4 else []
            f["connectable"] = [["node_1.c0", "rod_1.a"]]
        if k % 13 == 0:
            f["events"] = [{"type": "snap", "connectors": ["rod_1.a", "node_1.c0"]}]
        f["truth"] = {"left": ["Reach", "Take"][(k // 20) % 2], "right": None, "both": None}
        f["hands"]["right"]["pos"] = [1, 0, 1]
        fr.append(f)
    return fr


def test_block_and_line_paths_agree(tmp_path, monkeypatch):
    # a block of sound lines is decoded at once and built by columns; the
    # line-by-line path must give the very same chunks
    from vrdemo.reasoner import recording as R
    p = write(tmp_path, _mixed_frames())
    for cf in (1, 64, 4096):
        _, fast, _ = read_recording(p, chunk_frames=cf)
        with monkeypatch.context() as m:
            m.setattr(R._FrameReader, "add_block", lambda self, b, lines, raws: False)
            _, slow, _ = read_recording(p, chunk_frames=cf)
        chunks_equal(fast, slow)
    assert np.isnan(fast.obj_pos).sum() == 0               # forward filled
    assert fast.held[0] == (-1, 1) and fast.held[5] == (0, -1)


def test_a_bad_line_inside_a_block_is_found(tmp_path):
    fr = _mixed_frames(200)
    fr[150]["objects"]["rod_9"] = {"pos": [0, 0, 0], "quat": I}
    err(tmp_path, fr, 152, "objects.rod_9")
    fr = _mixed_frames(200)
    fr[99]["held"] = {"left": "rod_7"}
    err(tmp_path, fr, 101, "held.left")
    fr = _mixed_frames(200)
    fr[60]["hands"]["left"]["grip"] = 0.5
    err(tmp_path, fr, 62, "hands.left.grip")
    p = write(tmp_path, fr)
    _, c, rep = read_recording(p, skip_bad_frames=True)
    assert len(c) == 199 and [s.line for s in rep.skipped] == [62]


def test_a_block_keeps_its_line_bounds(tmp_path):
    # joined into one array, two frames on one line, or one frame over two
    # lines, would decode; they must be refused as the line-by-line path does
    fr = [json.dumps(f) for f in _mixed_frames(60)]
    two = fr[:20] + [fr[20] + "," + fr[21]] + fr[22:]
    err(tmp_path, two, 22, None)
    cut = fr[30].index('"objects"')
    split = fr[:30] + [fr[30][:cut - 1], fr[30][cut:]] + fr[31:]
    err(tmp_path, split, 32, None)
    # both in one block: the frame counts would match
    both = fr[:20] + [fr[20] + "," + fr[21], fr[22][:fr[22].index('"objects"') - 1],
                      fr[22][fr[22].index('"objects"'):]] + fr[23:]
    err(tmp_path, both, 22, None)


def test_optional_fields(tmp_path):
    fr = frames(3)
    fr[1]["held"] = {"left": "rod_1", "right": None}
    fr[1]["contacts"] = [["node_1", "rod_1"]]
    fr[1]["connectable"] = [["node_1.c0", "rod_1.a"]]
    fr[1]["events"] = [{"type": "snap", "connectors": ["rod_1.a", "node_1.c0"]}, {"type": "reset"}]
    fr[1]["truth"] = {"left": "Take", "both": None}
    _, c, _ = read_recording(write(tmp_path, fr))
    assert c.held == [None, (0, -1), None]
    assert c.contacts == [None, frozenset({(0, 1)}), None]
    assert c.connectable == [None, frozenset({((0, 0), (1, 0))}), None]
    assert c.events == [[], fr[1]["events"], []]
    assert c.truth == [None, {"left": "Take", "both": None}, None]


def test_unknown_fields_listed_once(tmp_path):
    h = dict(HEADER, recorder_version="2.1")
    fr = frames(4)
    for f in fr:
        f["debug"] = {"x": 1}
        f["hands"]["left"]["vel"] = [0, 0, 0]
    p = write(tmp_path, fr, header=h)
    hdr, c, r = read_recording(p)
    assert len(c) == 4
    assert r.unknown_fields == {"header.recorder_version", "frame.debug", "frame.hands.*.vel"}
    assert hdr.extra == {"recorder_version": "2.1"}


def test_int_coordinates_are_numbers(tmp_path):
    f = frame(0)
    f["hands"]["left"]["pos"] = [1, 2, 3]
    _, c, _ = read_recording(write(tmp_path, [f]))
    assert c.hand_pos[0, 0].tolist() == [1.0, 2.0, 3.0]


def test_pure_layer_from_literals():
    rep = ReadReport("lit")
    h = parse_header(HEADER, report=rep)
    lines = [json.dumps(f) for f in frames(3)] + [""]
    out = list(iter_chunks(lines, h, rep, chunk_frames=2))
    assert [len(c) for c in out] == [2, 1] and rep.frames == 3 and rep.complete


def test_single_hand_header(tmp_path):
    h = dict(HEADER, hands=["right"])
    f = frame(0)
    del f["hands"]["left"]
    _, c, _ = read_recording(write(tmp_path, [f], header=h))
    assert c.hand_pos.shape == (1, 1, 3)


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
    with pytest.raises(RecordingError, match="line 1: header is not valid JSON"):
        read_recording(p)


# ---------------------------------------------------------------- header errors

@pytest.mark.parametrize("change, field", [
    ({"format": "other"}, "format"),
    ({"version": 2}, "version"),
    ({"version": True}, "version"),
    ({"rate_hz": "90"}, "rate_hz"),
    ({"rate_hz": True}, "rate_hz"),
    ({"rate_hz": None}, "rate_hz"),
    ({"hands": ["left", "middle"]}, "hands[1]"),
    ({"hands": []}, "hands"),
    ({"hands": ["left", "left"]}, "hands"),
    ({"hands": "left"}, "hands"),
    ({"axes": "y-up"}, "axes"),
    ({"objects": {"rod_1": {}}}, "objects"),
    ({"task": 3}, "task"),
])
def test_header_errors(tmp_path, change, field):
    err(tmp_path, frames(1), 1, field, header=dict(HEADER, **change), skip_bad_frames=True)


@pytest.mark.parametrize("key", ["format", "version", "rate_hz", "hands", "objects"])
def test_header_missing_field(tmp_path, key):
    h = {k: v for k, v in HEADER.items() if k != key}
    e = err(tmp_path, frames(1), 1, key, header=h)
    assert "missing" in str(e)


@pytest.mark.parametrize("mutate, field", [
    (lambda o: o[1].update(id="rod_1"), "objects[1].id"),
    (lambda o: o[1].update(id="bad id"), "objects[1].id"),
    (lambda o: o[1].update(id="node.1"), "objects[1].id"),
    (lambda o: o[1].update(id=5), "objects[1].id"),
    (lambda o: o[0].pop("type"), "objects[0].type"),
    (lambda o: o[0].update(size=[1, 2]), "objects[0].size"),
    (lambda o: o[0]["connectors"][0].update(forward=[0, 0, 0]), "objects[0].connectors[0].forward"),
    (lambda o: o[0]["connectors"][1].update(id="a"), "objects[0].connectors[1].id"),
    (lambda o: o[0]["connectors"][0].update(pos=[0, float("nan"), 0]), "objects[0].connectors[0].pos"),
])
def test_header_object_errors(tmp_path, mutate, field):
    h = copy.deepcopy(HEADER)
    mutate(h["objects"])
    err(tmp_path, frames(1), 1, field, header=h)


def test_header_not_json_or_not_object(tmp_path):
    p = tmp_path / "a.jsonl"
    p.write_bytes(b"\x00\x01\x02\xff\xfe garbage\n")
    with pytest.raises(RecordingError, match="line 1"):
        open_recording(p)
    p.write_text("[1, 2]\n")
    with pytest.raises(RecordingError, match="line 1: header is not a JSON object"):
        open_recording(p)


def test_empty_file(tmp_path):
    p = tmp_path / "e.jsonl"
    p.write_bytes(b"")
    with pytest.raises(RecordingError, match="no header"):
        open_recording(p)
    p.write_bytes(b"\n  \n")
    with pytest.raises(RecordingError, match="no header"):
        open_recording(p)
    p.write_bytes(gzip.compress(b""))
    with pytest.raises(RecordingError, match="no header"):
        open_recording(p)


def test_header_only_is_zero_frames(tmp_path):
    _, c, r = read_recording(write(tmp_path, []))
    assert len(c) == 0 and r.complete and c.obj_pos.shape == (0, 2, 3)


# ---------------------------------------------------------------- frame errors

def bad(**path_value):
    """A third frame with one value replaced (path 'a.b.c')."""
    def make():
        fr = frames(4)
        for path, value in path_value.items():
            d = fr[2]
            keys = path.split("__")
            for k in keys[:-1]:
                d = d[k]
            if value is KeyError:
                del d[keys[-1]]
            else:
                d[keys[-1]] = value
        return fr
    return make


NAN, INF = float("nan"), float("inf")
FRAME_CASES = [
    (bad(t=KeyError), "t", "missing"),
    (bad(hands=KeyError), "hands", "missing"),
    (bad(t="1.0"), "t", "number"),
    (bad(t=True), "t", "number"),
    (bad(t=NAN), "t", "NaN"),
    (bad(hands__left__grip=True), "hands.left.grip", "0 or 1"),
    (bad(hands__left__grip=0.5), "hands.left.grip", "0 or 1"),
    (bad(hands__left__grip=KeyError), "hands.left.grip", "missing"),
    (bad(hands__right__pos=[0, True, 0]), "hands.right.pos[1]", "number"),
    (bad(hands__right__pos=[0, 0]), "hands.right.pos", "3 numbers"),
    (bad(hands__right__quat=[0, 0, 0, 1, 0]), "hands.right.quat", "4 numbers"),
    (bad(hands__right__pos=[0, NAN, 0]), "hands.right.pos[1]", "NaN"),
    (bad(hands__right__pos=[0, INF, 0]), "hands.right.pos[1]", "infinite"),
    (bad(hands__left__quat=[0, 0, 0, 0]), "hands.left.quat", "zero quaternion"),
    (bad(hands__left__quat=[1e-9, 0, 0, 0]), "hands.left.quat", "zero quaternion"),
    (bad(hands__left=KeyError), "hands.left", "missing hand"),
    (bad(hands__thumb={"pos": [0, 0, 0], "quat": I, "grip": 0}), "hands.thumb", "unknown hand"),
    (bad(hands__left="x"), "hands.left", "object"),
    (bad(objects__rod_1__quat=[0, 0, 0, 0]), "objects.rod_1.quat", "zero quaternion"),
    (bad(objects__rod_1__pos=[0, 0, -INF]), "objects.rod_1.pos[2]", "infinite"),
    (bad(objects__rod_1__pos=KeyError), "objects.rod_1.pos", "missing"),
    (bad(objects__rod_1=None), "objects.rod_1", "object"),
    (bad(objects__ghost={"pos": [0, 0, 0], "quat": I}), "objects.ghost", "unknown object"),
    (bad(objects=[1]), "objects", "object"),
    (bad(held={"left": "ghost"}), "held.left", "unknown object"),
    (bad(held={"middle": None}), "held.middle", "unknown hand"),
    (bad(contacts=[["rod_1", "ghost"]]), "contacts[0][1]", "unknown object"),
    (bad(contacts=[["rod_1"]]), "contacts[0]", "pair"),
    (bad(connectable=[["rod_1.a", "node_1.zz"]]), "connectable[0][1]", "unknown connector"),
    (bad(connectable=[["rod_1.a", "ghost.c0"]]), "connectable[0][1]", "unknown object"),
    (bad(connectable=[["rod_1.a", "rod_1"]]), "connectable[0][1]", "malformed"),
    (bad(events=[{"type": "snap", "connectors": ["rod_1.a", "node_1.q"]}]), "events[0].connectors[1]", "unknown"),
    (bad(events=[{"type": "snap"}]), "events[0].connectors", "missing"),
    (bad(events=[{"no": "type"}]), "events[0].type", "missing"),
    (bad(truth={"elbow": "Take"}), "truth.elbow", "unknown"),
    (bad(truth={"left": 3}), "truth.left", "activity"),
]


@pytest.mark.parametrize("make, field, words", FRAME_CASES)
def test_frame_errors(tmp_path, make, field, words):
    fr = make()
    e = err(tmp_path, fr, 4, field)
    assert words in str(e)
    _, c, r = read_recording(write(tmp_path, fr), skip_bad_frames=True)
    assert len(c) == 3 and [s.line for s in r.skipped] == [4] and field in r.skipped[0].reason


def test_undeclared_hand(tmp_path):
    h = dict(HEADER, hands=["right"])
    fr = frames(2)
    del fr[0]["hands"]["left"]
    e = err(tmp_path, fr, 3, "hands.left", header=h)
    assert "not declared" in str(e)


def test_nan_literal_reported_as_nan_not_json(tmp_path):
    line = json.dumps(frames(3)[2]).replace("0.88", "NaN")
    e = err(tmp_path, [json.dumps(f) for f in frames(2)] + [line, json.dumps(frame(1.0))], 4,
            "objects.rod_1.pos[2]")
    assert "NaN" in str(e) and "JSON" not in str(e)
    line = json.dumps(frames(3)[2]).replace("0.88", "-Infinity")
    e = err(tmp_path, [json.dumps(f) for f in frames(2)] + [line], 4, "objects.rod_1.pos[2]")
    assert "infinite" in str(e)
    line = json.dumps(frames(3)[2]).replace("0.88", "1e999")
    e = err(tmp_path, [json.dumps(f) for f in frames(2)] + [line], 4, "objects.rod_1.pos[2]")
    assert "infinite" in str(e)


def test_t_not_increasing(tmp_path):
    fr = frames(4)
    fr[2]["t"] = fr[1]["t"]
    e = err(tmp_path, fr, 4, "t")
    assert "increasing" in str(e)


def test_first_frame_must_give_every_object(tmp_path):
    fr = frames(3)
    del fr[0]["objects"]["node_1"]
    e = err(tmp_path, fr, 2, "objects")
    assert "node_1" in str(e)
    fr = frames(3)
    del fr[0]["objects"]
    err(tmp_path, fr, 2, "objects")


def test_frame_not_object_and_garbage(tmp_path):
    lines = [json.dumps(f) for f in frames(3)]
    e = err(tmp_path, [lines[0], "[1, 2, 3]", lines[2]], 3, None)
    assert "not a JSON object" in str(e)
    e = err(tmp_path, [lines[0], "\x01\x02garbage\x7f", lines[2]], 3, None)
    assert "not valid JSON" in str(e)
    p = tmp_path / "bin.jsonl"
    p.write_bytes(json.dumps(HEADER).encode() + b"\n" + lines[0].encode() + b"\n\xff\xfe\x00\x01\n"
                  + lines[1].encode() + b"\n")
    with pytest.raises(RecordingError, match="line 3: not valid JSON"):
        read_recording(p)


def test_first_error_in_file_order(tmp_path):
    fr = frames(6)
    fr[1]["hands"]["left"]["pos"] = [NAN, 0, 0]     # found by the chunk check
    fr[3]["hands"] = {}                              # found by the line decoder
    err(tmp_path, fr, 3, "hands.left.pos")


def test_error_attributes(tmp_path):
    e = err(tmp_path, bad(hands__left__quat=[0, 0, 0, 0])(), 4, "hands.left.quat")
    assert isinstance(e, ValueError)
    assert e.field == "hands.left.quat" and e.path.endswith("rec.jsonl")
    assert str(e) == f"{e.path}: line 4: hands.left.quat: zero quaternion"


def test_a_header_without_objects(tmp_path):
    h = dict(HEADER, objects=[])
    fr = [{"t": k / 90, "hands": frame(0)["hands"]} for k in range(20)]
    fr.append({"t": 1.0, "hands": frame(0)["hands"], "objects": {}})
    _, c, rep = read_recording(write(tmp_path, fr, header=h))
    assert len(c) == 21 and c.obj_pos.shape == (21, 0, 3) and rep.frames == 21
