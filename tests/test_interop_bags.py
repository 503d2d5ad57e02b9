"""``vrdemo import``: ROS bags in, recordings out; the round trip, the pure parser, and every bad input.

The round trip: a simulated demonstration (truss_small, kinematic world) on a
fixed 90 Hz clock is written as a ROS 1 bag, a ROS 2 sqlite3 bag and a ROS 2
MCAP bag by rosbags' writers (tests/bag_writer.py: trackers at 120 Hz with
stamps jittered by up to 2 ms, hands and parts under a tracking origin and a
world frame with static edges in /tf_static, a part as a PoseStamped topic,
the left grip a JointState, the right a Float64 or a Bool), imported back
with its map, and both recordings are reasoned over. What "the same" means
is said at :func:`labels_agree` and :func:`segments_differ`.
"""
import dataclasses
import gzip
import json
import re
from pathlib import Path
from types import SimpleNamespace as N

import numpy as np
import pytest

from bag_writer import BASE_NS, KINDS, fixed_rate, map_text, write_bag
from builders import run_cli as run
from vrdemo.interop.bags import BagError, frames_from_messages, import_bag, read_bag, slerp
from vrdemo.interop.rig import RigError, load_rig, parse_rig

ROOT = Path(__file__).parent.parent
EXAMPLE = ROOT / "sim" / "examples" / "truss_p1.jsonl.gz"       # truss_small, person 1 (kinematic world)
PARTS = ("node_1", "rod_1", "rod_2")
#: The recordings of the round trip: (person, seed) of truss_small in the kinematic world.
ROUND_TRIPS = {"ros1": (2, 1), "sqlite3": (2, 1), "mcap": (2, 1), "mcap-person-7": (7, 1)}
#: How far apart a segment's boundaries may be in the two recordings, in frames of 90 Hz.
BOUNDARY_FRAMES = 2


def assert_one_error(code, err, *words):
    assert "Traceback" not in err, err
    assert code == 2, (code, err)
    assert err.startswith("vrdemo: error: ") and err.count("\n") == 1, err
    for w in words:
        assert w in err, (w, err)


def files_in(folder):
    return sorted(str(p.relative_to(folder)) for p in Path(folder).rglob("*"))


