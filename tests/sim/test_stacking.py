"""The stacking scene: simulated people stack three blocks into a tower, with ``Stack`` truth.

Recorded in-process with :func:`vrdemo.sim.record.record` (what ``vrdemo record``
calls), in the PyBullet world (the command's default) and the kinematic one.
Tolerances, from the recording's poses at its last frame: each stacked block's
centre within 8 mm (horizontally) of the one below, 50 mm (a block's height)
+-2 mm above it, turned to it within 3 degrees (modulo 90); the base on the
table (within 2 mm).
"""
from __future__ import annotations

import gzip
import json
import math

import numpy as np
import pytest

pytestmark = pytest.mark.sim

H = 0.05                      # the blocks' edge, m
TABLE_TOP = 0.75
#: (person, seed, PyBullet world): three people, different seeds, and one kinematic world.
CASES = [(1, 0, True), (4, 1, True), (8, 2, True), (3, 5, False)]
_CACHE: dict = {}


def _frames(path):
    with gzip.open(path, "rt", encoding="utf-8") as fh:
        lines = fh.read().splitlines()
    return json.loads(lines[0]), [json.loads(x) for x in lines[1:]]


def _yaw(q):
    x, y, z, w = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def recorded(tmp_path_factory, person, seed, physics):
    key = (person, seed, physics)
    if key not in _CACHE:
        from vrdemo.sim.record import record
        out = tmp_path_factory.mktemp("stack") / f"stack_p{person}_s{seed}_{int(physics)}.jsonl.gz"
        record("stacking", person, seed, out, physics=physics)
        header, frames = _frames(out)
        poses, pose = [], {}
        for f in frames:                 # each frame's poses (a frame lists only moved objects)
            pose = {**pose, **f["objects"]}
            poses.append(pose)
        _CACHE[key] = (out, header, frames, poses)
    return _CACHE[key]


def tower_of(pose):
    """The tower in the final poses, base first: each block resting on the one found below."""
    ids = sorted(pose, key=lambda o: pose[o]["pos"][2])
    top = ids[-1]
    chain = [top]
    while True:
        p = np.asarray(pose[chain[-1]]["pos"])
        below = [o for o in ids if o not in chain
                 and abs(p[2] - pose[o]["pos"][2] - H) < 0.002
                 and np.linalg.norm(p[:2] - np.asarray(pose[o]["pos"][:2])) < 0.008]
        if not below:
            return chain[::-1]
        chain.append(below[0])


@pytest.mark.parametrize("person,seed,physics", CASES)
def test_the_tower_stands_at_the_end(tmp_path_factory, person, seed, physics):
    _, header, frames, poses = recorded(tmp_path_factory, person, seed, physics)
    last = poses[-1]
    tower = tower_of(last)
    assert len(tower) == 3, (tower, last)
    assert abs(last[tower[0]]["pos"][2] - (TABLE_TOP + H / 2)) < 0.002      # the base on the table
    for lo, up in zip(tower, tower[1:]):
        pl, pu = np.asarray(last[lo]["pos"]), np.asarray(last[up]["pos"])
        assert np.linalg.norm(pu[:2] - pl[:2]) < 0.008
        assert abs(pu[2] - pl[2] - H) < 0.002
        d = (_yaw(last[up]["quat"]) - _yaw(last[lo]["quat"]) + math.pi / 4) % (math.pi / 2) - math.pi / 4
        assert abs(math.degrees(d)) < 3.0
    # the fourth block never moved off the table
    (rest,) = set(last) - set(tower)
    assert abs(last[rest]["pos"][2] - (TABLE_TOP + H / 2)) < 0.002
    assert all(not any(f["held"].values()) for f in frames[-5:])           # nothing held at the end


def test_the_order_varies_with_the_seed(tmp_path_factory):
    towers = {tuple(tower_of(recorded(tmp_path_factory, *c)[3][-1])) for c in CASES}
    assert len(towers) >= 3, towers
    from vrdemo.sim.humans import demonstrate
    from vrdemo.sim.scene import load_scene
    sc = load_scene("stacking")
    orders = {tuple(demonstrate(sc, 2, s).plan.towers[0]) for s in range(6)}
    assert len(orders) >= 3, orders


