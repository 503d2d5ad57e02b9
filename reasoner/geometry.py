"""Small rigid-body geometry: quaternions, boxes, the connector test, Unity axes.

Quaternions are ``[x, y, z, w]``. Functions take numpy arrays and broadcast
over leading axes. The simulator uses the quaternion and connector helpers;
the reasoner's per-frame path has compiled equivalents in :mod:`.kernels`,
and ``boxes_overlap`` here is the plain reference the box kernel is tested
against.

Unity's axes (left-handed, y up: x right, y up, z forward, "RUF") map to
the right-handed z-up axes used everywhere else ("FLU") the way Unity's
ROS-TCP-Connector does (docs/recording-format.md): x_flu = z_unity,
y_flu = -x_unity, z_flu = y_unity, and (x, y, z, w)_flu = (z, -x, y, -w)_unity.
The recording reader converts with :func:`unity_to_flu` and
:func:`unity_quat_to_flu`; the simulator's writer with ``inverse=True``:

>>> unity_to_flu([1.0, 2.0, 3.0]).tolist()
[3.0, -1.0, 2.0]
>>> unity_to_flu(unity_to_flu([1.0, 2.0, 3.0]), inverse=True).tolist()
[1.0, 2.0, 3.0]
>>> unity_to_flu([0.1, 0.2, 0.3], extents=True).tolist()
[0.3, 0.1, 0.2]

The connector test is the paper's section 3.2, equations 1 and 2:

>>> import numpy as np
>>> connector_test(np.zeros(3), np.array([0.01, 0, 0]),
...                np.array([0, 0, 1.0]), np.array([0, 0, 1.0]),
...                np.array([0, 1.0, 0]), np.array([0, 1.0, 0]),
...                epsilon_d=0.02, epsilon_cos=0.1)
True
"""
from __future__ import annotations

import numpy as np

__all__ = ["quat_rotate", "quat_conj_rotate", "quat_multiply", "quat_normalise", "mean_pose", "box_distance",
           "connector_world",
           "connector_test", "cosine_distance", "boxes_overlap", "unity_to_flu", "unity_quat_to_flu"]

# FLU component k is Unity component _ORDER[k], negated where listed (and back)
_VEC_ORDER, _VEC_NEG = [2, 0, 1], 1
_VEC_ORDER_INV, _VEC_NEG_INV = [1, 2, 0], 0
_QUAT_ORDER, _QUAT_NEG = [2, 0, 1, 3], [1, 3]
_QUAT_ORDER_INV, _QUAT_NEG_INV = [1, 2, 0, 3], [0, 3]


def unity_to_flu(v, *, inverse: bool = False, extents: bool = False) -> np.ndarray:
    """Positions or direction vectors from Unity's axes to right-handed z-up (FLU).

    Parameters
    ----------
    v : array_like, shape (..., 3)
        Vectors on the last axis (positions, connector axes).
    inverse : bool
        Convert the other way, FLU to Unity: x_unity = -y_flu,
        y_unity = z_flu, z_unity = x_flu.
    extents : bool
        ``v`` holds a box's extents along the axes (lengths): the components
        are reordered but never negated.

    Returns
    -------
    numpy.ndarray
        A new float array of the same shape.
    """
    out = np.asarray(v, dtype=float)[..., _VEC_ORDER_INV if inverse else _VEC_ORDER]
    if not extents:
        out[..., _VEC_NEG_INV if inverse else _VEC_NEG] *= -1
    return out


def unity_quat_to_flu(q, *, inverse: bool = False) -> np.ndarray:
    """Quaternions ``[x, y, z, w]`` from Unity's axes to FLU: ``(z, -x, y, -w)``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
    inverse : bool
        Convert the other way, FLU to Unity: ``(-y, z, x, -w)``.

    Returns
    -------
    numpy.ndarray
        A new float array of the same shape (the same rotation expressed in
        the other axes; unit length is kept).
    """
    out = np.asarray(q, dtype=float)[..., _QUAT_ORDER_INV if inverse else _QUAT_ORDER]
    out[..., _QUAT_NEG_INV if inverse else _QUAT_NEG] *= -1
    return out


def quat_normalise(q: np.ndarray) -> np.ndarray:
    n = np.sqrt(q[..., 0] * q[..., 0] + q[..., 1] * q[..., 1]
                + q[..., 2] * q[..., 2] + q[..., 3] * q[..., 3])
    return q / n[..., None]


