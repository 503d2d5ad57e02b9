"""Tests for the recording reader (docs/recording-format.md): good input, chunks, the two frame paths."""
import copy
import json
import math

import numpy as np
import pytest

from recording_cases import HEADER, I, chunks_equal, err, frame, frames, mixed_frames, rotate, write
from vrdemo.reasoner.recording import iter_chunks, open_recording, parse_header, read_recording
from vrdemo.reasoner.records import ReadReport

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



def test_block_and_line_paths_agree(tmp_path, monkeypatch):
    # a block of sound lines is decoded at once and built by columns; the
    # line-by-line path must give the very same chunks
    from vrdemo.reasoner.recording.fast import FrameDecoder
    p = write(tmp_path, mixed_frames())
    for cf in (1, 64, 4096):
        _, fast, _ = read_recording(p, chunk_frames=cf)
        with monkeypatch.context() as m:
            m.setattr(FrameDecoder, "add_block", lambda self, b, lines, raws: False)
            _, slow, _ = read_recording(p, chunk_frames=cf)
        chunks_equal(fast, slow)
    assert np.isnan(fast.obj_pos).sum() == 0               # forward filled
    assert fast.held[0] == (-1, 1) and fast.held[5] == (0, -1)


def test_a_bad_line_inside_a_block_is_found(tmp_path):
    fr = mixed_frames(200)
    fr[150]["objects"]["rod_9"] = {"pos": [0, 0, 0], "quat": I}
    err(tmp_path, fr, 152, "objects.rod_9")
    fr = mixed_frames(200)
    fr[99]["held"] = {"left": "rod_7"}
    err(tmp_path, fr, 101, "held.left")
    fr = mixed_frames(200)
    fr[60]["hands"]["left"]["grip"] = 0.5
    err(tmp_path, fr, 62, "hands.left.grip")
    p = write(tmp_path, fr)
    _, c, rep = read_recording(p, skip_bad_frames=True)
    assert len(c) == 199 and [s.line for s in rep.skipped] == [62]


def test_a_block_keeps_its_line_bounds(tmp_path):
    # joined into one array, two frames on one line, or one frame over two
    # lines, would decode; they must be refused as the line-by-line path does
    fr = [json.dumps(f) for f in mixed_frames(60)]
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

