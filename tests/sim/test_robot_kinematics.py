"""The UR5 model: DH forward kinematics, the URDF in PyBullet, IK, trajectories, reach."""
import math

import numpy as np
import pybullet
import pytest
import ur_analytic_ik

from vrdemo.sim.robot.arm import DEFAULT_BASE_POS, DEFAULT_BASE_QUAT, load_robot, top_down_quat
from vrdemo.sim.robot.ik import IKError, ik_or_raise, pose_error, solve_ik
from vrdemo.sim.robot.trajectory import (PathError, joint_trajectory, line_path,
                                         path_trajectory)
from vrdemo.sim.robot.ur5 import (JOINT_NAMES, Q_HOME, Q_MAX, Q_MIN, QD_MAX, QDD_MAX,
                                  forward_kinematics, pose_matrix, tcp_offset)
from vrdemo.sim.scene import load_scene
from vrdemo.sim.world import bullet_client

pytestmark = pytest.mark.sim

MM, DEG = 1e-3, math.radians(1.0)
REFERENCE = [(np.zeros(6), (-0.81725, -0.19145, -0.005491)),           # the flange at zero, by the DH table (docs/robot.md)
             (np.array([0, -math.pi / 2, 0, -math.pi / 2, 0, 0]), (0.0, -0.19145, 1.001059))]


@pytest.fixture(scope="module")
def robot():
    c = bullet_client()
    body, idx, links = load_robot(c)
    yield c, body, [idx[n] for n in JOINT_NAMES], links
    c.disconnect()


def _pb_pose(robot, q, link):
    c, body, joints, links = robot
    for j, v in zip(joints, q):
        c.resetJointState(body, j, float(v))
    s = c.getLinkState(body, links[link], computeForwardKinematics=True)
    return pose_matrix(s[4], s[5])


@pytest.mark.parametrize("q,pos", REFERENCE)
def test_dh_reference_poses(robot, q, pos):
    assert np.allclose(forward_kinematics(q)[:3, 3], pos, atol=1e-6)
    assert np.allclose(_pb_pose(robot, q, "tool0")[:3, 3], pos, atol=1e-6)


def test_pybullet_fk_agrees_with_dh(robot):
    rng = np.random.default_rng(11)
    worst_p = worst_r = 0.0
    for q in rng.uniform(Q_MIN, Q_MAX, (200, 6)):
        T = forward_kinematics(q)
        dp, dr = pose_error(_pb_pose(robot, q, "tool0"), T)
        worst_p, worst_r = max(worst_p, dp), max(worst_r, dr)
        assert np.abs(T - ur_analytic_ik.ur5.forward_kinematics(*q)).max() < 1e-9
        dp, dr = pose_error(_pb_pose(robot, q, "tcp"), T @ tcp_offset())
        worst_p, worst_r = max(worst_p, dp), max(worst_r, dr)
    assert worst_p < 1 * MM and worst_r < 0.01 * DEG


def test_urdf_limits_and_masses(robot):
    c, body, joints, _ = robot
    for j, lo, hi, vmax in zip(joints, Q_MIN, Q_MAX, QD_MAX):
        info = c.getJointInfo(body, j)
        assert info[2] == pybullet.JOINT_REVOLUTE
        assert (info[8], info[9], info[11]) == pytest.approx((lo, hi, vmax))
    masses = [c.getDynamicsInfo(body, j)[0] for j in joints]
    assert masses == pytest.approx([3.7, 8.393, 2.275, 1.219, 1.219, 0.1879])


def test_ik_round_trip_nearest_solution():
    rng = np.random.default_rng(5)
    tcp = tcp_offset()
    n = 0
    for q in rng.uniform(Q_MIN, Q_MAX, (300, 6)):
        if abs(math.sin(q[4])) < 0.05:       # wrist singularity: q6 and q4 are not unique
            continue
        T = forward_kinematics(q) @ tcp
        near = q + rng.normal(0, 0.05, 6)
        sol = solve_ik(T, near, tcp)
        assert sol is not None
        dp, dr = pose_error(forward_kinematics(sol) @ tcp, T)
        assert dp < 2 * MM and dr < DEG
        assert np.all(sol >= Q_MIN) and np.all(sol <= Q_MAX)
        assert np.allclose(sol, q, atol=1e-6)            # the nearest is the one we came from
        n += 1
    assert n > 250


def test_ik_unreachable_is_a_clear_failure():
    T = forward_kinematics(Q_HOME)
    T[:3, 3] = (1.5, 0.2, 0.3)
    assert solve_ik(T, Q_HOME) is None
    with pytest.raises(IKError, match="unreachable pose: .*beyond the UR5's reach"):
        ik_or_raise(T, Q_HOME)
    narrow = solve_ik(forward_kinematics(Q_HOME), Q_HOME, q_min=Q_HOME + 0.1, q_max=Q_HOME + 0.2)
    assert narrow is None                                # no solution inside those limits


