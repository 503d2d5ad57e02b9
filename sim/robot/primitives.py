"""The robot's primitives (``rules/plans.yaml``), as a registry of functions; their checks are in :mod:`.postconditions`.

Each primitive is ``f(ctx, step, limit) -> (ok, reason)``: it acts with the
arm for at most ``limit`` simulated seconds; each postcondition is
``g(ctx, step) -> (ok, reason)``: it checks from the robot's own senses.
What the robot knows lives in :class:`.knowledge.Context`: its last camera estimate of
each part, what it holds and the grasp transform (the part in the TCP's
frame, from the camera's estimate of the part and the arm's TCP at the
grasp), and the assemblies it has built (each part's pose in its
assembly's first part, from the joins' goals, which the snap makes exact).

Rules the functions keep: parts are found with the camera
(:meth:`Perception.find`, the demonstration's orientation as the prior),
never from the simulator; a held part's pose is the TCP pose times the
grasp transform; the arm comes from above (pre-grasp and retreat poses
``SAFE`` above the table, straight ``move_line`` descents) and moves to a
look pose, clear of the cameras, before it looks.

The one arm does a two-hand activity (plans.yaml, top): the part the
person held still (a join's reference) lies on the table, where the
assembly ends; the arm holds the moved part, finds the reference where it
lies, brings the moved part to a pre-insert pose ``BACK_OFF`` before the
goal along the connector axis, pushes it along that axis to the hole's face
and on into the hole (the world opens the way once the connectors meet,
:class:`~.world.RobotWorld`) until the pair is connectable, and opens: the
world's connector mechanism snaps them.
"""
from __future__ import annotations

import math
import numpy as np

from ..poses import axis_angle, compose, inverse, obb_overlap, quat_matrix
from .arm import top_down_quat
from .check import angle_deg
from .knowledge import Context

__all__ = ["Context", "PRIMITIVES", "SAFE", "BACK_OFF", "LOOK_POSE", "SEEN_THROUGH", "AT_GOAL",
           "natural_move", "open_for", "choose_grasp", "roll_needed", "find", "grasp", "reachable", "above",
           "tcp_for", "part_goal", "insert_poses", "check_at"]

SAFE = 0.14          # m above the table top: the height the arm travels at
BACK_OFF = 0.05      # m before the goal along the connector axis: the pre-insert pose
GRASP_DZ = 0.003     # m: the TCP this far above the part's centre at the grasp
SEEN_THROUGH = 0.01   # m more position tolerance for a part seen through its assembly
FINGER_MARGIN = 0.012  # m: the fingers open this much wider than the part before a grasp (6 mm a side)
TOUCH_GAP = 0.003    # m: the pre-insert path stops this far before the pin would touch the hole's face
SEAT_GAP = 0.002     # m: the insert pushes the pin into its hole to this far short of seated (the snap does the rest)
LOOK_POSE = ((0.40, 0.0, 1.25), top_down_quat(0.0))   # the arm out of the cameras' way
AT_GOAL = (0.01, 10.0)  # m, degrees: a part "at its goal" (an assembly tips a few degrees onto its rods)


# ---------------------------------------------------------------- geometry
def _grasp_yaws(size, quat) -> list[float]:
    """TCP yaws (top-down) whose fingers close across the part's narrow horizontal side."""
    R = quat_matrix(quat)
    up = int(np.argmax(np.abs(R[2])))
    across = [i for i in range(3) if i != up]
    narrow = min(size[i] for i in across)
    yaws = []
    for i in across:
        if size[i] <= narrow + 1e-6:
            d = R[:, i]
            y = math.atan2(d[0], -d[1])
            yaws += [y, y + math.pi]
    return [math.atan2(math.sin(y), math.cos(y)) for y in yaws]


def tcp_for(part_pose, grasp):
    """The TCP pose that puts a part held with ``grasp`` at ``part_pose``."""
    return compose(*part_pose, *inverse(*grasp))


def reachable(arm, poses) -> bool:
    q = arm.q
    for p, qt in poses:
        q = arm.ik(p, qt, q)
        if q is None:
            return False
    return True


def above(pose, z):
    return (np.array([pose[0][0], pose[0][1], z]), pose[1])


def _goal_in_world(ctx, step):
    """The moved part's goal pose in the world: the mate's estimate times the join's goal."""
    mate_pose = ctx.belief[step.mate]
    return compose(*mate_pose, np.asarray(step.goal[0], float), np.asarray(step.goal[1], float))