def write_map(folder, changes: dict | None = None, pose_topic_part="rod_2") -> Path:
    """The bags' map file (bag_writer.map_text) in ``folder``, with each key of ``changes`` replaced."""
    text = map_text("truss_small", PARTS, pose_topic_part)
    for old, new in (changes or {}).items():
        assert old in text, old
        text = text.replace(old, new)
    path = Path(folder) / "rig.yaml"
    path.write_text(text, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- what "the same" means

def labels_agree(original, imported, offset: float) -> dict:
    """Per channel, the share of the imported recording's frames whose label is the original's at the
    same instant.

    The imported frame's instant is its ``t`` plus ``offset`` (where its t = 0 falls on the original's
    clock). The original says a label at its own frames only: an instant between two of its frames with
    the same label has that label; between two frames whose labels differ (a boundary falls between
    them), either label is the original's. No other tolerance.
    """
    ti = imported.t + offset
    k = np.clip(np.searchsorted(original.t, ti, side="right") - 1, 0, len(original.t) - 1)
    k1 = np.minimum(k + 1, len(original.t) - 1)
    out = {}
    for ch in ("left", "right", "both"):
        lo, li = original.labels(ch), imported.labels(ch)
        out[ch] = float(np.mean([li[i] in (lo[k[i]], lo[k1[i]]) for i in range(len(li))]))
    return out


def segments_differ(original, imported, offset: float) -> list[str]:
    """How the segments differ (empty: the same). The same: on each channel the same segments in the
    same order -- the same activity, the same object in hand (for a hand) or the same two held objects
    (for both hands) -- and each one's first and last frame's time within :data:`BOUNDARY_FRAMES`
    frames (2/90 s) of the original's. The object a segment acts on is not compared: it is where an
    empty hand heads, which flips between parts a hand is near when it idles."""
    out = []
    for ch in ("left", "right", "both"):
        a = [s for s in original.segments if s.channel == ch]
        b = [s for s in imported.segments if s.channel == ch]
        ka = [(s.activity, s.object_in_hand, s.objects) for s in a]
        kb = [(s.activity, s.object_in_hand, s.objects) for s in b]
        if ka != kb:
            out.append(f"{ch}: {len(ka)} segments against {len(kb)}, first difference at "
                       f"{next((i for i, (x, y) in enumerate(zip(ka, kb)) if x != y), min(len(ka), len(kb)))}")
            continue
        for x, y in zip(a, b):
            d = max(abs(x.t_start - (y.t_start + offset)), abs(x.t_end - (y.t_end + offset))) * 90
            if d > BOUNDARY_FRAMES + 1e-6:
                out.append(f"{ch}: {x.activity} at {x.t_start:.2f} s moved {d:.1f} frames")
    return out


@pytest.fixture(scope="module")
def model():
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.reasoner.tree import load_model
    return load_model(None, load_rules())


@pytest.fixture(scope="module")
def originals(tmp_path_factory):
    """The round trip's recordings: simulated, then put on a fixed 90 Hz clock (bag_writer.fixed_rate)."""
    from vrdemo.sim.record import record
    folder = tmp_path_factory.mktemp("originals")
    out = {}
    for person, seed in sorted(set(ROUND_TRIPS.values())):
        raw = record("truss_small", person, seed, folder / f"sim_p{person}_s{seed}.jsonl.gz", physics=False)
        out[(person, seed)] = fixed_rate(raw, folder / f"p{person}_s{seed}.jsonl.gz")
    return out


# --------------------------------------------------------------------------- the round trip

@pytest.mark.sim
@pytest.mark.parametrize("case", sorted(ROUND_TRIPS))
def test_a_simulated_recording_comes_back_from_a_bag_with_its_labels_and_segments(case, originals, model,
                                                                                    tmp_path):
    from vrdemo.reasoner.pipeline import reason
    kind = case.split("-")[0]
    person, seed = ROUND_TRIPS[case]
    original = originals[(person, seed)]
    bag = write_bag(original, tmp_path / "bag", kind, rate_hz=120.0, jitter=0.002, seed=seed,
                    pose_topic_part="rod_2", right_grip="bool" if kind == "mcap" else "float64")
    rig = load_rig(write_map(tmp_path))
    out = tmp_path / "imported.jsonl.gz"
    imported = import_bag(bag, rig, out)
    assert imported.header["rate_hz"] == 90 and imported.header["hands"] == ["left", "right"]
    assert [o["id"] for o in imported.header["objects"]] == list(PARTS)
    assert np.allclose(np.diff(imported.t), 1 / 90, atol=1e-9)
    ro, ri = reason(original, model), reason(out, model)
    offset = (imported.start_stamp - BASE_NS) / 1e9        # the import's t = 0 on the original's clock
    assert 0 <= offset < 0.0025                           # the first time every tracker has a pose
    agree = labels_agree(ro, ri, offset)
    assert min(agree.values()) >= 0.995, agree
    assert segments_differ(ro, ri, offset) == []


@pytest.mark.sim
def test_at_the_recordings_own_times_the_import_gives_its_poses_and_labels_exactly(originals, model, tmp_path):
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.recording import read_recording
    original = originals[ROUND_TRIPS["mcap"]]
    bag = write_bag(original, tmp_path / "bag", "mcap", rate_hz=None, jitter=0.0, pose_topic_part="rod_2")
    imported = read_bag(bag, load_rig(write_map(tmp_path)))
    _, c, _ = read_recording(original)
    assert imported.start_stamp == BASE_NS and len(imported.t) == len(c.t)
    # the recording's times are written to the microsecond, the import's are k / 90 s
    assert np.abs(imported.t - c.t).max() < 1e-6
    assert np.abs(imported.hand_pos - c.hand_pos).max() < 1e-5
    assert np.abs(imported.obj_pos - c.obj_pos).max() < 1e-5
    dq = np.abs(np.einsum("nkj,nkj->nk", imported.obj_quat, c.obj_quat))      # q and -q: one rotation
    assert np.abs(dq - 1).max() < 1e-9
    assert (imported.grip == c.grip).all()
    from vrdemo.interop.bags import write_imported
    write_imported(imported, tmp_path / "same.jsonl.gz")
    ro, ri = reason(original, model), reason(tmp_path / "same.jsonl.gz", model)
    for ch in ("left", "right", "both"):
        assert ro.labels(ch) == ri.labels(ch), ch
    assert segments_differ(ro, ri, 0.0) == []


# --------------------------------------------------------------------------- the command, on a short bag

@pytest.fixture(scope="module")
def short_bag(tmp_path_factory):
    """Three seconds of the shipped example as a ROS 2 MCAP bag (no simulator needed)."""
    folder = tmp_path_factory.mktemp("short")
    return write_bag(EXAMPLE, folder / "bag", "mcap", until=3.0, pose_topic_part="rod_2")


def test_vrdemo_import_writes_the_recording_and_says_what(short_bag, tmp_path, capsys):
    out = tmp_path / "rec.jsonl.gz"
    code, stdout, err = run(capsys, "import", short_bag, "-o", out, "--map", write_map(tmp_path))
    assert code == 0 and err == "", err
    assert re.fullmatch(rf"27\d frames \(\d\.\d\d s at 90 Hz, 2 hands, 3 parts\) -> {re.escape(str(out))}\n", stdout)
    with gzip.open(out, "rt", encoding="utf-8") as f:
        lines = f.read().splitlines()
    header, first, second = (json.loads(x) for x in lines[:3])
    assert header["format"] == "vr-demonstration" and header["version"] == 1 and header["axes"] == "z-up"
    assert header["source"].startswith("vrdemo import of bag; bag time 1700000000.12")
    assert [o["id"] for o in header["objects"]] == list(PARTS) and header["objects"][1]["connectors"]
    assert set(first) == {"t", "hands", "objects"} and set(first["objects"]) == set(PARTS)
    assert "held" not in first and "contacts" not in first and "events" not in first
    assert set(second["objects"]) < set(PARTS)          # parts that keep still are left out of later frames
    from vrdemo.reasoner.recording import read_recording
    h, c, report = read_recording(out)
    assert len(c.t) == int(stdout.split()[0]) and report.unknown_fields == set()


def test_the_same_bag_gives_the_same_bytes(short_bag, tmp_path, capsys):
    rig = write_map(tmp_path)
    for name in ("a.jsonl.gz", "b.jsonl.gz"):
        assert run(capsys, "import", short_bag, "-o", tmp_path / name, "--map", rig, "-q")[0] == 0
    assert (tmp_path / "a.jsonl.gz").read_bytes() == (tmp_path / "b.jsonl.gz").read_bytes()


def test_poses_are_in_the_table_frame_through_static_and_moving_tf(short_bag, tmp_path):
    """The bag's hands are under vr_origin (static under /world), its parts under world, the table static
    under world: the imported poses are the example's, in its table frame, up to the resampling."""
    from vrdemo.reasoner.recording import read_recording
    imp = read_bag(short_bag, load_rig(write_map(tmp_path)))
    _, c, _ = read_recording(EXAMPLE)
    offset = (imp.start_stamp - BASE_NS) / 1e9
    for h in range(2):
        ref = np.stack([np.interp(imp.t + offset, c.t, c.hand_pos[:, h, a]) for a in range(3)], axis=1)
        assert np.abs(ref - imp.hand_pos[:, h]).max() < 0.004          # the example's tracking noise
    ref = np.stack([np.interp(imp.t + offset, c.t, c.obj_pos[:, 2, a]) for a in range(3)], axis=1)
    assert np.abs(ref - imp.obj_pos[:, 2]).max() < 0.004                # rod_2: the PoseStamped topic
    assert np.abs(np.linalg.norm(imp.hand_quat, axis=2) - 1).max() < 1e-12


# --------------------------------------------------------------------------- bad input: one line, nothing written

def _bag(tmp_path, edit=None, **kw):
    return write_bag(EXAMPLE, tmp_path / "bag", kw.pop("kind", "mcap"), until=2.0, pose_topic_part="rod_2",
                     edit=edit, **kw)


@pytest.fixture(scope="module")
def plain_bag(tmp_path_factory):
    """Two seconds of the example as a ROS 2 MCAP bag, unedited: for the maps that do not fit it."""
    return _bag(tmp_path_factory.mktemp("plain"))


def _import_fails(capsys, tmp_path, bag, rig, *words):
    before = files_in(tmp_path)
    code, out, err = run(capsys, "import", bag, "-o", tmp_path / "rec.jsonl.gz", "--map", rig)
    assert_one_error(code, err, *words)
    assert out == "" and files_in(tmp_path) == before
    return err


def _drop_frame_between(child, t0, t1):
    def edit(topic, bag_ns, msg):
        if topic == "/tf" and t0 <= (bag_ns - BASE_NS) / 1e9 <= t1:
            return dataclasses.replace(msg, transforms=[tr for tr in msg.transforms if tr.child_frame_id != child])
        return msg
    return edit


def test_a_gap_longer_than_max_gap_names_the_frame_and_the_time(tmp_path, capsys):
    bag = _bag(tmp_path, _drop_frame_between("vr_hand_l", 1.0, 1.2))
    err = _import_fails(capsys, tmp_path, bag, write_map(tmp_path), "frame vr_hand_l", "no pose for 0.2",
                        "longer than max_gap (0.1 s)", "s into the bag")
    assert "stamp 1700000001.1" in err


def test_a_gap_within_max_gap_is_interpolated(tmp_path, capsys):
    bag = _bag(tmp_path, _drop_frame_between("vr_hand_l", 1.0, 1.05))
    code, out, err = run(capsys, "import", bag, "-o", tmp_path / "rec.jsonl", "--map", write_map(tmp_path), "-q")
    assert code == 0 and err == ""


def test_time_going_back_names_the_frame_and_both_stamps(tmp_path, capsys):
    def edit(topic, bag_ns, msg):
        if topic == "/tf" and abs((bag_ns - BASE_NS) / 1e9 - 1.5) < 0.004:
            trs = [dataclasses.replace(tr, header=dataclasses.replace(
                tr.header, stamp=dataclasses.replace(tr.header.stamp, nanosec=tr.header.stamp.nanosec - 50_000_000)))
                   if tr.child_frame_id == "tracker_rod_1" else tr for tr in msg.transforms]
            return dataclasses.replace(msg, transforms=trs)
        return msg
    bag = _bag(tmp_path, edit)
    _import_fails(capsys, tmp_path, bag, write_map(tmp_path), "/tf", "frame tracker_rod_1", "time goes back",
                  "comes after stamp")


def test_a_grip_topic_whose_time_goes_back_is_refused(tmp_path, capsys):
    def edit(topic, bag_ns, msg):
        if topic == "/vr/left/joint_states" and abs((bag_ns - BASE_NS) / 1e9 - 0.5) < 0.004:
            return dataclasses.replace(msg, header=dataclasses.replace(
                msg.header, stamp=dataclasses.replace(msg.header.stamp, nanosec=0)))
        return msg
    _import_fails(capsys, tmp_path, _bag(tmp_path, edit), write_map(tmp_path), "/vr/left/joint_states",
                  "time goes back")


def test_a_frame_the_map_names_that_never_appears_is_named(tmp_path, capsys, plain_bag):
    bag = plain_bag
    rig = write_map(tmp_path, {"rod_1: tracker_rod_1": "rod_1: tracker_of_rod_one"})
    _import_fails(capsys, tmp_path, bag, rig, "frame tracker_of_rod_one", "parts.rod_1", "never appears in /tf",
                  "frames seen:", "tracker_rod_1")


def test_a_table_frame_that_never_appears_is_named(tmp_path, capsys, plain_bag):
    _import_fails(capsys, tmp_path, plain_bag, write_map(tmp_path, {"table_frame: table": "table_frame: desk"}),
                  "frame desk", "table_frame", "never appears")


def test_a_grip_topic_missing_from_the_bag_is_named(tmp_path, capsys, plain_bag):
    rig = write_map(tmp_path, {"grip: /vr/right/grip": "grip: /vr/right/trigger"})
    _import_fails(capsys, tmp_path, plain_bag, rig, "no grip topic /vr/right/trigger", "hands.right.grip",
                  "the bag's topics:", "/vr/right/grip")


def test_a_pose_topic_missing_from_the_bag_is_named(tmp_path, capsys, plain_bag):
    rig = write_map(tmp_path, {"/tracker/rod_2/pose": "/tracker/rod_2/odom"})
    _import_fails(capsys, tmp_path, plain_bag, rig, "no topic /tracker/rod_2/odom", "parts.rod_2")


def test_a_joint_the_joint_state_lacks_is_named_with_its_joints(tmp_path, capsys, plain_bag):
    rig = write_map(tmp_path, {"joint: trigger": "joint: index"})
    _import_fails(capsys, tmp_path, plain_bag, rig, "/vr/left/joint_states", "no joint index",
                  "its joints: thumb, trigger")


def test_a_grip_topic_without_a_message_is_named(tmp_path, capsys):
    bag = _bag(tmp_path, lambda topic, bag_ns, msg: None if topic == "/vr/right/grip" else msg)
    _import_fails(capsys, tmp_path, bag, write_map(tmp_path), "grip topic /vr/right/grip", "hands.right.grip",
                  "has no message in the bag")


def _drop_frame_outside(child, t0, t1):
    def edit(topic, bag_ns, msg):
        if topic == "/tf" and not t0 <= (bag_ns - BASE_NS) / 1e9 <= t1:
            return dataclasses.replace(msg, transforms=[tr for tr in msg.transforms if tr.child_frame_id != child])
        return msg
    return edit


def test_a_tracker_that_starts_late_or_stops_early_is_refused_not_cut_off(tmp_path, capsys):
    """Resampling spans the time every tracked frame has a pose: a tracker that starts 0.5 s late or
    stops 0.5 s early would cut the recording short, and is refused as a gap at the start or the end."""
    rig = write_map(tmp_path)
    bag = _bag(tmp_path, _drop_frame_outside("tracker_rod_1", 0.5, 2.0))
    err = _import_fails(capsys, tmp_path, bag, rig, "frame tracker_rod_1: no pose for the first 0.",
                        "longer than max_gap (0.1 s)", "raise max_gap")
    assert re.search(r"the first 0\.(49\d|50\d) s \(its first at stamp 1700000000\.6\d+ s \(0\.5\d\d s into the bag\)", err), err
    (tmp_path / "early").mkdir()
    bag = _bag(tmp_path / "early", _drop_frame_outside("tracker_rod_1", 0.0, 1.5))
    err = _import_fails(capsys, tmp_path, bag, rig, "frame tracker_rod_1: no pose for the last 0.",
                        "longer than max_gap (0.1 s)", "raise max_gap")
    assert re.search(r"the last 0\.5\d\d s", err), err
    code, out, err = run(capsys, "import", bag, "-o", tmp_path / "cut.jsonl", "--map",
                         write_map(tmp_path / "early", {"max_gap: 0.1": "max_gap: 0.6"}), "-q")
    assert code == 0 and err == "" and out.startswith("13")           # 1.5 s at 90 Hz: 135 or 136 frames


def test_a_frame_without_a_chain_to_the_table_is_refused(tmp_path, capsys):
    def edit(topic, bag_ns, msg):
        if topic == "/tf_static":                       # the tracking origin hangs from nothing
            return dataclasses.replace(msg, transforms=[tr for tr in msg.transforms if tr.child_frame_id != "vr_origin"])
        return msg
    _import_fails(capsys, tmp_path, _bag(tmp_path, edit), write_map(tmp_path), "no tf chain from frame vr_hand_l",
                  "table's frame table", "under vr_origin", "under world")


@pytest.mark.parametrize("kind", ["ros1", "sqlite3"])
def test_the_other_bag_kinds_say_the_same(tmp_path, capsys, kind):
    bag = _bag(tmp_path, _drop_frame_between("vr_hand_l", 1.0, 1.2), kind=kind)
    _import_fails(capsys, tmp_path, bag, write_map(tmp_path), "frame vr_hand_l", "no pose for 0.2")


def test_what_is_not_a_bag_is_said(tmp_path, capsys):
    rig = write_map(tmp_path)
    (tmp_path / "notes.txt").write_text("x")
    (tmp_path / "folder").mkdir()
    (tmp_path / "broken.bag").write_bytes(b"#ROSBAG V2.0\nnot really")
    _import_fails(capsys, tmp_path, tmp_path / "missing.bag", rig, "missing.bag: no such file or folder")
    _import_fails(capsys, tmp_path, tmp_path / "notes.txt", rig, "notes.txt: not a bag", "ROS 2 bag folder")
    _import_fails(capsys, tmp_path, tmp_path / "folder", rig, "folder: a folder without metadata.yaml")
    _import_fails(capsys, tmp_path, tmp_path / "broken.bag", rig, "broken.bag: cannot read it as a ROS 1 bag")


def test_a_bad_output_name_is_refused_before_reading(tmp_path, capsys):
    code, out, err = run(capsys, "import", tmp_path / "nothere", "-o", tmp_path / "rec.json", "--map", "x.yaml")
    assert_one_error(code, err, "rec.json", ".jsonl or .jsonl.gz")
    code, out, err = run(capsys, "import", tmp_path / "nothere", "-o", tmp_path / "no" / "rec.jsonl", "--map", "x")
    assert_one_error(code, err, "does not exist")
    assert files_in(tmp_path) == []


# --------------------------------------------------------------------------- the map file

@pytest.mark.parametrize("text, words", [
    ("", ["empty file, not a map file"]),
    ("scene: [", ["not valid YAML"]),
    ("- a\n- b\n", ["not a map file; a map file is a YAML mapping", "docs/interop.md", "this one is a list of 2 items"]),
    ("Moving,ObjectInHand,activity\nMove,Null,Reach\n", ["not a map file", "this one is text"]),
    ("scene: truss_small\nhands: {}\n", ["table_frame: missing"]),
    ("scene: nope\ntable_frame: t\nhands: {left: {frame: h, grip: /g}}\n", ["scene:", "nope"]),
    ("scene: truss_small\ntable_frame: t\nhands: {middle: {frame: h, grip: /g}}\n", ["hands.middle", "left or right"]),
    ("scene: truss_small\ntable_frame: t\nhands: {left: {frame: h}}\n", ["hands.left: no grip"]),
    ("scene: truss_small\ntable_frame: t\nhands: {left: {frame: h, topic: /p, grip: /g}}\n",
     ["hands.left", "either frame", "or topic"]),
    ("scene: truss_small\ntable_frame: t\nhands: {left: {frame: h, grip: {topic: g}}}\n",
     ["hands.left.grip.topic", "starts with /"]),
    ("scene: truss_small\ntable_frame: t\nhands: {left: {frame: h, grip: {topic: /g, threshold: high}}}\n",
     ["hands.left.grip.threshold", "expected a number", 'got "high"']),
    ("scene: truss_small\ntable_frame: t\nhands: {left: {frame: h, grip: {topic: /g, button: 1}}}\n",
     ["hands.left.grip.button", "unknown key", "topic, joint, threshold"]),
    ("scene: truss_small\ntable_frame: t\nrate_hz: 0\nhands: {left: {frame: h, grip: /g}}\n",
     ["rate_hz", "more than 0"]),
    ("scene: truss_small\ntable_frame: t\nmax_gap: .nan\nhands: {left: {frame: h, grip: /g}}\n",
     ["max_gap", "expected a number"]),
    ("scene: truss_small\ntable_frame: t\nhands: {left: {frame: h, grip: /g}}\nparts: {rod_9: f}\n",
     ["parts.rod_9", "no such part in scene truss_small", "node_1, rod_1, rod_2"]),
    ("scene: truss_small\ntable_frame: t\nhands: {left: {frame: h, grip: /g}}\nparts: {rod_1: h}\n",
     ["parts.rod_1", "frame h is hands.left's already"]),
    ("scene: truss_small\ntable_frame: h\nhands: {left: {frame: h, grip: /g}}\n", ["table_frame", "tracked frame"]),
    ("scene: truss_small\ntable_frame: t\nhands: {left: {frame: h, grip: /g}}\ncolour: red\n",
     ["colour: unknown key"]),
])
def test_a_bad_map_file_is_one_line_naming_the_file_and_the_entry(tmp_path, capsys, text, words):
    rig = tmp_path / "rig.yaml"
    rig.write_text(text, encoding="utf-8")
    with pytest.raises(RigError) as e:
        load_rig(rig)
    assert str(e.value).startswith(f"{rig}: ") and "\n" not in str(e.value)
    for w in words:
        assert w in str(e.value), (w, str(e.value))
    code, out, err = run(capsys, "import", tmp_path / "bag", "-o", tmp_path / "rec.jsonl", "--map", rig)
    assert_one_error(code, err, *words)
    assert files_in(tmp_path) == ["rig.yaml"]


def test_a_missing_map_file_is_said(tmp_path, capsys):
    code, out, err = run(capsys, "import", tmp_path / "bag", "-o", tmp_path / "rec.jsonl", "--map", tmp_path / "r.yaml")
    assert_one_error(code, err, "r.yaml: no such map file")
    assert out == "" and files_in(tmp_path) == []


def test_a_scene_file_is_found_beside_the_map(tmp_path):
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "mine.yaml").write_text((ROOT / "sim" / "scenes" / "truss_small.yaml").read_text())
    (tmp_path / "rig.yaml").write_text("scene: scenes/mine.yaml\ntable_frame: t\n"
                                       "hands: {right: {topic: /pose, grip: /g}}\nparts: {rod_2: r2, node_1: n1}\n")
    rig = load_rig(tmp_path / "rig.yaml")
    assert rig.scene.name == "truss_small" and [p.id for p in rig.parts] == ["node_1", "rod_2"]
    assert rig.hands[0].pose.topic == "/pose" and rig.header()["hands"] == ["right"]