def mean_pose(positions, quaternions) -> tuple[np.ndarray, np.ndarray]:
    """The mean of nearby poses: the mean position, and the normalised mean of the
    quaternions with their signs aligned to the first (q and -q are one rotation).

    >>> p, q = mean_pose([[0, 0, 0], [0.02, 0, 0]], [[0, 0, 0, 1.0], [0, 0, 0, -1.0]])
    >>> p.tolist(), q.tolist()
    ([0.01, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0])
    """
    P = np.asarray(positions, float)
    Q = np.asarray(quaternions, float)
    Q = Q * np.where((Q @ Q[0]) < 0, -1.0, 1.0)[:, None]
    return P.mean(axis=0), quat_normalise(Q.mean(axis=0))


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` (apply ``b`` first, then ``a``)."""
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (..., 3) by unit quaternions ``q`` (..., 4)."""
    qx, qy, qz, qw = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    # t = 2 * cross(q.xyz, v); v' = v + w * t + cross(q.xyz, t)
    tx = 2.0 * (qy * vz - qz * vy)
    ty = 2.0 * (qz * vx - qx * vz)
    tz = 2.0 * (qx * vy - qy * vx)
    return np.stack([vx + qw * tx + (qy * tz - qz * ty),
                     vy + qw * ty + (qz * tx - qx * tz),
                     vz + qw * tz + (qx * ty - qy * tx)], axis=-1)


def quat_conj_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate ``v`` by the inverse of unit quaternion ``q`` (world to body frame)."""
    qc = np.concatenate([-q[..., :3], q[..., 3:4]], axis=-1)
    return quat_rotate(qc, v)


def box_distance(point: np.ndarray, centre: np.ndarray, quat: np.ndarray,
                 half: np.ndarray) -> np.ndarray:
    """Distance from ``point`` to an oriented box (0 inside); ``half`` holds half extents."""
    local = quat_conj_rotate(quat, point - centre)
    ex = np.maximum(np.abs(local[..., 0]) - half[..., 0], 0.0)
    ey = np.maximum(np.abs(local[..., 1]) - half[..., 1], 0.0)
    ez = np.maximum(np.abs(local[..., 2]) - half[..., 2], 0.0)
    return np.sqrt(ex * ex + ey * ey + ez * ez)


def connector_world(obj_pos: np.ndarray, obj_quat: np.ndarray, pos: np.ndarray,
                    forward: np.ndarray, up: np.ndarray):
    """A connector's centre, forward (own z) and up (own y) axes in world frame."""
    return (obj_pos + quat_rotate(obj_quat, pos), quat_rotate(obj_quat, forward),
            quat_rotate(obj_quat, up))


def cosine_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``1 - cos`` of the angle between vectors (equation 2's terms)."""
    dot = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]
    na = np.sqrt(a[..., 0] * a[..., 0] + a[..., 1] * a[..., 1] + a[..., 2] * a[..., 2])
    nb = np.sqrt(b[..., 0] * b[..., 0] + b[..., 1] * b[..., 1] + b[..., 2] * b[..., 2])
    return 1.0 - dot / (na * nb)


def connector_test(pos_a, pos_b, fwd_a, fwd_b, up_a, up_b, *, epsilon_d: float,
                   epsilon_cos: float):
    """The snap conditions of the paper's equations 1 and 2 (world-frame inputs).

    Equation 1: the centres are nearer than ``epsilon_d``. Equation 2:
    ``d_forward + d_up < epsilon_cos`` with cosine distances of the connectors'
    own z (forward) and y (up) axes. Returns a bool array (or bool).
    """
    d = pos_a - pos_b
    dist = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])
    cond1 = dist < epsilon_d
    cond2 = cosine_distance(fwd_a, fwd_b) + cosine_distance(up_a, up_b) < epsilon_cos
    out = cond1 & cond2
    return bool(out) if np.ndim(out) == 0 else out


def boxes_overlap(pa, qa, ha, pb, qb, hb, margin: float = 0.0) -> bool:
    """Separating-axis test for two oriented boxes, grown by ``margin``.

    ``pa``, ``pb`` centres (3,), ``qa``, ``qb`` quaternions (4,), ``ha``,
    ``hb`` half extents (3,).
    """
    eye = np.eye(3)
    A = quat_rotate(np.broadcast_to(qa, (3, 4)), eye)   # rows: box A's axes in world
    B = quat_rotate(np.broadcast_to(qb, (3, 4)), eye)
    ha = np.asarray(ha, float) + margin
    hb = np.asarray(hb, float) + margin
    d = np.asarray(pb, float) - np.asarray(pa, float)
    axes = [A[0], A[1], A[2], B[0], B[1], B[2]]
    for i in range(3):
        for j in range(3):
            c = np.cross(A[i], B[j])
            n = np.linalg.norm(c)
            if n > 1e-9:
                axes.append(c / n)
    for ax in axes:
        ra = np.sum(ha * np.abs(A @ ax))
        rb = np.sum(hb * np.abs(B @ ax))
        if abs(float(d @ ax)) > ra + rb:
            return False
    return True