def _axis(ctx, step, goal_pose):
    """The insertion direction (world): the moved connector's forward at the goal."""
    part, cid = step.connectors[0].split(".")
    c = ctx.parts[part].connector(cid)
    return quat_matrix(goal_pose[1]) @ np.asarray(c.forward, float)


def _depth(ctx, step, axis_world) -> float:
    """How far the moved connector goes into the mate past first touch (the hole's depth)."""
    mate, cid = step.connectors[1].split(".")
    spec = ctx.parts[mate]
    R = quat_matrix(ctx.belief[mate][1])
    a = R.T @ axis_world
    half = np.asarray(spec.size, float) / 2
    along = float(np.abs(a) @ half)
    return max(0.0, along - abs(float(np.asarray(spec.connector(cid).pos) @ a)))


def insert_poses(ctx, step):
    goal = _goal_in_world(ctx, step)
    ax = _axis(ctx, step, goal)
    touch = _depth(ctx, step, ax) + TOUCH_GAP
    at = (goal[0] - ax * touch, goal[1])
    pre = (goal[0] - ax * (touch + BACK_OFF), goal[1])
    return goal, at, pre


def _rest_height(ctx, part, quat) -> float:
    R = quat_matrix(quat)
    return ctx.robot.table_top + float(np.abs(R[2]) @ (np.asarray(ctx.parts[part].size, float) / 2))


# ---------------------------------------------------------------- primitives
def _budget(limit):
    return max(0.5, limit)


def find(ctx, step, limit):
    """Look from the look pose; the first time, at every part (one snapshot), so that the
    grasps can keep clear of the neighbours."""
    if ctx.held is None:
        r = ctx.arm.move_tcp(*LOOK_POSE, _budget(limit * 0.6 + 4))
        if not r.ok:
            return False, f"look pose: {r.reason}"
        if not ctx.belief:
            seen = ctx.robot.perception.find_all({p: np.asarray(spec.quat, float) for p, spec in ctx.parts.items()})
            for p, est in seen.items():
                if est:
                    ctx.belief[p] = (np.asarray(est.pos), np.asarray(est.quat))
    ok, why = ctx.locate(step.part)
    return ok, why


def find_mate(ctx, step, limit):
    if step.mate is None:
        return True, "no mate"
    ok, why = ctx.locate(step.mate)
    return ok, why


def _fingers_clear(ctx, part, at, opening) -> bool:
    """Whether the fingers, open to ``opening`` at the grasp pose ``at``, keep 4 mm from every
    other part's estimated box (an open finger that lands on a neighbour rolls it over)."""
    g = ctx.arm.gripper
    R = quat_matrix(at[1])
    fx, fy, fz = g.finger_size
    half = np.array([fx, fy, fz]) / 2
    for side in (1, -1):
        centre = at[0] + R[:, 1] * side * (opening / 2 + fy / 2) + R[:, 2] * (g.tcp_from_tip - fz / 2)
        for other, (p, q) in ctx.belief.items():
            if other != part and other not in ctx.members(part) and obb_overlap(
                    centre, at[1], half, p, q, np.asarray(ctx.parts[other].size, float) / 2, 0.004):
                return False
    return True


GRASP_OFFSETS = (0.0, 0.05, -0.05, 0.09, -0.09, 0.125, -0.125)   # m along a long part's axis, in this order


def choose_grasp(ctx, part, with_target=True):
    """The TCP pose of a top-down grasp of ``part`` (from its estimate) that the arm reaches,
    above and at the part, and, when the part needs no turning over, where it goes; of those,
    the first whose open fingers miss the other parts (along a long part, off its middle if need be)."""
    pos, quat = ctx.belief[part]
    size = np.asarray(ctx.parts[part].size, float)
    top = ctx.robot.table_top + SAFE
    target = ctx.targets.get(part) if with_target else None
    if target is not None and roll_needed(ctx, part, quat, target[1]) is not None:
        target = None                   # it is turned over first (lift): its goal grasp comes later
    long = int(np.argmax(size))
    axis = quat_matrix(quat)[:, long]
    offsets = GRASP_OFFSETS if size[long] > 0.15 else (0.0,)
    opening = min(float(np.min(size)) + FINGER_MARGIN, ctx.arm.gripper.max_opening)
    first = None
    for off in offsets:
        for yaw in _grasp_yaws(size, quat):
            at = (pos + axis * off + [0, 0, GRASP_DZ], top_down_quat(yaw))
            poses = [above(at, top), at]
            if target is not None:
                tcp = tcp_for(target, compose(*inverse(*at), pos, quat))
                poses += [above(tcp, tcp[0][2] + SAFE), tcp]
            if not reachable(ctx.arm, poses):
                continue
            if _fingers_clear(ctx, part, at, opening):
                return at
            first = first or at
    return first


