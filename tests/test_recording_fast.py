"""The recording package's parts: its public names, and the fast decoders' structs."""
import json

import msgspec
import numpy as np

import vrdemo.reasoner.recording as R
from recording_cases import HEADER, I, chunks_equal, frame, frames, write
from vrdemo.reasoner.errors import VrdemoError
from vrdemo.reasoner.recording import parse_header, read_recording
from vrdemo.reasoner.recording.chunks import Batch
from vrdemo.reasoner.recording.fast import FrameDecoder, build_decoders
from vrdemo.reasoner.recording.names import HeaderNames
from vrdemo.reasoner.records import ReadReport


def test_the_public_names_stay_where_importers_find_them():
    assert set(R.__all__) == {"RecordingError", "Recording", "open_recording", "read_recording",
                              "parse_header", "iter_chunks", "concat_chunks", "LineReader"}
    assert all(callable(getattr(R, n)) for n in R.__all__)
    assert issubclass(R.RecordingError, VrdemoError) and issubclass(R.RecordingError, ValueError)


def test_decoded_frames_have_fields_named_for_what_they_are():
    names = HeaderNames(parse_header(HEADER))
    line, block = build_decoders(names)
    f = frame(0.5, held={"left": "rod_1"}, contacts=[["rod_1", "node_1"]], truth={"left": "Take"})
    del f["objects"]["node_1"]
    fr = line.decode(json.dumps(f).encode())
    assert fr.t == 0.5 and fr.held == {"left": "rod_1"} and fr.contacts == [("rod_1", "node_1")]
    assert fr.hands.left.pos == (0.1, 0.2, 0.9) and fr.hands.right.grip == 0
    rod, node = msgspec.structs.astuple(fr.objects)           # the header's objects, by position
    assert rod.pos == (0.1, 0.2, 0.88) and rod.quat == (0, 0, 0, 1) and node is msgspec.UNSET
    assert fr.connectable is None and fr.events is None
    [fb] = block.decode(b"[" + json.dumps(f).encode() + b"]")
    assert fb.held.left == "rod_1" and fb.held.right is None and hash(fb.held) == hash(fb.held)
    assert fb.truth.left == "Take" and fb.truth.both is msgspec.UNSET
    assert list(fb.objects) == ["rod_1"] and fb.contacts == (("rod_1", "node_1"),)


def test_object_ids_and_unknown_fields_that_are_not_identifiers_or_clash(tmp_path, monkeypatch):
    # object ids are not Python names and may be spelled like the struct's own
    # fields; unknown fields likewise: the blocks must read them as the lines do
    ids = ["rod-1", "9", "t", "held", "k0", "x0"]
    h = dict(HEADER, objects=[{"id": o, "type": "part"} for o in ids])
    fr = []
    for k in range(40):
        f = {"t": k / 90, "hands": frame(0)["hands"],
             "objects": {o: {"pos": [k, i, 0], "quat": I} for i, o in enumerate(ids) if k == 0 or (k + i) % 3},
             "x0": k, "pos": None, "k1": [1]}
        f["hands"]["left"] = dict(f["hands"]["left"], x0=1, k0=2)
        if k % 4 == 0:
            f["held"] = {"left": "held", "right": "x0"}
            f["contacts"] = [["t", "9"]]
        fr.append(f)
    p = write(tmp_path, fr, header=h)
    _, fast, rep = read_recording(p, chunk_frames=7)
    assert len(fast) == 40 and not rep.skipped
    assert rep.unknown_fields == {"frame.x0", "frame.pos", "frame.k1", "frame.hands.*.x0", "frame.hands.*.k0"}
    assert fast.held[0] == (3, 5) and fast.held[1] is None and fast.contacts[4] == frozenset({(1, 2)})
    np.testing.assert_array_equal(fast.obj_pos[0, :, 1], np.arange(6))
    np.testing.assert_array_equal(fast.obj_pos[2, 1], [1, 1, 0])     # left out in frame 2: frame 1's pose
    monkeypatch.setattr(FrameDecoder, "add_block", lambda self, b, lines, raws: False)
    _, slow, _ = read_recording(p, chunk_frames=7)
    chunks_equal(fast, slow)


def test_unknown_fields_are_learned_then_read_by_blocks():
    h = parse_header(HEADER)
    names = HeaderNames(h)
    dec = FrameDecoder(h, names, ReadReport("x"))
    raws = [json.dumps(dict(f, debug={"a": 1})).encode() for f in frames(20)]
    b = Batch()
    assert not dec.add_block(b, list(range(2, 18)), raws[:16]) and len(b) == 0    # not yet known
    assert dec.add(b, 2, raws[0]) is None and len(b) == 1                          # the careful path learns
    assert dec.report.unknown_fields == {"frame.debug"}
    assert dec.add_block(b, list(range(3, 19)), raws[1:17]) and len(b) == 17      # now a block reads it
    assert b.lines == list(range(2, 19)) and b.t == [k / 90 for k in range(17)]
