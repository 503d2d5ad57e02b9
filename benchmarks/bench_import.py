"""11. ``vrdemo import`` of an hour's ROS 2 bag (MCAP storage), against rosbags reading its messages.

The bag: the seeded synthetic session (``common.Session``: 2 hands, 20 parts,
90 Hz with tracker jitter in the stamps), written with rosbags' ROS 2 writer
in MCAP storage as a tracking rig publishes it: one /tf message per frame with
all 22 transforms (hands and parts under ``world``), ``world`` -> ``table`` in
/tf_static, the left grip as a sensor_msgs/JointState and the right as a
std_msgs/Float64 (972,001 messages for 324,000 frames). It and its map and
scene files are cached in the bench cache; --quick uses 32,400 frames (six
minutes), times also shown scaled x10 to an hour.

Each command runs in a fresh process (wall time, CPU time and peak RSS of the
child), the baseline and the imports interleaved; the import's ``-v`` line
must say it read every message of the bag.
Baseline, same run, same bag: rosbags alone reading and deserialising every
message (``AnyReader.messages`` and ``deserialize``). Target: ``vrdemo import
BAG -o rec.jsonl --map rig.yaml`` <= 2x the baseline. Writing gzip
(``-o rec.jsonl.gz``) is shown too (INFO).
"""
from __future__ import annotations

import re
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import common as C

NAME = "import one hour"
T_RATIO = 2.0

BASELINE = r"""
import sys
from pathlib import Path
from rosbags.highlevel import AnyReader
n = 0
with AnyReader([Path(sys.argv[1])]) as reader:
    for connection, timestamp, raw in reader.messages():
        reader.deserialize(raw, connection.msgtype)
        n += 1
print(n)
"""


def _scene_yaml() -> str:
    """A scene file of the session's 20 parts (their types, sizes and connectors)."""
    def conns(defs, kind):
        return "\n".join(f"      - {{id: {c['id']}, pos: {c['pos']}, forward: {c['forward']}, up: {c['up']}, "
                         f"kind: {kind}}}" for c in defs)
    objs = "\n".join(f"  - {{id: {o['id']}, type: {o['type']}, pos: [0, 0, 0.8]}}" for o in C.object_defs())
    return (f"name: bench_session\ntask: \"synthetic pick-and-place session, 20 parts\"\n"
            f"table: {{centre: [0.0, 0.0], size: [1.2, 0.8], top: {C.TABLE_TOP}}}\n"
            f"types:\n  rod:\n    size: [0.02, 0.02, 0.30]\n    connectors:\n{conns(C.ROD_CONNS, 'pin')}\n"
            f"  node:\n    size: [0.05, 0.05, 0.05]\n    connectors:\n{conns(C.NODE_CONNS, 'hole')}\n"
            f"objects:\n{objs}\n")


def _map_yaml() -> str:
    parts = "\n".join(f"  {o['id']}: tracker_{o['id']}" for o in C.object_defs())
    return ("scene: scene.yaml\ntable_frame: table\nrate_hz: 90\nmax_gap: 0.1\nhands:\n"
            "  left: {frame: hand_left, grip: {topic: /left/joint_states, joint: grip, threshold: 0.5}}\n"
            "  right: {frame: hand_right, grip: /right/grip}\n"
            f"parts:\n{parts}\n")


def _write_bag(path: Path, frames: int, seed: int) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    Time, Hdr = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    V3, Q = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    Tr, TS, TFM = T["geometry_msgs/msg/Transform"], T["geometry_msgs/msg/TransformStamped"], T["tf2_msgs/msg/TFMessage"]
    JS, F64 = T["sensor_msgs/msg/JointState"], T["std_msgs/msg/Float64"]
    import numpy as np
    base = 1_700_000_000_000_000_000
    ids = [o["id"] for o in C.object_defs()]
    children = ["hand_left", "hand_right"] + [f"tracker_{i}" for i in ids]

    def stamp(ns):
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def tf(ns, parent, child, p, q):
        return TS(header=Hdr(stamp=stamp(ns), frame_id=parent), child_frame_id=child,
                  transform=Tr(translation=V3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                               rotation=Q(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))))
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c_tf = w.add_connection("/tf", TFM.__msgtype__, typestore=ts)
        c_static = w.add_connection("/tf_static", TFM.__msgtype__, typestore=ts)
        c_left = w.add_connection("/left/joint_states", JS.__msgtype__, typestore=ts)
        c_right = w.add_connection("/right/grip", F64.__msgtype__, typestore=ts)
        w.write(c_static, base, ts.serialize_cdr(TFM(transforms=[tf(base, "world", "table", (0, 0, 0), (0, 0, 0, 1))]),
                                                 TFM.__msgtype__))
        for t, hp, hq, grip, _held, _moved, op, oq, _labels in C.Session(seed).frames(frames):
            ns = base + int(round(max(t, 0.0) * 1e9))
            poses = [(hp[0], hq[0]), (hp[1], hq[1])] + [(op[k], oq[k]) for k in range(len(ids))]
            msg = TFM(transforms=[tf(ns, "world", child, p, q) for child, (p, q) in zip(children, poses)])
            w.write(c_tf, ns, ts.serialize_cdr(msg, TFM.__msgtype__))
            js = JS(header=Hdr(stamp=stamp(ns), frame_id=""), name=["grip"], position=np.array([float(grip[0])]),
                    velocity=np.zeros(0), effort=np.zeros(0))
            w.write(c_left, ns, ts.serialize_cdr(js, JS.__msgtype__))
            w.write(c_right, ns, ts.serialize_cdr(F64(data=float(grip[1])), F64.__msgtype__))