def approach(ctx, step, limit):
    part = step.part
    if ctx.held == part:
        return True, "already holding it"
    at = choose_grasp(ctx, part)
    if at is None:
        return False, f"unreachable pose: no top-down grasp of {part} reaches it and its goal"
    ctx.grasp_at = at
    r = natural_move(ctx.arm)(*above(at, ctx.robot.table_top + SAFE), _budget(limit))
    if r.ok:
        r = open_for(ctx.arm, ctx.parts[part].size)
    return r.ok, r.reason


def open_for(arm, size, margin: float = FINGER_MARGIN):
    """Open the fingers just wider than the part's narrow side (they then miss its neighbours)."""
    return arm.open_gripper(1.5, opening=min(sorted(size)[0] + margin, arm.gripper.max_opening))


def roll_needed(ctx, part, quat, goal_quat):
    """The turn (world axis, angle) about the part's long axis that puts up at its goal what
    must be up there; None when a turn about z (the TCP's yaw) is enough."""
    R, G = quat_matrix(quat), quat_matrix(goal_quat)
    i_t, i_g = int(np.argmax(np.abs(R[2]))), int(np.argmax(np.abs(G[2])))
    s_g = math.copysign(1.0, G[2, i_g])
    if i_t == i_g and math.copysign(1.0, R[2, i_t]) == s_g:
        return None
    long = int(np.argmax(ctx.parts[part].size))
    if long in (i_t, i_g):
        return "cannot"
    a = R[:, long]
    for phi in (math.pi / 2, -math.pi / 2, math.pi):
        v = quat_matrix(axis_angle(a, phi)) @ R[:, i_g]
        if v[2] * s_g > 0.9:
            return a, phi
    return "cannot"


def natural_move(arm):
    """``move(pos, quat, limit)``: a joint motion to the IK solution nearest the home pose.

    Solutions nearest the current joints drift, motion by motion, into a
    stretched configuration whose shoulder torque saturates; a pre-grasp high
    above the table is reached this way instead.
    """
    from .ur5 import Q_HOME

    def move(pos, quat, limit):
        q = arm.ik(pos, quat, Q_HOME)
        if q is None:
            return arm.move_tcp(pos, quat, limit)          # says why it is unreachable
        return arm.move_joints(q, limit)
    return move


def grasp(ctx, step, limit):
    part = step.part
    if ctx.held == part:
        return True, "already holding it"
    at = ctx.grasp_at
    if at is None:
        return False, "no approach before the grasp"
    r = ctx.arm.move_line(*at, _budget(limit / 2))
    if not r.ok:
        return False, f"descent: {r.reason}"
    r = ctx.arm.close_gripper(_budget(limit / 3))
    if not r.ok:
        ctx.arm.open_gripper(1.0)
        ctx.arm.move_line(*above(at, ctx.robot.table_top + SAFE), 3.0)
        return False, r.reason
    ctx.held = part
    ctx.grasp = compose(*inverse(*ctx.arm.tcp_pose()), *ctx.belief[part])
    return True, ""


def lift(ctx, step, limit):
    """Raise the held part to the travel height; turn it over first when its goal needs it."""
    r = ctx.arm.move_line(*above(ctx.arm.tcp_pose(), ctx.robot.table_top + SAFE), _budget(limit / 4))
    if not r.ok or ctx.held is None:
        return r.ok, r.reason
    target = ctx.targets.get(ctx.held)
    if target is not None and roll_needed(ctx, ctx.held, ctx.held_pose()[1], target[1]) is not None:
        from .regrasp import turn_over
        ok, why = turn_over(ctx, ctx.held, limit)
        if not ok:
            return ok, why
        r = ctx.arm.move_line(*above(ctx.arm.tcp_pose(), ctx.robot.table_top + SAFE), 3.0)
    return r.ok, r.reason


def part_goal(ctx, step):
    return ctx.targets.get(step.part)


def move_to(ctx, step, limit):
    goal = part_goal(ctx, step)
    if goal is None:
        return False, f"no goal on the table for {step.part}"
    if ctx.held != step.part:
        return check_at(ctx, step.part, goal)
    tcp = tcp_for(goal, ctx.grasp)
    r = ctx.arm.move_tcp(*above(tcp, tcp[0][2] + SAFE), _budget(limit))
    return r.ok, r.reason


