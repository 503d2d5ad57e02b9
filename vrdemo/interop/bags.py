"""ROS bags into recordings: poses from /tf, /tf_static and PoseStamped topics, grips from their topics.

Two layers, a thin reader over a pure parser (as networkx's readers are):

* :func:`frames_from_messages` takes a map (:class:`~.rig.Rig`), the bag's
  topics and its messages -- ``(topic, message type, the bag's time in ns,
  the deserialised message)``, any objects with the ROS messages' fields --
  and returns the recording as arrays (:class:`Imported`). It touches no file.
* :func:`read_bag` opens a ROS 1 bag, or a ROS 2 bag in sqlite3 or MCAP
  storage, with rosbags (pure Python, no ROS; https://ternaris.gitlab.io/rosbags/)
  and feeds it the messages of the topics the map needs;
  :func:`write_imported` writes the recording (format v1) atomically, and
  :func:`import_bag` does both.

The rules (docs/interop.md says them to the user):

* Axes: ROS is right-handed, x forward, y left, z up (REP 103,
  https://www.ros.org/reps/rep-0103.html), as the recording format's z-up
  axes are, so no axis is converted; every pose is expressed in the map's
  table frame, through the tf tree (static edges from /tf_static, moving ones
  from /tf; a PoseStamped pose is in its header's frame).
* Time: a message's time is its header stamp (TF, PoseStamped, JointState);
  std_msgs values have no header, and a stamp of zero means none was set: then
  it is the bag's time of the message. A frame's or topic's times must not go
  back; equal stamps keep the last message.
* Resampling: to the map's ``rate_hz`` from the first time every tracked frame
  has a pose to the last; positions linear, rotations slerp between the two
  messages around each time; a grip's change lands on the frame nearest to its
  time (a frame's grip is the value in force half a frame after it; open before
  the first message). Two messages of a tracked frame more than
  ``max_gap`` apart are an error naming the frame and the time, and so is a
  tracked frame whose poses begin more than ``max_gap`` after another's, or
  end more than ``max_gap`` before (it would cut the recording short); a grip
  topic without a message is an error too.
* Left out: ``held``, ``contacts``, ``connectable`` and ``events``; the
  reasoner derives them (docs/recording-format.md).

>>> from types import SimpleNamespace as N
>>> from vrdemo.interop.rig import parse_rig
>>> rig = parse_rig({"scene": "truss_small", "table_frame": "table", "rate_hz": 10,
...                  "hands": {"left": {"frame": "hand", "grip": "/grip"}}}, "rig.yaml")
>>> def tf(t, x):
...     stamp = N(sec=t // 10**9, nanosec=t % 10**9)
...     tr = N(translation=N(x=x, y=0.0, z=1.0), rotation=N(x=0.0, y=0.0, z=0.0, w=1.0))
...     return N(transforms=[N(header=N(stamp=stamp, frame_id="table"), child_frame_id="hand", transform=tr)])
>>> msgs = [("/tf", "tf2_msgs/msg/TFMessage", t, tf(t, t / 1e9)) for t in range(0, 400_000_000, 50_000_000)]
>>> msgs.insert(4, ("/grip", "std_msgs/msg/Bool", 170_000_000, N(data=True)))   # lands on the frame at 0.2 s
>>> imp = frames_from_messages(rig, {"/tf": "tf2_msgs/msg/TFMessage", "/grip": "std_msgs/msg/Bool"}, msgs)
>>> imp.t.tolist(), imp.hand_pos[:, 0, 0].round(3).tolist(), imp.grip[:, 0].tolist()
([0.0, 0.1, 0.2, 0.3], [0.0, 0.1, 0.2, 0.3], [0, 0, 1, 1])
"""
from __future__ import annotations

import gzip
import math
from array import array
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from vrdemo.reasoner.errors import VrdemoError
from vrdemo.reasoner.geometry import quat_conj_rotate, quat_multiply, quat_rotate

from .rig import Rig

__all__ = ["BagError", "Imported", "frames_from_messages", "read_bag", "write_imported", "import_bag",
           "bag_topics", "needed_topics", "slerp", "TF_TYPES", "POSE_TYPE", "GRIP_TYPES"]

