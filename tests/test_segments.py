import numpy as np

from vrdemo.reasoner.segments import StreamingSegmenter, build_segments, runs, smooth_codes

CLASSES = ["Idle", "Reach", "Take", "Approach"]


def test_runs_keep_single_frame_activities():
    assert runs(np.array([1, 2, 1])) == [(1, 0, 0), (2, 1, 1), (1, 2, 2)]
    assert runs(np.array([], int)) == []


def test_smoothing_is_explicit():
    c = np.array([0, 0, 0, 1, 0, 0])
    assert smooth_codes(c, 1).tolist() == c.tolist()
    assert smooth_codes(c, 2).tolist() == [0] * 6


def fixture():
    t = np.arange(8) / 10
    hand = np.array([[0, 0], [1, 0], [1, 0], [2, 0], [2, 0], [2, 2], [2, 2], [0, 2]])
    both = np.array([-1, -1, -1, -1, -1, 3, 3, -1])
    in_hand = np.array([[-1, -1], [-1, -1], [-1, -1], [0, -1], [0, -1], [0, 1], [0, 1], [-1, 1]])
    acted = np.array([[-1, -1], [1, -1], [0, -1], [-1, -1], [-1, -1], [-1, -1], [-1, -1], [-1, -1]])
    return t, hand, both, in_hand, acted


def test_segments_carry_objects():
    t, hand, both, ih, ao = fixture()
    segs = build_segments(t, hand, both, ih, ao, CLASSES, ("left", "right"), ("rod", "node"))
    left = [s for s in segs if s.channel == "left"]
    assert [(s.activity, s.start, s.end) for s in left] == [
        ("Idle", 0, 0), ("Reach", 1, 2), ("Take", 3, 6), ("Idle", 7, 7)]
    assert left[1].object_acted_on == "rod"       # the last object approached
    assert left[2].object_in_hand == "rod"
    b = [s for s in segs if s.channel == "both"]
    assert len(b) == 1 and b[0].activity == "Approach" and b[0].objects == ("rod", "node")
    assert b[0].t_start == 0.5 and b[0].frames == 2
    # every frame of every hand is in exactly one segment
    for h in ("left", "right"):
        assert sum(s.frames for s in segs if s.channel == h) == 8


def test_streaming_segmenter_matches_batch():
    t, hand, both, ih, ao = fixture()
    segs = build_segments(t, hand, both, ih, ao, CLASSES, ("left", "right"), ("rod", "node"))
    s = StreamingSegmenter(CLASSES, ("left", "right"), ("rod", "node"))
    out = []
    for i in range(len(t)):
        out += s.push(float(t[i]), hand[i].tolist(), int(both[i]), ih[i].tolist(), ao[i].tolist())
    out += s.flush()
    key = lambda g: (g.start, g.channel)
    assert sorted(out, key=key) == sorted(segs, key=key)