# --------------------------------------------------------------------------- the pure parser

RIG = {"scene": "truss_small", "table_frame": "table", "rate_hz": 10, "max_gap": 0.3,
       "hands": {"left": {"frame": "hand", "grip": {"topic": "/joints", "joint": "b", "threshold": 0.5}}},
       "parts": {"rod_1": {"topic": "/rod"}}}
TOPICS = {"/tf": "tf2_msgs/msg/TFMessage", "/tf_static": "tf2_msgs/TFMessage", "/joints": "sensor_msgs/JointState",
          "/rod": "geometry_msgs/msg/PoseStamped"}


def _stamp(t):
    ns = int(round(t * 1e9))
    return N(sec=ns // 10**9, nanosec=ns % 10**9)


def _tr(t, parent, child, p, q=(0.0, 0.0, 0.0, 1.0)):
    return N(header=N(stamp=_stamp(t), frame_id=parent), child_frame_id=child,
             transform=N(translation=N(x=p[0], y=p[1], z=p[2]), rotation=N(x=q[0], y=q[1], z=q[2], w=q[3])))


def _messages(times=np.arange(0.0, 1.01, 0.05)):
    yaw90 = (0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4))
    out = [("/tf_static", "", 0, N(transforms=[_tr(0, "/world", "table", (1.0, 0.0, 0.0), yaw90)]))]
    for t in times:
        ns = int(round(t * 1e9))
        out.append(("/tf", "", ns, N(transforms=[_tr(t, "world", "hand", (1.0 + t, 2.0, 0.5))])))
        out.append(("/rod", "", ns, N(header=N(stamp=_stamp(t), frame_id="hand"),
                                      pose=N(position=N(x=0.0, y=0.0, z=-0.1), orientation=N(x=0.0, y=0.0, z=0.0, w=1.0)))))
        out.append(("/joints", "", ns, N(header=N(stamp=_stamp(t), frame_id=""), name=["a", "b"],
                                         position=np.array([9.0, 1.0 if t >= 0.5 else 0.0]))))
    return out


