"""ROS bags made from a recording, as a lab's rig would record them (for the import's tests).

A recording (format v1) is played as trackers publishing at another rate
than the recording's, with jittered stamps: hands and parts as tf frames
under a tracking origin and a world frame (static edges in /tf_static), one
part as a PoseStamped topic, the left grip as a JointState, the right as a
Float64 or a Bool. Written with rosbags' writers: ROS 1, ROS 2 sqlite3, ROS 2
MCAP (https://ternaris.gitlab.io/rosbags/).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from vrdemo.interop.bags import slerp
from vrdemo.reasoner.geometry import quat_multiply, quat_rotate
from vrdemo.reasoner.recording import read_recording

#: The bag's clock at the recording's t = 0 (ns): a date in 2023, as a real bag's stamps are.
BASE_NS = 1_700_000_000_123_456_789
#: The table in the world frame, and the tracking origin in the world frame (/tf_static).
TABLE_IN_WORLD = ((1.5, -0.4, 0.0), (0.0, 0.0, math.sin(math.radians(35) / 2), math.cos(math.radians(35) / 2)))
ORIGIN_IN_WORLD = ((0.2, 0.3, 0.05), (0.0, 0.0, math.sin(math.radians(-80) / 2), math.cos(math.radians(-80) / 2)))
KINDS = ("ros1", "sqlite3", "mcap")

MAP_TEMPLATE = """\
scene: {scene}
table_frame: table
rate_hz: 90
max_gap: 0.1
hands:
  left:
    frame: vr_hand_l
    grip: {{topic: /vr/left/joint_states, joint: trigger, threshold: 0.4}}
  right:
    frame: /vr_hand_r
    grip: /vr/right/grip
