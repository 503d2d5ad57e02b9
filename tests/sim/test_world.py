"""The PyBullet world, replay and the commands."""
import numpy as np
import pytest

from vrdemo.sim.humans import demonstrate
from vrdemo.sim.poses import box_corners
from vrdemo.sim.record import record
from vrdemo.sim.scene import load_scene
from vrdemo.sim.thresholds import load_thresholds
from vrdemo.sim.world import play_physics

pytestmark = pytest.mark.sim


@pytest.mark.parametrize("scene,person,seed", [("truss_small", 2, 0), ("truss_small", 7, 3), ("screw", 4, 1)])
def test_physics_snaps_and_sane(scene, person, seed):
    sc = load_scene(scene)
    demo = demonstrate(sc, person, seed, thresholds=load_thresholds())
    frames = play_physics(demo)
    snaps = [e for f in frames for e in f.get("events", [])]
    assert len(snaps) == sum(1 for s in sc.steps if s.kind == "join")
    half = {p.id: p.half for p in sc.parts}
    for f in frames:
        for o, v in f["objects"].items():
            low = box_corners(v["pos"], v["quat"], half[o])[:, 2].min()
            # nothing sinks into the table: PyBullet's soft contacts let a part dropped
            # from 2 cm (a truss that rests tipped on its rods) dent it 5 mm for a frame
            assert low > sc.table.top - 0.006, (o, f["t"])
            assert abs(v["pos"][0]) < 0.7 and abs(v["pos"][1]) < 0.5 and v["pos"][2] < 1.6


def test_physics_byte_identical(tmp_path):
    a = record("screw", 6, 2, tmp_path / "a.jsonl.gz")
    b = record("screw", 6, 2, tmp_path / "b.jsonl.gz")
    assert a.read_bytes() == b.read_bytes()


def test_replay_snapshot_and_gif(tmp_path):
    from PIL import Image
    from vrdemo.sim.examples import EXAMPLES_DIR
    from vrdemo.sim.physics.replay import replay
    info = replay(EXAMPLES_DIR / "screw_p1.jsonl.gz", snapshot=tmp_path / "s.png",
                  video=tmp_path / "v.gif", every=90, width=160, height=120)
    img = np.asarray(Image.open(tmp_path / "s.png"))
    assert img.shape[:2] == (120, 160) and img.std() > 5        # not a blank image
    assert info["video_frames"] > 5 and Image.open(tmp_path / "v.gif").n_frames == info["video_frames"]


def test_commands(tmp_path, capsys):
    import argparse
    from vrdemo.sim.commands import register
    ap = argparse.ArgumentParser()
    register(ap.add_subparsers(dest="cmd"))
    out = tmp_path / "d.jsonl.gz"
    args = ap.parse_args(["record", "--scene", "screw", "--person", "3", "--seed", "7", "-o", str(out), "--kinematic"])
    assert args.func(args) == 0 and out.exists()
    bad = tmp_path / "bad.yaml"
    bad.write_text("objects: 3\n")
    args = ap.parse_args(["record", "--scene", str(bad), "-o", str(out)])
    assert args.func(args) == 2
    err = capsys.readouterr().err.strip()
    assert "bad.yaml" in err and "\n" not in err
    with pytest.raises(SystemExit) as e:                      # refused when the command line is read
        ap.parse_args(["record", "--person", "9", "-o", str(out)])
    assert e.value.code == 2
    args = ap.parse_args(["replay", str(tmp_path / "missing.jsonl"), "--snapshot", str(tmp_path / "x.png")])
    assert args.func(args) == 2


def test_connecting_prints_nothing_on_stdout():
    # PyBullet's C code prints "argv[0]=" on stdout when it connects; a piped
    # `vrdemo record` must carry only its own output
    import subprocess
    import sys
    code = "from vrdemo.sim.world import bullet_client; c = bullet_client(); c.disconnect(); print('done')"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "done\n"


def test_collisions_switched_off_between_parts_come_back_unless_they_are_joined():
    from vrdemo.sim.world import PhysicsWorld
    sc = load_scene("truss_small")
    thr = dict(load_thresholds(), ccc_size=sc.ccc_size)
    w = PhysicsWorld(sc, thr, hands=())
    rod, node = w.body["rod_1"], w.body["node_1"]
    p, q = w.c.getBasePositionAndOrientation(node)
    w.c.resetBasePositionAndOrientation(rod, [p[0], p[1], p[2] + 0.01], q)    # the rod pokes into the node

    def touching():
        w.c.stepSimulation()
        return bool(w.c.getContactPoints(bodyA=rod, bodyB=node))
    assert touching()
    w.set_collisions(["rod_1"], ["node_1"], False)
    w.c.resetBasePositionAndOrientation(rod, [p[0], p[1], p[2] + 0.01], q)
    assert not touching()
    w.restore_collisions()                       # different sub-assemblies: they collide again
    w.c.resetBasePositionAndOrientation(rod, [p[0], p[1], p[2] + 0.01], q)
    assert touching()
    w.set_collisions(["rod_1"], ["node_1"], False)
    w.state.merge("rod_1", "node_1")             # joined: restoring leaves them apart
    w.restore_collisions()
    w.c.resetBasePositionAndOrientation(rod, [p[0], p[1], p[2] + 0.01], q)
    assert not touching()
