"""Poses for a plan's goals: read from a recording at chosen frames, expressed in a part's frame, summarised.

A pose is a position (metres) and a unit quaternion ``[x, y, z, w]``, in the
recording's right-handed z-up axes (the reader converts). A plan's goals
give poses in the parts' own frames (a grasp in the object's frame, a
joined part in the frame of the part it joins), so they hold wherever the
parts lie; a put-down's pose is in the world (the table's) frame.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from ..geometry import mean_pose, quat_conj_rotate, quat_multiply, quat_normalise

__all__ = ["Pose", "FramePoses", "relative_pose", "read_poses", "pose_spread"]


@dataclass(frozen=True)
class Pose:
    """A position ``(x, y, z)`` in metres and a unit quaternion ``(x, y, z, w)`` with ``w >= 0``."""
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]

    @classmethod
    def of(cls, pos, quat) -> "Pose":
        """A pose from arrays; the quaternion normalised, its sign chosen so that ``w >= 0``."""
        q = quat_normalise(np.asarray(quat, dtype=float))
        if q[3] < 0:
            q = -q
        return cls(tuple(round(float(v), 6) + 0.0 for v in pos), tuple(round(float(v), 6) + 0.0 for v in q))

    def to_dict(self) -> dict:
        """``{"position": [x, y, z], "quaternion": [x, y, z, w]}``."""
        return {"position": list(self.position), "quaternion": list(self.quaternion)}


@dataclass(frozen=True)
class FramePoses:
    """The hands' and objects' world poses in one frame: ``name -> (position, quaternion)`` arrays."""
    hands: dict
    objects: dict


def relative_pose(ref_pos, ref_quat, pos, quat) -> Pose:
    """The pose ``(pos, quat)`` seen from the frame ``(ref_pos, ref_quat)``: ``ref^-1 * pose``.

    >>> relative_pose([1, 0, 0], [0, 0, 0.7071068, 0.7071068], [1, 1, 0], [0, 0, 0, 1]).position
    (1.0, 0.0, 0.0)
    """
    ref_pos, ref_quat = np.asarray(ref_pos, float), np.asarray(ref_quat, float)
    p = quat_conj_rotate(ref_quat, np.asarray(pos, float) - ref_pos)
    conj = np.concatenate([-ref_quat[:3], ref_quat[3:]])
    return Pose.of(p, quat_multiply(conj, np.asarray(quat, float)))


def read_poses(path, frames: Iterable[int], *, allow_truncated: bool = False,
               skip_bad_frames: bool = False) -> dict[int, FramePoses]:
    """The hands' and objects' poses at ``frames`` (indices of the frames delivered, 0-based).

    Streams the recording chunk by chunk through the reader and keeps only the
    frames asked for. Frames past the end are left out.
    """
    from ..recording import open_recording

    want = sorted(set(int(f) for f in frames))
    out: dict[int, FramePoses] = {}
    if not want:
        return out
    rec = open_recording(path, allow_truncated=allow_truncated, skip_bad_frames=skip_bad_frames)
    hands = list(rec.header.hands)
    objects = [o.id for o in rec.header.objects]
    base, k = 0, 0
    for c in rec.chunks():
        n = len(c)
        while k < len(want) and want[k] < base + n:
            i = want[k] - base
            out[want[k]] = FramePoses(
                {h: (c.hand_pos[i, j].copy(), c.hand_quat[i, j].copy()) for j, h in enumerate(hands)},
                {o: (c.obj_pos[i, j].copy(), c.obj_quat[i, j].copy()) for j, o in enumerate(objects)})
            k += 1
        base += n
        if k == len(want):
            break
    return out


def pose_spread(poses: Sequence[Pose]) -> dict:
    """How far poses of one goal lie apart: the mean pose and the largest distance and angle from it.

    Returns ``{"mean": pose dict, "position_m": float, "angle_deg": float,
    "samples": n}``; quaternions are averaged with their signs aligned to
    the first.

    >>> s = pose_spread([Pose((0, 0, 0), (0, 0, 0, 1)), Pose((0.02, 0, 0), (0, 0, 0, 1))])
    >>> s["mean"]["position"], s["position_m"], s["angle_deg"]
    ([0.01, 0.0, 0.0], 0.01, 0.0)
    """
    P = np.array([p.position for p in poses], float)
    Q = np.array([p.quaternion for p in poses], float)
    mp, mq = mean_pose(P, Q)
    mean = Pose.of(mp, mq)
    dots = np.clip(np.abs(Q @ np.asarray(mean.quaternion)), 0.0, 1.0)
    return {"mean": mean.to_dict(), "position_m": round(float(np.linalg.norm(P - mp, axis=1).max()), 6),
            "angle_deg": round(float(np.degrees(2 * np.arccos(dots)).max()), 4), "samples": len(poses)}