#: Message types (as rosbags names them) that carry tf transforms: tf2's, and ROS 1's older tf.
TF_TYPES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")
POSE_TYPE = "geometry_msgs/msg/PoseStamped"
JOINTS_TYPE = "sensor_msgs/msg/JointState"
FLOAT_TYPES = ("std_msgs/msg/Float32", "std_msgs/msg/Float64")
BOOL_TYPE = "std_msgs/msg/Bool"
GRIP_TYPES = (JOINTS_TYPE, *FLOAT_TYPES, BOOL_TYPE)
TF, TF_STATIC = "/tf", "/tf_static"
NS = 1_000_000_000
#: Digits kept of positions, rotations and times (as vrdemo record writes them).
PRECISION = 6


class BagError(VrdemoError, ValueError):
    """A bag that cannot be imported with its map; the message is one line naming the bag and what."""


@dataclass
class Imported:
    """A recording imported from a bag: its header (format v1) and its frames as arrays.

    ``t`` (n,) seconds since the first frame; ``hand_pos`` (n, H, 3) and
    ``hand_quat`` (n, H, 4) in the header's hand order, ``grip`` (n, H) 0 or 1;
    ``obj_pos`` (n, O, 3), ``obj_quat`` (n, O, 4) in the header's object order.
    ``start_stamp``: the bag time (ns) of t = 0; ``messages``: messages read.
    """
    header: dict
    t: np.ndarray
    hand_pos: np.ndarray
    hand_quat: np.ndarray
    grip: np.ndarray
    obj_pos: np.ndarray
    obj_quat: np.ndarray
    start_stamp: int = 0
    messages: int = 0

    @property
    def frames(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0


# --------------------------------------------------------------------------- names and times

def normal_type(msgtype: str) -> str:
    """``pkg/Type`` (ROS 1's spelling) as ``pkg/msg/Type`` (rosbags' and ROS 2's).

    >>> normal_type("std_msgs/Bool"), normal_type("std_msgs/msg/Bool")
    ('std_msgs/msg/Bool', 'std_msgs/msg/Bool')
    """
    parts = msgtype.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else msgtype


def _frame(name: str) -> str:
    """A tf frame's name as tf2 reads it: without leading slashes (ROS 1's ``/world`` is ``world``)."""
    return name.lstrip("/")


def _listed(names, most: int = 8) -> str:
    names = sorted(names)
    if not names:
        return "none"
    return ", ".join(names[:most]) + (f" and {len(names) - most} more" if len(names) > most else "")


class _Clock:
    """Says a bag time (ns) as its stamp in seconds and how far into the bag it is."""

    def __init__(self, first: int):
        self.first = first

    def __call__(self, t_ns: int) -> str:
        return f"stamp {t_ns / NS:.6f} s ({(t_ns - self.first) / NS:.3f} s into the bag)"


# --------------------------------------------------------------------------- topics

def needed_topics(rig: Rig) -> tuple[str, ...]:
    """The topics an import reads: /tf, /tf_static, the map's PoseStamped and grip topics."""
    out = [TF, TF_STATIC, *rig.pose_topics, *(h.grip.topic for h in rig.hands)]
    return tuple(dict.fromkeys(out))


def _check_topics(rig: Rig, topics: dict, name: str) -> None:
    """Refuse a map whose topics the bag lacks, or has with the wrong message type, before reading."""
    have = {t: normal_type(m) for t, m in topics.items()}
    for topic in (TF, TF_STATIC):
        if topic in have and have[topic] not in TF_TYPES:
            raise BagError(f"{name}: {topic} carries {have[topic]}, not tf2_msgs/TFMessage")
    for s in rig.pose_sources:
        if s.topic:
            if s.topic not in have:
                raise BagError(f"{name}: no topic {s.topic} ({s.entry}.topic of {rig.path}); "
                               f"the bag's topics: {_listed(have)}")
            if have[s.topic] != POSE_TYPE:
                raise BagError(f"{name}: {s.topic} ({s.entry}.topic of {rig.path}) carries {have[s.topic]}, "
                               f"not geometry_msgs/PoseStamped")
    for h in rig.hands:
        g = h.grip
        if g.topic not in have:
            raise BagError(f"{name}: no grip topic {g.topic} ({g.entry}.topic of {rig.path}); "
                           f"the bag's topics: {_listed(have)}")
        if have[g.topic] not in GRIP_TYPES:
            raise BagError(f"{name}: grip topic {g.topic} ({g.entry}.topic of {rig.path}) carries "
                           f"{have[g.topic]}; a grip is sensor_msgs/JointState, std_msgs/Float32, "
                           f"std_msgs/Float64 or std_msgs/Bool")


# --------------------------------------------------------------------------- collecting messages

class _Collector:
    """The messages' values, kept as lists while the bag is read (one pass, in the bag's order)."""

    def __init__(self, rig: Rig, topics: dict, name: str):
        self.rig, self.name = rig, name
        # compact columns (array), not lists of floats: an hour of 22 frames at 90 Hz is 50 million numbers
        self.dynamic: dict = {}          # child frame -> [parent as written, stamps, 7 values each]
        self.static: dict = {}           # child frame -> (parent, 7 values)
        self.poses: dict = {}            # PoseStamped topic -> [frame as written, stamps, values]
        self.grips: dict = {}            # grip topic -> [stamps, closed 0/1]
        self.first: int | None = None    # the bag's time of the first message read, ns
        self.last: int | None = None
        self.count = 0
        self.handlers: dict = {TF: self._tf, TF_STATIC: self._tf_static}
        for s in rig.pose_sources:
            if s.topic:
                self.handlers[s.topic] = self._pose
        for h in rig.hands:
            kind = normal_type(topics.get(h.grip.topic, ""))
            self.grips[h.grip.topic] = [array("q"), array("b")]
            self.handlers[h.grip.topic] = (self._joints(h.grip) if kind == JOINTS_TYPE else
                                           self._bool if kind == BOOL_TYPE else self._float(h.grip))

    def add(self, topic: str, t_ns: int, msg) -> None:
        handler = self.handlers.get(topic)
        if handler is None:
            return
        if self.first is None:
            self.first = t_ns
        self.last = t_ns
        self.count += 1
        handler(topic, t_ns, msg)

    def _tf(self, topic, t_ns, msg):
        dynamic = self.dynamic
        for tr in msg.transforms:
            child = tr.child_frame_id
            s = dynamic.get(child)
            if s is None:
                s = dynamic[child] = [tr.header.frame_id, array("q"), array("d")]
            elif tr.header.frame_id != s[0]:
                raise BagError(f"{self.name}: /tf: frame {_frame(child)} has two parents, "
                               f"{_frame(s[0])} and {_frame(tr.header.frame_id)} "
                               f"(at {_Clock(self.first)(t_ns)})")
            st = tr.header.stamp
            stamp = st.sec * NS + st.nanosec
            s[1].append(stamp if stamp else t_ns)
            v, r = tr.transform.translation, tr.transform.rotation
            s[2].extend((v.x, v.y, v.z, r.x, r.y, r.z, r.w))

    def _tf_static(self, topic, t_ns, msg):
        for tr in msg.transforms:
            v, r = tr.transform.translation, tr.transform.rotation
            self.static[tr.child_frame_id] = (tr.header.frame_id, (v.x, v.y, v.z, r.x, r.y, r.z, r.w))

    def _pose(self, topic, t_ns, msg):
        s = self.poses.get(topic)
        h = msg.header
        if s is None:
            s = self.poses[topic] = [h.frame_id, array("q"), array("d")]
        elif h.frame_id != s[0]:
            raise BagError(f"{self.name}: {topic}: its poses change frame, from {_frame(s[0])} to "
                           f"{_frame(h.frame_id)} (at {_Clock(self.first)(t_ns)})")
        stamp = h.stamp.sec * NS + h.stamp.nanosec
        s[1].append(stamp if stamp else t_ns)
        p, q = msg.pose.position, msg.pose.orientation
        s[2].extend((p.x, p.y, p.z, q.x, q.y, q.z, q.w))

    def _joints(self, grip):
        state = {"names": None, "index": -1}

        def handle(topic, t_ns, msg):
            names = list(msg.name)
            if names != state["names"]:
                state["names"] = names
                if grip.joint:
                    if grip.joint not in names:
                        raise BagError(f"{self.name}: {topic}: no joint {grip.joint} ({grip.entry}.joint of "
                                       f"{self.rig.path}); its joints: {_listed(names)}")
                    state["index"] = names.index(grip.joint)
                elif len(names) == 1:
                    state["index"] = 0
                else:
                    raise BagError(f"{self.name}: {topic}: {len(names)} joints ({_listed(names)}); say which "
                                   f"is the grip with {grip.entry}.joint in {self.rig.path}")
            pos = msg.position
            if len(pos) <= state["index"]:
                raise BagError(f"{self.name}: {topic}: a message without a position for joint "
                               f"{names[state['index']]} (at {_Clock(self.first)(t_ns)})")
            st = msg.header.stamp
            stamp = st.sec * NS + st.nanosec
            s = self.grips[topic]
            s[0].append(stamp if stamp else t_ns)
            s[1].append(1 if float(pos[state["index"]]) > grip.threshold else 0)
        return handle

    def _float(self, grip):
        def handle(topic, t_ns, msg):
            s = self.grips[topic]
            s[0].append(t_ns)
            s[1].append(1 if float(msg.data) > grip.threshold else 0)
        return handle

    def _bool(self, topic, t_ns, msg):
        s = self.grips[topic]
        s[0].append(t_ns)
        s[1].append(1 if msg.data else 0)


# --------------------------------------------------------------------------- resampling

def slerp(q0: np.ndarray, q1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Spherical linear interpolation between unit quaternions ``q0`` and ``q1`` (n, 4) by ``u`` (n,)
    in [0, 1], along the shorter arc (q and -q are one rotation); unit quaternions out.

    >>> q = slerp(np.array([[0, 0, 0, 1.0]]), np.array([[0, 0, 1.0, 0]]), np.array([0.5]))
    >>> np.round(q, 6).tolist()
    [[0.0, 0.0, 0.707107, 0.707107]]
    """
    d = np.einsum("ij,ij->i", q0, q1)
    q1 = np.where((d < 0)[:, None], -q1, q1)
    d = np.clip(np.abs(d), 0.0, 1.0)
    theta = np.arccos(d)
    s = np.sin(theta)
    near = s < 1e-9                             # (almost) the same rotation: linear is exact enough
    safe = np.where(near, 1.0, s)
    w0 = np.where(near, 1.0 - u, np.sin((1.0 - u) * theta) / safe)
    w1 = np.where(near, u, np.sin(u * theta) / safe)
    q = w0[:, None] * q0 + w1[:, None] * q1
    return q / np.linalg.norm(q, axis=1, keepdims=True)


class _Series:
    """One moving edge of the tf tree (or a PoseStamped topic): stamps (ns) and poses, checked."""

    def __init__(self, what: str, where: str, stamps: list, values: list, name: str, clock: _Clock,
                 max_gap: float):
        t = np.frombuffer(stamps, dtype=np.int64) if isinstance(stamps, array) else np.asarray(stamps, np.int64)
        v = (np.frombuffer(values, dtype=float) if isinstance(values, array) else np.asarray(values, float))
        v = v.reshape(-1, 7)
        back = np.flatnonzero(np.diff(t) < 0)
        if len(back):
            i = int(back[0]) + 1
            raise BagError(f"{name}: {where}: {what}: time goes back: {clock(int(t[i]))} comes after "
                           f"{clock(int(t[i - 1]))}")
        keep = np.append(np.diff(t) != 0, True)        # equal stamps: the last message counts
        if not keep.all():
            t, v = t[keep], v[keep]
        bad = np.flatnonzero(~np.isfinite(v).all(axis=1))
        if len(bad):
            raise BagError(f"{name}: {where}: {what}: a pose that is not finite at {clock(int(t[bad[0]]))}")
        norm = np.linalg.norm(v[:, 3:], axis=1)
        bad = np.flatnonzero(norm < 1e-6)
        if len(bad):
            raise BagError(f"{name}: {where}: {what}: a zero quaternion at {clock(int(t[bad[0]]))}")
        v[:, 3:] /= norm[:, None]
        gaps = np.flatnonzero(np.diff(t) > round(max_gap * NS))
        if len(gaps):
            i = int(gaps[0])
            raise BagError(f"{name}: {what}: no pose for {(t[i + 1] - t[i]) / NS:.3f} s after "
                           f"{clock(int(t[i]))}, longer than max_gap ({max_gap:g} s); raise max_gap in the "
                           f"map to interpolate across it")
        self.what, self.t, self.v = what, t, v

    def at(self, grid_ns: np.ndarray):
        """Positions (n, 3) linear and rotations (n, 4) slerp between the messages around each time."""
        t, v = self.t, self.v
        if len(t) == 1:
            return np.repeat(v[:, :3], len(grid_ns), 0), np.repeat(v[:, 3:], len(grid_ns), 0)
        i = np.clip(np.searchsorted(t, grid_ns, side="right") - 1, 0, len(t) - 2)
        u = np.clip((grid_ns - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)
        a, b = v[i], v[i + 1]
        return a[:, :3] + (b[:, :3] - a[:, :3]) * u[:, None], slerp(a[:, 3:], b[:, 3:], u)


def _compose(parent, child):
    """``parent`` then ``child`` (each positions (n, 3), rotations (n, 4)): the child's pose in the
    parent's parent."""
    (pp, pq), (cp, cq) = parent, child
    return pp + quat_rotate(pq, cp), quat_multiply(pq, cq)


def _continuous(q: np.ndarray) -> np.ndarray:
    """Rotations (n, 4) with each sign chosen to be nearest the one before (q and -q are one rotation)."""
    if len(q) < 2:
        return q
    flip = np.einsum("ij,ij->i", q[1:], q[:-1]) < 0
    sign = np.concatenate([[1.0], np.cumprod(np.where(flip, -1.0, 1.0))])
    return q * sign[:, None]


class _Tree:
    """The tf tree of a bag: each frame's parent and the edge's pose (constant, or a series)."""

    def __init__(self, col: _Collector, rig: Rig, name: str, clock: _Clock):
        self.rig, self.name, self.clock = rig, name, clock
        self.parent: dict = {}
        self.edge: dict = {}             # child -> ("static", values) or ("moving", stamps, values, where)
        for child, (parent, values) in col.static.items():
            c = _frame(child)
            self.parent[c] = _frame(parent)
            self.edge[c] = ("static", values)
        for child, (parent, stamps, values) in col.dynamic.items():
            c = _frame(child)
            if c in self.edge:
                raise BagError(f"{name}: frame {c} is in both /tf and /tf_static; a frame is moving "
                               f"or still, not both")
            self.parent[c] = _frame(parent)
            self.edge[c] = ("moving", stamps, values, TF)
        for topic, (frame, stamps, values) in col.poses.items():
            self.parent[topic] = _frame(frame)           # a topic's name starts with /: no frame's does
            self.edge[topic] = ("moving", stamps, values, topic)
        self.frames = set(self.parent) | set(self.parent.values())
        self._series: dict = {}
        col.dynamic, col.poses = {}, {}              # the columns are the tree's now (freed by release)

    def release(self, children) -> None:
        """Forget the samples of these edges (each is used by no later pose)."""
        for c in children:
            self._series.pop(c, None)
            e = self.edge.get(c)
            if e is not None and e[0] == "moving":
                self.edge[c] = ("released",)

    def chain(self, frame: str, entry: str) -> list[str]:
        """``frame`` and its ancestors up to the root of its tree."""
        if frame.startswith("/") and frame not in self.parent:
            raise BagError(f"{self.name}: {frame} ({entry}.topic of {self.rig.path}) has no message")
        if frame not in self.frames:
            seen = _listed(f for f in self.frames if not f.startswith("/"))
            raise BagError(f"{self.name}: frame {frame} ({entry} of {self.rig.path}) never appears in "
                           f"/tf or /tf_static (frames seen: {seen})")
        out = [frame]
        while out[-1] in self.parent:
            nxt = self.parent[out[-1]]
            if nxt in out:
                raise BagError(f"{self.name}: the tf tree has a loop through frame {nxt}")
            out.append(nxt)
        return out

    def series(self, child: str) -> _Series | None:
        """The checked series of a moving edge (None for a still one)."""
        e = self.edge[child]
        if e[0] == "static":
            return None
        if child not in self._series:
            what = f"topic {child}" if child.startswith("/") else f"frame {child}"
            self._series[child] = _Series(what, e[3], e[1], e[2], self.name, self.clock, self.rig.max_gap)
        return self._series[child]

    def path(self, frame: str, entry: str) -> tuple[list[str], list[str]]:
        """The edges (children) from ``frame`` up to the ancestor it shares with the table's frame, and
        from the table's frame up to it."""
        up = self.chain(frame, entry)
        table = self.chain(_frame(self.rig.table_frame), "table_frame")
        common = next((f for f in up if f in set(table)), None)
        if common is None:
            what = f"topic {frame}'s frame {self.parent[frame]}" if frame.startswith("/") else f"frame {frame}"
            raise BagError(f"{self.name}: no tf chain from {what} to the table's frame {self.rig.table_frame} "
                           f"(one is under {up[-1]}, the other under {table[-1]})")
        return up[:up.index(common)], table[:table.index(common)]

    def pose(self, edges: list[str], grid_ns: np.ndarray):
        """The pose of the first edge's child in the last edge's parent, at each time."""
        n = len(grid_ns)
        pos, quat = np.zeros((n, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
        for child in edges:                                 # child first, so each edge goes on the left
            s = self.series(child)
            if s is None:
                v = np.asarray(self.edge[child][1], dtype=float)
                norm = np.linalg.norm(v[3:])
                if not np.isfinite(v).all() or norm < 1e-6:
                    raise BagError(f"{self.name}: /tf_static: frame {child}: a pose that is not finite or "
                                   f"a zero quaternion")
                e = (np.tile(v[:3], (n, 1)), np.tile(v[3:] / norm, (n, 1)))
            else:
                e = s.at(grid_ns)
            pos, quat = _compose(e, (pos, quat))
        return pos, quat


def _grid(tree: _Tree, sources, col: _Collector, rate_hz: float, max_gap: float, name: str,
          clock: _Clock) -> np.ndarray:
    """The frames' times (bag ns): every 1/rate s while every tracked frame has a pose; a tracked frame
    whose poses begin or end more than ``max_gap`` after or before the others' is refused."""
    moving = [s for s in (tree.series(c) for c in sources) if s is not None]
    if moving:
        first = max(moving, key=lambda s: s.t[0])
        last = min(moving, key=lambda s: s.t[-1])
        start, end = int(first.t[0]), int(last.t[-1])
        gap = round(max_gap * NS)
        earliest = min(moving, key=lambda s: s.t[0])
        if start - int(earliest.t[0]) > gap:        # a tracker that starts late would cut the start off
            raise BagError(f"{name}: {first.what}: no pose for the first {(start - int(earliest.t[0])) / NS:.3f} s "
                           f"(its first at {clock(start)}, {earliest.what}'s at {clock(int(earliest.t[0]))}), "
                           f"longer than max_gap ({max_gap:g} s); raise max_gap in the map to start the "
                           f"recording at its first pose")
        latest = max(moving, key=lambda s: s.t[-1])
        if int(latest.t[-1]) - end > gap:           # one that stops early would cut the end off
            raise BagError(f"{name}: {last.what}: no pose for the last {(int(latest.t[-1]) - end) / NS:.3f} s "
                           f"(its last at {clock(end)}, {latest.what}'s at {clock(int(latest.t[-1]))}), "
                           f"longer than max_gap ({max_gap:g} s); raise max_gap in the map to end the "
                           f"recording at its last pose")
        if end < start:
            raise BagError(f"{name}: the tracked frames never all have a pose at once: {last.what} ends at "
                           f"{clock(end)}, before {first.what} begins at {clock(start)}")
    else:                                                   # nothing moves: the bag's span
        start, end = col.first, col.last
    n = int(math.floor((end - start) * rate_hz / NS + 1e-9)) + 1
    return start + np.rint(np.arange(n) * (NS / rate_hz)).astype(np.int64)


def _grip_at(stamps: list, closed: list, grid_ns: np.ndarray, half_ns: int, topic: str, name: str,
             clock: _Clock):
    """A grip at each time: the value in force half a frame (``half_ns``) later, so that each change lands
    on the frame nearest to its time; open (0) before the first message."""
    t = np.asarray(stamps, dtype=np.int64)
    back = np.flatnonzero(np.diff(t) < 0)
    if len(back):
        i = int(back[0]) + 1
        raise BagError(f"{name}: {topic}: time goes back: {clock(int(t[i]))} comes after {clock(int(t[i - 1]))}")
    v = np.asarray(closed, dtype=np.int8)
    if not len(v):
        return np.zeros(len(grid_ns), dtype=np.int8)
    i = np.searchsorted(t, grid_ns + half_ns, side="left") - 1
    return np.where(i >= 0, v[np.maximum(i, 0)], 0).astype(np.int8)


def frames_from_messages(rig: Rig, topics: dict, messages: Iterable, *, name: str = "bag",
                         source: str = "") -> Imported:
    """The recording a bag's messages make with a map.

    ``topics``: the bag's topics and their message types (``{"/tf": "tf2_msgs/msg/TFMessage"}``);
    ``messages``: ``(topic, message type, the bag's time in ns, message)`` in the bag's order, the
    messages as rosbags deserialises them (or any objects with the same fields); ``name`` names
    the bag in errors, ``source`` goes into the header. Raises :class:`BagError`.
    """
    _check_topics(rig, topics, name)
    col = _Collector(rig, topics, name)
    add = col.add
    for topic, _msgtype, t_ns, msg in messages:
        add(topic, t_ns, msg)
    if col.first is None:
        raise BagError(f"{name}: no message on /tf, /tf_static or the map's topics")
    clock = _Clock(col.first)
    tree = _Tree(col, rig, name, clock)
    paths = [tree.path(_frame(s.frame) if s.frame else s.topic, s.entry) for s in rig.pose_sources]
    used = list(dict.fromkeys(c for up, down in paths for c in up + down))
    for h in rig.hands:
        if not len(col.grips[h.grip.topic][0]):
            raise BagError(f"{name}: grip topic {h.grip.topic} ({h.grip.entry}.topic of {rig.path}) has no "
                           f"message in the bag; give the topic the {h.name} grip is published on")
    grid = _grid(tree, used, col, rig.rate_hz, rig.max_gap, name, clock)
    H, O = len(rig.hands), len(rig.parts)
    n = len(grid)
    hand_pos, hand_quat = np.empty((n, H, 3)), np.empty((n, H, 4))
    obj_pos, obj_quat = np.empty((n, O, 3)), np.empty((n, O, 4))
    last_use = {c: i for i, (up, down) in enumerate(paths) for c in up + down}
    for i, (up, down) in enumerate(paths):
        p, q = tree.pose(up, grid)                          # in the shared ancestor
        tp, tq = tree.pose(down, grid)                      # the table, in the same ancestor
        inv = np.concatenate([-tq[:, :3], tq[:, 3:]], axis=1)
        pos, quat = (hand_pos, hand_quat) if i < H else (obj_pos, obj_quat)
        pos[:, i % H if i < H else i - H] = quat_conj_rotate(tq, p - tp)
        quat[:, i % H if i < H else i - H] = _continuous(quat_multiply(inv, q))
        tree.release(c for c in up + down if last_use[c] == i)     # an hour's samples: free them as we go
    half = int(round(NS / rig.rate_hz / 2))
    grip = np.stack([_grip_at(*col.grips[h.grip.topic], grid, half, h.grip.topic, name, clock)
                     for h in rig.hands], axis=1)
    start = int(grid[0])
    src = (f"{source}; " if source else "") + f"bag time {start / NS:.9f} s is t = 0"
    header = rig.header(src if not rig.source else f"{rig.source}; {src}")
    return Imported(header, (grid - start) / NS, hand_pos, hand_quat, grip, obj_pos, obj_quat, start, col.count)


# --------------------------------------------------------------------------- the file's side

def _open_reader(path):
    """An open rosbags AnyReader of ``path``, or a :class:`BagError` saying what the path is not."""
    p = Path(path)
    if not p.exists():
        raise BagError(f"{path}: no such file or folder")
    if p.is_dir():
        if not (p / "metadata.yaml").is_file():
            raise BagError(f"{path}: a folder without metadata.yaml, so not a ROS 2 bag")
    elif p.suffix not in (".bag", ".mcap", ".db3"):
        raise BagError(f"{path}: not a bag; give a ROS 1 .bag file, a ROS 2 bag folder, or a ROS 2 bag's "
                       f".mcap or .db3 file")
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    ros1 = p.suffix == ".bag" and not p.is_dir()
    reader = AnyReader([p], default_typestore=get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE))
    try:
        reader.open()
    except Exception as e:  # noqa: BLE001 - rosbags' errors differ by format; each is said in one line
        raise BagError(f"{path}: cannot read it as a ROS {1 if ros1 else 2} bag ({_first_line(e)})") from None
    return reader


def _first_line(e: Exception) -> str:
    text = str(e).strip().splitlines()
    return text[0].rstrip(".") if text else "read error"


def bag_topics(path) -> dict:
    """A bag's topics and their message types."""
    reader = _open_reader(path)
    try:
        return {t: info.msgtype or "" for t, info in reader.topics.items()}
    finally:
        reader.close()


def read_bag(path, rig: Rig, *, progress: Callable[[int], None] | None = None) -> Imported:
    """Import a bag with a map (:func:`frames_from_messages` over the messages rosbags reads);
    ``progress`` is called with the number of messages read, now and then."""
    reader = _open_reader(path)
    try:
        topics = {t: info.msgtype or "" for t, info in reader.topics.items()}
        wanted = set(needed_topics(rig))
        conns = [c for c in reader.connections if c.topic in wanted]

        def messages():
            deserialise = reader.deserialize
            done = 0
            it = reader.messages(connections=conns) if conns else iter(())
            while True:
                try:
                    item = next(it, None)
                    if item is None:
                        return
                    con, t_ns, raw = item
                    msg = deserialise(raw, con.msgtype)
                except BagError:
                    raise
                except Exception as e:  # noqa: BLE001 - a broken bag, in rosbags' words: one line
                    raise BagError(f"{path}: cannot read message {done + 1:,} ({_first_line(e)})") from None
                done += 1
                if progress is not None and not done % 20_000:
                    progress(done)
                yield con.topic, con.msgtype, t_ns, msg

        imported = frames_from_messages(rig, topics, messages(), name=str(path),
                                        source=f"vrdemo import of {Path(path).name}")
        if progress is not None:
            progress(imported.messages)
        return imported
    finally:
        reader.close()


def _rounded(a: np.ndarray) -> np.ndarray:
    """``a`` in units of the last digit kept (:data:`PRECISION`), as integers in floats."""
    return np.rint(a * 10.0 ** PRECISION)


def _decimal(q: np.ndarray) -> list:
    """Numbers rounded by :func:`_rounded` as floats that print with at most :data:`PRECISION` digits
    (no negative zero), in nested lists."""
    return (q / 10.0 ** PRECISION + 0.0).tolist()


def _vector(v) -> str:
    return "[" + ",".join(map(repr, v)) + "]"


def _frame_lines(imp: Imported, block: int = 8192):
    """The frame lines of a recording (JSON, format v1), a block of frames at a time: every part in the
    first frame, then a part only in the frames where its written pose changes (a part left out keeps
    its last pose, so nothing is lost)."""
    import json
    hands = [json.dumps(h) for h in imp.header["hands"]]
    objs = [json.dumps(o["id"]) for o in imp.header["objects"]]
    H = len(hands)
    last = None                                           # the previous block's last written part poses
    for a in range(0, imp.frames, block):
        b = min(a + block, imp.frames)
        qp, qq = _rounded(imp.obj_pos[a:b]), _rounded(imp.obj_quat[a:b])
        moved = np.empty(qp.shape[:2], dtype=bool)
        if last is None:
            moved[0] = True
        else:
            moved[0] = (qp[0] != last[0]).any(axis=1) | (qq[0] != last[1]).any(axis=1)
        moved[1:] = (qp[1:] != qp[:-1]).any(axis=2) | (qq[1:] != qq[:-1]).any(axis=2)
        last = (qp[-1], qq[-1])
        rows, cols = np.nonzero(moved)
        op, oq = _decimal(qp[rows, cols]), _decimal(qq[rows, cols])
        names = [objs[c] for c in cols.tolist()]
        count = np.bincount(rows, minlength=b - a).tolist()
        t = _decimal(_rounded(imp.t[a:b]))
        hp, hq = _decimal(_rounded(imp.hand_pos[a:b])), _decimal(_rounded(imp.hand_quat[a:b]))
        g = imp.grip[a:b].tolist()
        lines, j = [], 0
        for k in range(b - a):
            hs = ",".join(f'{hands[h]}:{{"pos":{_vector(hp[k][h])},"quat":{_vector(hq[k][h])},"grip":{g[k][h]}}}'
                          for h in range(H))
            os_ = ",".join(f'{names[i]}:{{"pos":{_vector(op[i])},"quat":{_vector(oq[i])}}}'
                           for i in range(j, j + count[k]))
            j += count[k]
            lines.append(f'{{"t":{t[k]!r},"hands":{{{hs}}},"objects":{{{os_}}}}}\n')
        yield "".join(lines)


def write_imported(imp: Imported, path) -> Path:
    """Write an imported recording (format v1) to ``path`` atomically: gzip when the name ends in
    ``.gz`` (no time in the gzip header, so the same bag gives the same bytes); returns the path."""
    import json

    from vrdemo.reasoner.atomic import atomic_write
    path = Path(path)
    head = json.dumps(imp.header, separators=(",", ":")) + "\n"
    with atomic_write(path, "wb") as fh:
        out = gzip.GzipFile(filename="", mode="wb", fileobj=fh, mtime=0, compresslevel=6) \
            if path.name.endswith(".gz") else fh
        out.write(head.encode("utf-8"))
        for text in _frame_lines(imp):
            out.write(text.encode("utf-8"))
        if out is not fh:
            out.close()
    return path


def import_bag(path, rig: Rig, out, *, progress: Callable[[int], None] | None = None) -> Imported:
    """Read a bag with a map and write its recording to ``out`` (nothing is written on an error)."""
    imported = read_bag(path, rig, progress=progress)
    write_imported(imported, out)
    return imported