def test_joint_trajectory_within_limits():
    rng = np.random.default_rng(2)
    dt = 1 / 120
    for _ in range(20):
        q0, q1 = rng.uniform(-3, 3, (2, 6))
        tr = joint_trajectory(q0, q1, dt)
        assert np.allclose(tr.q[0], q0) and np.allclose(tr.q[-1], q1)
        assert np.allclose(np.diff(tr.t), dt)
        v = tr.velocities()
        assert np.all(np.abs(v) <= QD_MAX * (1 + 1e-9))
        a = np.diff(v, axis=0) / dt
        assert np.all(np.abs(a) <= QDD_MAX * 1.02)
        assert np.abs(v).max() > 0.5 * QD_MAX.min() or tr.duration < 3.0   # not needlessly slow


def test_line_path_straight_and_continuous():
    tcp = tcp_offset()
    T0 = pose_matrix((-0.55, -0.15, 0.15), top_down_quat(0.2))
    T1 = pose_matrix((-0.45, 0.25, 0.02), top_down_quat(-0.6))
    q0 = solve_ik(T0, Q_HOME, tcp)
    path = line_path(T0, T1, q0, tcp)
    assert np.max(np.abs(np.diff(path, axis=0))) < 0.05
    a, b = T0[:3, 3], T1[:3, 3]
    for q in path:
        p = (forward_kinematics(q) @ tcp)[:3, 3]
        u = np.dot(p - a, b - a) / np.dot(b - a, b - a)
        assert np.linalg.norm(p - (a + u * (b - a))) < 1e-4     # on the line
    tr = path_trajectory(path, 1 / 120, length=float(np.linalg.norm(b - a)), tool_speed=0.5)
    assert np.all(np.abs(tr.velocities()) <= QD_MAX * (1 + 1e-9))
    tool_v = np.linalg.norm(np.diff([(forward_kinematics(q) @ tcp)[:3, 3] for q in tr.q], axis=0), axis=1) * 120
    assert tool_v.max() <= 0.5 * 1.05


def test_line_path_out_of_reach_fails():
    tcp = tcp_offset()
    T0 = pose_matrix((-0.55, 0.0, 0.15), top_down_quat(0.0))
    T1 = pose_matrix((-1.3, 0.0, 0.15), top_down_quat(0.0))
    with pytest.raises(PathError, match="unreachable"):
        line_path(T0, T1, solve_ik(T0, Q_HOME, tcp), tcp)


def test_truss_parts_reachable_from_above():
    """Every part of the truss scene, and the put-down place, from the default base."""
    sc = load_scene("truss")
    Tb = np.linalg.inv(pose_matrix(DEFAULT_BASE_POS, DEFAULT_BASE_QUAT))
    tcp = tcp_offset()
    targets = []
    for p in sc.parts:
        R = pose_matrix((0, 0, 0), p.quat)[:3, :3]
        size = np.abs(R @ np.asarray(p.size))                       # world-axis extents
        yaw = 0.0 if size[1] <= size[0] else math.pi / 2            # close across the narrow side
        targets.append((p.id, np.asarray(p.pos), yaw))
    put = next(s for s in sc.steps if s.kind == "put_down")
    targets.append(("put_down", np.array([put.at[0], put.at[1], sc.table.top + 0.025]), 0.0))
    for name, pos, yaw in targets:
        for dz in (0.0, 0.12):
            for dyaw in (0.0, math.pi):
                T = Tb @ pose_matrix(pos + [0, 0, dz], top_down_quat(yaw + dyaw))
                q = solve_ik(T, Q_HOME, tcp)
                assert q is not None, (name, dz, dyaw)
                assert pose_error(forward_kinematics(q) @ tcp, T)[0] < 1e-4


@pytest.mark.parametrize("name", ["ur5", "ik", "trajectory", "arm"])
def test_docstring_examples(name):
    import doctest
    import importlib
    result = doctest.testmod(importlib.import_module(f"vrdemo.sim.robot.{name}"), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize("approach", [(0, 0, -1), (-1, 0, 0), (0, 1, 0), (0, -1, 0)])
def test_assembly_place_reachable_from_four_sides(approach):
    """Where the truss is put down: from above, towards the base, and along +-y
    (pointing away from the base, +x, is beyond the UR5's reach there)."""
    from vrdemo.sim.poses import frame_quat
    sc = load_scene("truss")
    put = next(s for s in sc.steps if s.kind == "put_down")
    Tb = np.linalg.inv(pose_matrix(DEFAULT_BASE_POS, DEFAULT_BASE_QUAT))
    quat = frame_quat(approach, (0, 1, 0) if approach[2] else (0, 0, 1))
    for dx, dy in ((0, 0), (0.1, 0.1), (-0.05, -0.1)):
        for z in (sc.table.top + 0.05, sc.table.top + 0.15):
            T = Tb @ pose_matrix((put.at[0] + dx, put.at[1] + dy, z), quat)
            assert solve_ik(T, Q_HOME, tcp_offset()) is not None, (approach, dx, dy, z)
    T = Tb @ pose_matrix((put.at[0], put.at[1], sc.table.top + 0.05), frame_quat((1, 0, 0), (0, 0, 1)))
    assert solve_ik(T, Q_HOME, tcp_offset()) is None