def test_the_parser_composes_the_tf_tree_into_the_table_frame():
    imp = frames_from_messages(parse_rig(RIG, "rig.yaml"), TOPICS, _messages())
    assert imp.t.tolist() == pytest.approx([0.1 * k for k in range(11)])
    # the hand at (1 + t, 2, 0.5) in the world; the table at (1, 0, 0) turned 90 degrees: (2, -t, 0.5)
    assert np.allclose(imp.hand_pos[:, 0], np.stack([2 + 0 * imp.t, -imp.t, 0.5 + 0 * imp.t], axis=1))
    assert np.allclose(imp.hand_quat[:, 0], [0, 0, -np.sin(np.pi / 4), np.cos(np.pi / 4)])
    assert np.allclose(imp.obj_pos[:, 0], np.stack([2 + 0 * imp.t, -imp.t, 0.4 + 0 * imp.t], axis=1))
    assert imp.grip[:, 0].tolist() == [0] * 5 + [1] * 6
    assert imp.header["objects"][0]["id"] == "rod_1" and imp.messages == 1 + 3 * 21


def test_the_parser_refuses_what_a_bag_must_not_do():
    rig = parse_rig(RIG, "rig.yaml")
    msgs = _messages()
    with pytest.raises(BagError, match="has two parents, world and desk"):
        frames_from_messages(rig, TOPICS, msgs + [("/tf", "", 2 * 10**9, N(transforms=[_tr(2.0, "desk", "hand", (0, 0, 0))]))])
    with pytest.raises(BagError, match="is in both /tf and /tf_static"):
        frames_from_messages(rig, TOPICS, msgs + [("/tf_static", "", 0, N(transforms=[_tr(0, "world", "hand", (0, 0, 0))]))])
    with pytest.raises(BagError, match="topic /rod: a zero quaternion at stamp"):
        bad = [(tp, m, t, N(header=x.header, pose=N(position=x.pose.position, orientation=N(x=0, y=0, z=0, w=0))))
               if tp == "/rod" and t == 5 * 10**8 else (tp, m, t, x) for tp, m, t, x in msgs]
        frames_from_messages(rig, TOPICS, bad)
    with pytest.raises(BagError, match="no message on /tf, /tf_static or the map's topics"):
        frames_from_messages(rig, TOPICS, [])
    with pytest.raises(BagError, match="carries std_msgs/msg/String; a grip is"):
        frames_from_messages(rig, {**TOPICS, "/joints": "std_msgs/msg/String"}, msgs)