def cached_bag(frames: int, seed: int):
    """The bag folder, the map file and the seconds spent writing (None: cached)."""
    folder = C.CACHE / f"import_session_{frames}_s{seed}_v1"
    bag, rig = folder / "bag", folder / "rig.yaml"
    if bag.is_dir() and rig.is_file():
        return bag, rig, None
    t0 = time.perf_counter()
    tmp = Path(tempfile.mkdtemp(prefix=".import-", dir=C.CACHE))
    try:
        (tmp / "scene.yaml").write_text(_scene_yaml(), encoding="utf-8")
        (tmp / "rig.yaml").write_text(_map_yaml(), encoding="utf-8")
        _write_bag(tmp / "bag", frames, seed)
        shutil.rmtree(folder, ignore_errors=True)
        tmp.rename(folder)                        # a bag cut short is not cached
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return bag, rig, time.perf_counter() - t0


def _size(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def run(quick: bool, seed: int = 0):
    frames = 32_400 if quick else C.ONE_HOUR
    scale = C.ONE_HOUR / frames
    reps = 1 if quick else 2
    bag, rig, gen = cached_bag(frames, seed)
    from rosbags.rosbag2 import Reader
    with Reader(bag) as reader:
        messages = reader.message_count          # every message is one the import needs
    py = sys.executable
    out_dir = Path(tempfile.mkdtemp(prefix="vrdemo-bench-import-", dir=C.CACHE))
    try:
        base, plain, gz = [], [], []
        for _ in range(reps):
            base.append(C.run_measured([py, "-c", BASELINE, str(bag)]))
            for ext, acc in ((".jsonl", plain), (".jsonl.gz", gz)):
                out = out_dir / f"rec{ext}"
                r = C.run_measured([py, "-m", "vrdemo", "import", str(bag), "-o", str(out), "--map", str(rig), "-v"])
                if r["rc"] != 0:
                    raise RuntimeError(f"vrdemo import failed: {r['stderr']}")
                read = re.search(r"read ([\d,]+) messages", r["stderr"])
                if read is None or int(read.group(1).replace(",", "")) != messages:
                    raise RuntimeError(f"vrdemo import read other messages than the bag's {messages:,}: {r['stderr']}")
                acc.append(r)
                size = out.stat().st_size
                out.unlink()
                acc[-1]["size"] = size
        b = statistics.median(x["wall"] for x in base)
        bc = statistics.median(x["cpu"] for x in base)
        sc = f"; scaled x{scale:g}" if quick else ""
        rows = [["rosbags: read and deserialise every message (baseline)", f"{b:.1f} s", f"{bc:.1f} s",
                 f"{max(x['maxrss_kb'] for x in base) / 1024:,.0f} MB", "baseline", "1.00x", "1.00x",
                 f"{messages:,} messages, {_size(bag) / 1e6:,.0f} MB bag"
                 + (f", written in {gen:.0f} s" if gen else ", cached")
                 + (f"{sc}: {b * scale:.0f} s" if quick else "")]]
        ratios = {}
        for label, acc, goal in (("vrdemo import -o rec.jsonl", plain, f"<= {T_RATIO:g}x"),
                                 ("vrdemo import -o rec.jsonl.gz", gz, "INFO")):
            w = statistics.median(x["wall"] for x in acc)
            c = statistics.median(x["cpu"] for x in acc)
            ratios[label] = w / b
            rows.append([label, f"{w:.1f} s", f"{c:.1f} s", f"{max(x['maxrss_kb'] for x in acc) / 1024:,.0f} MB",
                         goal, f"{w / b:.2f}x", f"{c / bc:.2f}x",
                         f"{frames / w:,.0f} frames/s, {acc[-1]['size'] / 1e6:,.0f} MB"
                         + (f"{sc}: {w * scale:.0f} s" if quick else "")])
        C.table(f"import one hour{' (quick: 32,400 frames)' if quick else ''}: {frames:,} frames, 22 tf frames "
                f"and 2 grips at 90 Hz, ROS 2 MCAP bag",
                ["what", f"wall (median of {reps})", "CPU", "peak RSS", "target", "wall vs rosbags",
                 "CPU vs rosbags", "notes"], rows,
                [f"target: vrdemo import (wall) <= {T_RATIO:g}x rosbags reading the same messages, both in a fresh "
                 f"process, runs interleaved; CPU (user + sys of the process) is shown because the machine may be "
                 f"shared"])
        r = ratios["vrdemo import -o rec.jsonl"]
        C.target(NAME, "vrdemo import vs rosbags reading", f"{r:.2f}x", f"<= {T_RATIO:g}x", r <= T_RATIO)
        g = ratios["vrdemo import -o rec.jsonl.gz"]
        C.target(NAME, "the same, writing gzip", f"{g:.2f}x", f"<= {T_RATIO:g}x", g <= T_RATIO, info=True)
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)