def check_at(ctx, part, goal):
    if ctx.held is None:                   # look with the arm out of the cameras' way
        r = ctx.arm.move_tcp(*LOOK_POSE, 6.0)
        if not r.ok:
            return False, f"look pose: {r.reason}"
    ok, why = ctx.locate(part)
    if not ok:
        return False, why
    d = float(np.linalg.norm(ctx.belief[part][0] - goal[0]))
    a = angle_deg(ctx.belief[part][1], goal[1])
    # seen through a rod of its assembly, whose pin end hides in a hole: about 1 cm less sure
    tol = AT_GOAL[0] + (SEEN_THROUGH if part in ctx.through else 0.0)
    if d > tol or a > AT_GOAL[1]:
        return False, f"{part} lies {d * 100:.1f} cm and {a:.1f} deg from its goal and is not held"
    return True, "already there"


def place(ctx, step, limit):
    goal = part_goal(ctx, step)
    if ctx.held != step.part:
        return check_at(ctx, step.part, goal)
    tcp = tcp_for(goal, ctx.grasp)
    down = (tcp[0] + [0, 0, 0.002], tcp[1])
    r = ctx.arm.move_line(*down, _budget(limit / 2))
    if not r.ok:
        return False, f"descent: {r.reason}"
    r = ctx.arm.open_gripper(_budget(limit / 4))
    ctx.held, ctx.grasp = None, None
    if not r.ok:
        return False, r.reason
    r = ctx.arm.move_line(*above(ctx.arm.tcp_pose(), ctx.robot.table_top + SAFE), _budget(limit / 4))
    if not r.ok:
        return False, f"retreat: {r.reason}"
    return _check_at_after_look(ctx, step.part, goal, limit)


def _check_at_after_look(ctx, part, goal, limit):
    r = ctx.arm.move_tcp(*LOOK_POSE, 6.0)
    if not r.ok:
        return False, f"look pose: {r.reason}"
    return check_at(ctx, part, goal)


def align_connectors(ctx, step, limit):
    if step.mate is None or step.goal is None or step.connectors is None:
        return True, "nothing to align"
    if ctx.held != step.part:
        return False, f"not holding {step.part}"
    _, _, pre = insert_poses(ctx, step)
    tcp = tcp_for(pre, ctx.grasp)
    top = max(ctx.robot.table_top + SAFE, tcp[0][2] + 0.05)
    r = ctx.arm.move_tcp(*above(tcp, top), _budget(limit / 2))
    if not r.ok:
        return False, f"above the pre-insert pose: {r.reason}"
    r = ctx.arm.move_line(*tcp, _budget(limit / 2))
    return r.ok, r.reason


def insert(ctx, step, limit):
    if ctx.held != step.part:
        return False, f"not holding {step.part}"
    goal, at, _ = insert_poses(ctx, step)
    r = ctx.arm.move_line(*tcp_for(at, ctx.grasp), _budget(limit / 2), tool_speed=0.1)
    if not r.ok:
        return r.ok, r.reason
    ax = _axis(ctx, step, goal)
    seated = (goal[0] - ax * SEAT_GAP, goal[1])
    r = ctx.arm.move_line(*tcp_for(seated, ctx.grasp), _budget(limit / 2), tool_speed=0.05)
    return r.ok, r.reason


def release(ctx, step, limit):
    ctx.joined_before = set(ctx.robot.joined())
    was = ctx.held
    r = ctx.arm.open_gripper(_budget(limit))
    ctx.held, ctx.grasp = None, None
    if was is not None and step.mate is not None and step.goal is not None:
        new = ctx.robot.joined() - ctx.joined_before
        if new:
            ctx.joined(step.part, step.mate, (np.asarray(step.goal[0], float), np.asarray(step.goal[1], float)))
    return r.ok, r.reason


def retreat(ctx, step, limit):
    r = ctx.arm.move_line(*above(ctx.arm.tcp_pose(), ctx.robot.table_top + SAFE), _budget(limit))
    return r.ok, r.reason


PRIMITIVES = {"find": find, "approach": approach, "grasp": grasp, "lift": lift, "move_to": move_to,
              "place": place, "find_mate": find_mate, "align_connectors": align_connectors,
              "insert": insert, "release": release, "retreat": retreat}