def test_equal_stamps_keep_the_last_message_and_a_stamp_of_zero_is_the_bags_time():
    rig = parse_rig(RIG, "rig.yaml")
    msgs = _messages()
    dup = ("/tf", "", 10**9, N(transforms=[_tr(1.0, "world", "hand", (5.0, 2.0, 0.5))]))
    imp = frames_from_messages(rig, TOPICS, msgs + [dup])
    assert imp.hand_pos[-1, 0, 1] == pytest.approx(-5.0 + 1.0)       # the last message at t = 1 counts
    zero = [(tp, m, t, N(transforms=[_tr(0, "world", "hand", (1.0 + t / 1e9, 2.0, 0.5))]) if tp == "/tf" else x)
            for tp, m, t, x in msgs]
    for tp, _, t, x in zero:
        if tp == "/tf":
            x.transforms[0].header.stamp = N(sec=0, nanosec=0)
    imp = frames_from_messages(rig, TOPICS, zero)
    assert np.allclose(imp.hand_pos[:, 0, 1], -imp.t)


def test_pose_topics_in_the_tables_frame_need_no_tf_and_a_bool_grip_closes_when_true():
    """A Unity rig that publishes each hand and part as a PoseStamped in the table's frame, and a
    grip button as a std_msgs/Bool (timed by the bag: a Bool has no header), needs no /tf at all."""
    rig = parse_rig({"scene": "truss_small", "table_frame": "bench", "rate_hz": 20,
                     "hands": {"right": {"topic": "/unity/right/pose", "grip": "/unity/right/grip"}},
                     "parts": {"rod_1": {"topic": "/unity/rod_1/pose"}}}, "rig.yaml")
    topics = {"/unity/right/pose": "geometry_msgs/msg/PoseStamped", "/unity/rod_1/pose": "geometry_msgs/msg/PoseStamped",
              "/unity/right/grip": "std_msgs/msg/Bool"}
    half = (0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4))
    msgs = []
    for t in np.arange(0.0, 0.51, 0.1):
        ns = int(round(t * 1e9))
        u = t / 0.5
        q = (0.0, 0.0, np.sin(np.pi / 4 * u), np.cos(np.pi / 4 * u))           # 0 to 90 degrees about z
        for topic, p in (("/unity/right/pose", (0.1 * u, 0.0, 0.3)), ("/unity/rod_1/pose", (0.5, 0.2, 0.01))):
            msgs.append((topic, "", ns, N(header=N(stamp=_stamp(t), frame_id="bench"),
                                         pose=N(position=N(x=p[0], y=p[1], z=p[2]),
                                                orientation=N(x=q[0], y=q[1], z=q[2], w=q[3])))))
        msgs.append(("/unity/right/grip", "", ns + 1_000_000, N(data=bool(t > 0.25))))     # closes at 0.301 s
    imp = frames_from_messages(rig, topics, msgs)
    assert imp.header["hands"] == ["right"] and imp.t[-1] == pytest.approx(0.5) and len(imp.t) == 11
    assert np.allclose(imp.hand_pos[:, 0, 0], 0.1 * imp.t / 0.5)                    # linear between messages
    angle = 2 * np.arctan2(imp.hand_quat[:, 0, 2], imp.hand_quat[:, 0, 3])           # slerp: angle linear in time
    assert np.allclose(angle, np.pi / 2 * imp.t / 0.5)
    assert np.allclose(imp.hand_quat[-1, 0], half)
    assert imp.grip[:, 0].tolist() == [0] * 6 + [1] * 5                           # 0.30 s is the nearest frame


def test_slerp_takes_the_short_way_and_stays_unit():
    q0 = np.array([[0, 0, 0, 1.0]] * 3)
    q1 = np.array([[0, 0, np.sin(np.pi / 4), -np.cos(np.pi / 4)]] * 3)      # 90 degrees about z, written as -q
    q = slerp(q0, q1, np.array([0.0, 0.5, 1.0]))
    assert np.allclose(np.linalg.norm(q, axis=1), 1)
    assert np.allclose(np.abs(q[1]), [0, 0, np.sin(np.pi / 8), np.cos(np.pi / 8)])
    assert np.allclose(slerp(q0[:1], q0[:1], np.array([0.3])), q0[:1])