parts:
{parts}
"""


def map_text(scene: str, parts, pose_topic_part: str | None) -> str:
    """The map file of the bags :func:`write_bag` writes."""
    lines = []
    for p in parts:
        if p == pose_topic_part:
            lines.append(f"  {p}: {{topic: /tracker/{p}/pose}}")
        else:
            lines.append(f"  {p}: tracker_{p}")
    return MAP_TEMPLATE.format(scene=scene, parts="\n".join(lines))


def _inverse(p, q):
    q = np.asarray(q, float)
    qi = np.array([-q[0], -q[1], -q[2], q[3]])
    return -quat_rotate(qi, np.asarray(p, float)), qi


def _sample(t, pos, quat, times):
    """Poses (positions linear, rotations slerp) of frames at ``t`` at the ``times``."""
    i = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 2)
    u = np.clip((times - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)
    p = pos[i] + (pos[i + 1] - pos[i]) * u[:, None]
    return p, slerp(quat[i], quat[i + 1], u)


def _typestore(kind):
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    if kind == "ros1":
        ts = get_typestore(Stores.ROS1_NOETIC)
        ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
        return ts
    return get_typestore(Stores.ROS2_HUMBLE)


def write_bag(recording, out: Path, kind: str, *, rate_hz: float | None = 120.0, jitter: float = 0.002,
              seed: int = 0, right_grip: str = "float64", pose_topic_part: str | None = None,
              latency: float = 0.0005, until: float | None = None, edit=None) -> Path:
    """Write ``recording`` as a bag of ``kind`` (ros1, sqlite3, mcap) at ``rate_hz`` (None: at the
    recording's own frame times) with stamps jittered uniformly by up to ``jitter`` s (seeded), and
    return the bag's path.

    ``until``: only the first ``until`` seconds. ``edit(topic, bag_ns, msg)`` may return another message
    (rosbags' message classes are dataclasses: ``dataclasses.replace``) or None to drop it, before it is
    written (the bad-input tests).
    """
    header, c, _ = read_recording(recording)
    rng = np.random.default_rng(seed)
    ts = _typestore(kind)
    T = ts.types
    Time, Hdr = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    V3, Q = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    Tr, TS = T["geometry_msgs/msg/Transform"], T["geometry_msgs/msg/TransformStamped"]
    TFM = T["tf2_msgs/msg/TFMessage"]
    Pose, P3, PS = T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/PoseStamped"]
    JS = T["sensor_msgs/msg/JointState"]
    F64, Bool = T["std_msgs/msg/Float64"], T["std_msgs/msg/Bool"]
    ros1 = kind == "ros1"

    def header_of(ns, frame):
        st = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        return Hdr(seq=0, stamp=st, frame_id=frame) if ros1 else Hdr(stamp=st, frame_id=frame)

    def stamped(ns, parent, child, p, q):
        return TS(header=header_of(ns, parent), child_frame_id=child,
                  transform=Tr(translation=V3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                               rotation=Q(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))))

    end = float(c.t[-1]) if until is None else min(float(c.t[-1]), until)
    ticks = c.t[c.t <= end + 1e-9].copy() if rate_hz is None else np.arange(0.0, end + 1e-9, 1.0 / rate_hz)
    # each tracked frame's stamps jittered on their own; the grips' too
    frames = {"vr_hand_l": ("vr_origin", "hand", 0), "/vr_hand_r": ("vr_origin", "hand", 1)}
    ids = [o.id for o in header.objects]
    for k, oid in enumerate(ids):
        if oid != pose_topic_part:
            frames[f"tracker_{oid}"] = ("world", "obj", k)
    n = len(ticks)
    origin_inv = _inverse(*ORIGIN_IN_WORLD)

    def in_parent(parent, p, q):          # table-frame poses (n, 3)/(n, 4) into the parent's frame
        tp, tq = np.tile(TABLE_IN_WORLD[0], (len(p), 1)), np.tile(TABLE_IN_WORLD[1], (len(p), 1))
        wp, wq = tp + quat_rotate(tq, p), quat_multiply(tq, q)
        if parent == "world":
            return wp, wq
        op, oq = np.tile(origin_inv[0], (len(p), 1)), np.tile(origin_inv[1], (len(p), 1))
        return op + quat_rotate(oq, wp), quat_multiply(oq, wq)

    series = {}
    for child, (parent, what, k) in list(frames.items()) + (
            [(f"/tracker/{pose_topic_part}/pose", ("vr_origin", "obj", ids.index(pose_topic_part)))]
            if pose_topic_part else []):
        stamps = ticks + rng.uniform(-jitter, jitter, n)
        stamps[0] = max(stamps[0], 0.0)
        pos = c.hand_pos[:, k] if what == "hand" else c.obj_pos[:, k]
        quat = c.hand_quat[:, k] if what == "hand" else c.obj_quat[:, k]
        p, q = _sample(c.t, pos, quat, np.clip(stamps, c.t[0], c.t[-1]))
        series[child] = (parent, BASE_NS + np.rint(stamps * 1e9).astype(np.int64), *in_parent(parent, p, q))
    grip_stamps = {h: ticks + rng.uniform(-jitter, jitter, n) for h in (0, 1)}

    def grip_at(h, times):
        i = np.clip(np.searchsorted(c.t, times, side="right") - 1, 0, len(c.t) - 1)
        return c.grip[i, h]

    out = Path(out)
    if ros1:
        from rosbags.rosbag1 import Writer
        path = out.with_suffix(".bag")
        writer = Writer(path)
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer
        path = out
        writer = Writer(path, version=9,
                        storage_plugin=StoragePlugin.SQLITE3 if kind == "sqlite3" else StoragePlugin.MCAP)
    serialise = ts.serialize_ros1 if ros1 else ts.serialize_cdr
    right_type = F64 if right_grip == "float64" else Bool
    with writer:
        conns = {"/tf": writer.add_connection("/tf", TFM.__msgtype__, typestore=ts),
                 "/tf_static": writer.add_connection("/tf_static", TFM.__msgtype__, typestore=ts),
                 "/vr/left/joint_states": writer.add_connection("/vr/left/joint_states", JS.__msgtype__, typestore=ts),
                 "/vr/right/grip": writer.add_connection("/vr/right/grip", right_type.__msgtype__, typestore=ts)}
        if pose_topic_part:
            topic = f"/tracker/{pose_topic_part}/pose"
            conns[topic] = writer.add_connection(topic, PS.__msgtype__, typestore=ts)

        def write(topic, bag_ns, msg):
            if edit is not None:
                msg = edit(topic, bag_ns, msg)
                if msg is None:
                    return
            writer.write(conns[topic], int(bag_ns), serialise(msg, msg.__msgtype__))

        static = TFM(transforms=[stamped(BASE_NS, "world", "table", *TABLE_IN_WORLD),
                                 stamped(BASE_NS, "/world", "vr_origin", *ORIGIN_IN_WORLD)])
        write("/tf_static", BASE_NS - 1_000_000, static)
        lat = int(latency * 1e9)
        for j in range(n):
            bag_ns = BASE_NS + int(round(ticks[j] * 1e9)) + lat
            trs = [stamped(int(s[1][j]), s[0], child, s[2][j], s[3][j])
                   for child, s in series.items() if not child.startswith("/tracker/")]
            write("/tf", bag_ns, TFM(transforms=trs))
            if pose_topic_part:
                topic = f"/tracker/{pose_topic_part}/pose"
                parent, st, p, q = series[topic]
                write(topic, bag_ns, PS(header=header_of(int(st[j]), parent),
                                        pose=Pose(position=P3(x=float(p[j][0]), y=float(p[j][1]), z=float(p[j][2])),
                                                  orientation=Q(x=float(q[j][0]), y=float(q[j][1]),
                                                                z=float(q[j][2]), w=float(q[j][3])))))
            gl = grip_at(0, grip_stamps[0][j:j + 1])[0]
            gl_ns = BASE_NS + int(round(grip_stamps[0][j] * 1e9))
            write("/vr/left/joint_states", bag_ns, JS(
                header=header_of(gl_ns, ""), name=["thumb", "trigger"],
                position=np.array([0.1, 0.8 * gl + 0.02]), velocity=np.zeros(0), effort=np.zeros(0)))
            gr = grip_at(1, np.array([ticks[j]]))[0]
            write("/vr/right/grip", bag_ns, F64(data=float(gr)) if right_grip == "float64" else Bool(data=bool(gr)))
    return path


def fixed_rate(recording, out: Path, rate_hz: float = 90.0) -> Path:
    """``recording`` on a fixed clock of ``rate_hz``: each frame's poses sampled from it (positions
    linear, rotations slerp), the grips and truth as they are at that time; the fields the bag does not
    carry (``held``, ``contacts``, ``connectable``, ``events``) left out. The simulator's frames come at
    uneven times, as a VR application's do; an import writes a fixed clock."""
    from vrdemo.sim.recorder import write_recording
    import gzip
    import json
    header, c, _ = read_recording(recording)
    with gzip.open(recording, "rt", encoding="utf-8") as f:
        head = json.loads(f.readline())
    times = np.arange(0.0, float(c.t[-1]) + 1e-9, 1.0 / rate_hz)
    last = np.clip(np.searchsorted(c.t, times + 1e-9, side="right") - 1, 0, len(c.t) - 1)
    hp = [_sample(c.t, c.hand_pos[:, h], c.hand_quat[:, h], times) for h in range(len(header.hands))]
    op = [_sample(c.t, c.obj_pos[:, o], c.obj_quat[:, o], times) for o in range(len(header.objects))]
    frames = []
    for k, t in enumerate(times):
        f = {"t": float(t),
             "hands": {h: {"pos": hp[i][0][k], "quat": hp[i][1][k], "grip": int(c.grip[last[k], i])}
                       for i, h in enumerate(header.hands)},
             "objects": {o.id: {"pos": op[i][0][k], "quat": op[i][1][k]} for i, o in enumerate(header.objects)}}
        if c.truth[last[k]] is not None:
            f["truth"] = c.truth[last[k]]
        frames.append(f)
    head["rate_hz"] = rate_hz
    return write_recording(out, head, frames)