@pytest.mark.parametrize("person,seed,physics", CASES)
def test_stack_truth_is_the_lowering_onto_the_block_below(tmp_path_factory, person, seed, physics):
    _, header, frames, poses = recorded(tmp_path_factory, person, seed, physics)
    tower = tower_of(poses[-1])
    below = dict(zip(tower[1:], tower))
    hands = header["hands"]
    stacked = {}
    for k, f in enumerate(frames):
        for h in hands:
            if f["truth"][h] != "Stack":
                continue
            o = f["held"][h]
            assert f["hands"][h]["grip"] == 1 and o in below, (k, h, o)
            stacked.setdefault(o, []).append(k)
            # the carried block's bottom within a block's height above the lower block's top,
            # aligned with it (within 1 cm)
            pu, pl = np.asarray(poses[k][o]["pos"]), np.asarray(poses[k][below[o]]["pos"])
            gap = (pu[2] - H / 2) - (pl[2] + H / 2)
            assert -0.001 < gap < H, (k, gap)
            assert np.linalg.norm(pu[:2] - pl[:2]) < 0.010
    assert set(stacked) == set(tower[1:])
    for o, ks in stacked.items():
        assert ks == list(range(ks[0], ks[-1] + 1))          # one run per stacked block
        assert len(ks) > 20                                  # some 0.3 s or more at 90 Hz
        h = next(h for h in hands if frames[ks[0]]["truth"][h] == "Stack")
        # just before: carrying it (PutSomethingSomewhere); just after: the grip open
        assert frames[ks[0] - 1]["truth"][h] == "PutSomethingSomewhere"
        after = frames[ks[-1] + 1]
        assert after["hands"][h]["grip"] == 0 and after["truth"][h] in ("Idle", "Release")
    labels = {f["truth"][h] for f in frames for h in hands}
    assert labels == {"Idle", "Reach", "Take", "PutSomethingSomewhere", "Stack", "Release"}
    assert all(f["truth"]["both"] is None for f in frames)


def test_a_recording_with_stack_truth_is_read_and_reasoned(tmp_path_factory):
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.recording import read_recording
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.reasoner.tree import load_model
    out, _, frames, _ = recorded(tmp_path_factory, *CASES[0])
    header, chunk, report = read_recording(out)
    assert report.complete and not report.skipped and len(chunk) == len(frames)
    model = load_model(None, load_rules())
    assert "Stack" not in model.classes
    res = reason(out, model)
    assert res.frames == len(frames)
    assert res.truth is not None and "Stack" in set(res.truth["left"]) | set(res.truth["right"])
    assert any(s for s in res.segments)


def test_the_record_command_records_the_stacking_scene(tmp_path):
    from vrdemo.cli import main
    rec = tmp_path / "rec.jsonl.gz"
    assert main(["record", "--scene", "stacking", "--person", "6", "--seed", "3", "-o", str(rec),
                 "--kinematic"]) == 0
    assert main(["reason", str(rec)]) == 0
    _, frames = _frames(rec)
    assert any(f["truth"][h] == "Stack" for f in frames for h in ("left", "right"))


def test_a_stack_step_is_validated(tmp_path):
    from vrdemo.sim.scene import SceneError, load_scene
    base = ("name: s\nobjects:\n  - {id: a, type: block, size: [0.05, 0.05, 0.05], pos: [0, 0, 0.775]}\n"
            "  - {id: b, type: block, size: [0.05, 0.05, 0.05], pos: [0.1, 0, 0.775]}\nsteps:\n")
    p = tmp_path / "s.yaml"
    p.write_text(base + "  - stack: {blocks: [a, b]}\n")
    (st,) = load_scene(p).steps
    assert (st.kind, st.blocks, st.height) == ("stack", ("a", "b"), 2)
    for bad, where in [("{blocks: [a, c]}", "unknown object"), ("{blocks: [a, b], height: 3}", "height"),
                       ("{blocks: [a, a]}", "distinct"), ("{tower: [a, b]}", "expected 'blocks'")]:
        p.write_text(base + f"  - stack: {bad}\n")
        with pytest.raises(SceneError, match=where):
            load_scene(p)


def test_existing_scenes_record_as_before(tmp_path):
    """A scene without stack steps draws nothing more from the person's rng: the shipped
    truss_small example (kinematic, precision 5) comes out byte for byte."""
    from pathlib import Path

    from vrdemo.sim.record import record
    shipped = Path(__file__).parents[2] / "sim" / "examples" / "truss_p3.jsonl.gz"
    out = record("truss_small", 3, 0, tmp_path / "truss_p3.jsonl.gz", physics=False, precision=5)
    assert out.read_bytes() == shipped.read_bytes()
