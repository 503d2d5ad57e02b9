"""Compiled per-frame geometry and rules, shared by the batch and streaming attribute forms.

The hand speeds they start from are in :mod:`.speeds`.

numpy is fast over a whole recording but costs about a microsecond per call,
and one frame of two hands and twenty objects needs dozens of calls; these
kernels (numba, compiled once and cached) loop over frames, hands and
objects in plain arithmetic. Each rule is one ``*_step`` kernel of one
frame; the batch form runs it frame after frame over a chunk (``*_run``),
the streaming form on one frame, so both get the same bits by construction
(numba is not asked for fast-math: no reassociation, no fused multiply-add;
and divisions follow numpy's rules, never raising).

>>> import numpy as np
>>> axes = object_axes(np.array([[0.0, 0.0, 0.0, 1.0]]))
>>> axes[0].tolist()
[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
"""
from __future__ import annotations

from .. import _numba_cache  # noqa: F401  (first: numba's cache folder, see there)

import math

import numpy as np
from numba import njit

__all__ = ["object_axes", "object_axes_rows", "hand_object", "pair_geometry", "nearest_connectable",
           "pair_distance", "held_step", "held_run", "frame_state", "moving_step", "moving_run", "acted_on_step",
           "acted_on_run", "box_pair_overlap", "assemblies_touch", "assemblies_touch_run"]


@njit(cache=True, error_model="numpy", inline="always")
def _rot(x, y, z, w):
    """The rotation matrix of the unit quaternion (x, y, z, w), rows first, as 9 numbers."""
    return (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + z * w), 2.0 * (x * z - y * w),
            2.0 * (x * y - z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + x * w),
            2.0 * (x * z + y * w), 2.0 * (y * z - x * w), 1.0 - 2.0 * (x * x + y * y))


@njit(cache=True, error_model="numpy")
def object_axes(q):
    """Each object's own x, y, z axes in world (rows of its rotation matrix): (N, 3, 3)."""
    n = q.shape[0]
    out = np.empty((n, 3, 3))
    for i in range(n):
        r = _rot(q[i, 0], q[i, 1], q[i, 2], q[i, 3])
        for k in range(9):
            out[i, k // 3, k % 3] = r[k]
    return out


@njit(cache=True, error_model="numpy")
def object_axes_rows(q, out):
    """Axes of a chunk's object poses (n, O, 4) into ``out`` (n, O, 3, 3).

    Objects mostly lie still, and a pose equal to the row before's reuses its
    axes (copied number by number: no array views are made per object).
    """
    n, O = q.shape[0], q.shape[1]
    for i in range(n):
        for o in range(O):
            x, y, z, w = q[i, o, 0], q[i, o, 1], q[i, o, 2], q[i, o, 3]
            if (i > 0 and x == q[i - 1, o, 0] and y == q[i - 1, o, 1]
                    and z == q[i - 1, o, 2] and w == q[i - 1, o, 3]):
                for k in range(9):
                    out[i, o, k // 3, k % 3] = out[i - 1, o, k // 3, k % 3]
            else:
                r = _rot(x, y, z, w)
                for k in range(9):
                    out[i, o, k // 3, k % 3] = r[k]


@njit(cache=True, error_model="numpy")
def hand_object(hand_pos, vel, obj_pos, axes, half, dist, approach, heading):
    """Distance from each hand to each object's box, how fast it shrinks, and where the hand heads.

    hand_pos, vel (F, H, 3); obj_pos (F, O, 3); axes (F, O, 3, 3); half (O, 3).
    Fills dist, approach and heading (F, H, O); approach > 0: the hand moves
    towards the box (0 inside it); heading: the cosine of the angle between
    the hand's velocity and the way to the object's centre (0 when still).
    """
    F, H = hand_pos.shape[0], hand_pos.shape[1]
    O = obj_pos.shape[1]
    for f in range(F):
        for h in range(H):
            hx, hy, hz = hand_pos[f, h, 0], hand_pos[f, h, 1], hand_pos[f, h, 2]
            vx, vy, vz = vel[f, h, 0], vel[f, h, 1], vel[f, h, 2]
            v = math.sqrt(vx * vx + vy * vy + vz * vz)
            for o in range(O):
                dx = hx - obj_pos[f, o, 0]
                dy = hy - obj_pos[f, o, 1]
                dz = hz - obj_pos[f, o, 2]
                r = math.sqrt(dx * dx + dy * dy + dz * dz)
                heading[f, h, o] = 0.0 if v <= 0.0 or r <= 0.0 else -(vx * dx + vy * dy + vz * dz) / (v * r)
                d2 = 0.0
                dot = 0.0
                for i in range(3):
                    a0, a1, a2 = axes[f, o, i, 0], axes[f, o, i, 1], axes[f, o, i, 2]
                    local = dx * a0 + dy * a1 + dz * a2
                    lim = half[o, i]
                    c = local
                    if c > lim:
                        c = lim
                    elif c < -lim:
                        c = -lim
                    e = local - c
                    d2 = d2 + e * e
                    dot = dot + (vx * a0 + vy * a1 + vz * a2) * e
                d = math.sqrt(d2)
                dist[f, h, o] = d
                approach[f, h, o] = 0.0 if d <= 0.0 else -dot / d


@njit(cache=True, error_model="numpy", inline="always")
def _connectors_world(obj_pos, axes, conn_obj, conn_local, world):
    """Connectors' centres, forward and up in world, one frame.

    obj_pos (O, 3), axes (O, 3, 3); connector c of object ``conn_obj[c]``,
    local ``conn_local[c]`` (3, 3); fills ``world`` (C, 3, 3).
    """
    for c in range(conn_obj.shape[0]):
        o = conn_obj[c]
        for v in range(3):
            lx, ly, lz = conn_local[c, v, 0], conn_local[c, v, 1], conn_local[c, v, 2]
            for j in range(3):
                w = lx * axes[o, 0, j] + ly * axes[o, 1, j] + lz * axes[o, 2, j]
                world[c, v, j] = w + obj_pos[o, j] if v == 0 else w


@njit(cache=True, error_model="numpy", inline="always")
def _centre_distance(world, a, b):
    """Equation 1's distance between the centres of connectors a and b (rows of ``world``)."""
    dx = world[a, 0, 0] - world[b, 0, 0]
    dy = world[a, 0, 1] - world[b, 0, 1]
    dz = world[a, 0, 2] - world[b, 0, 2]
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True, error_model="numpy", inline="always")
def _forward_distance(world, a, b):
    """Equation 2's d_forward of connectors a and b: 1 - cos of the angle between their forward axes."""
    return 1.0 - (world[a, 1, 0] * world[b, 1, 0] + world[a, 1, 1] * world[b, 1, 1]
                  + world[a, 1, 2] * world[b, 1, 2])


@njit(cache=True, error_model="numpy", inline="always")
def _up_distance(world, a, b):
    """Equation 2's d_up of connectors a and b: 1 - cos of the angle between their up axes."""
    return 1.0 - (world[a, 2, 0] * world[b, 2, 0] + world[a, 2, 1] * world[b, 2, 1]
                  + world[a, 2, 2] * world[b, 2, 2])


@njit(cache=True, error_model="numpy", inline="always")
def _aligned(world, a, b, eps_cos):
    """Equation 2 for connectors a and b: d_forward + d_up below ``eps_cos`` (unit axes)."""
    return _forward_distance(world, a, b) + _up_distance(world, a, b) < eps_cos


@njit(cache=True, error_model="numpy")
def pair_geometry(obj_pos, axes, conn_obj, conn_local, side, eps_d, eps_cos, eps_d_keep, eps_cos_keep, facing,
                  distance, offset, inline, connect, connect_keep):
    """ObjectDistance's geometry and the Connect-flag's two tests between two sub-assemblies.

    obj_pos (F, O, 3), axes (F, O, 3, 3); connector c belongs to object
    ``conn_obj[c]``, has local position, forward and up ``conn_local[c]``
    (3, 3) and is on ``side[c]`` (0: the left hand's assembly, 1: the right's).
    Fills, per frame, for the nearest cross pair of connectors that face each
    other (d_forward below ``facing``): distance (F,), NaN when no pair does;
    offset (F, 3), the unit vector from its right-hand connector to its
    left-hand one (zero when they coincide); inline (F,), how nearly that
    offset lies along the pair's axis (the absolute cosine between the offset
    and the sum of their forward axes; 1 when they coincide). And connect (F,):
    some cross pair within ``eps_d`` whose cosine distances of forward and up
    (equation 2) add up to under ``eps_cos``; connect_keep (F,): the same with
    ``eps_d_keep`` and ``eps_cos_keep`` (the looser thresholds a connectable
    pair stays connectable within).
    """
    F = obj_pos.shape[0]
    C = conn_obj.shape[0]
    world = np.empty((C, 3, 3))
    for f in range(F):
        _connectors_world(obj_pos[f], axes[f], conn_obj, conn_local, world)
        best = math.inf
        ba = -1
        bb = -1
        hit = False
        keep = False
        for a in range(C):
            if side[a] != 0:
                continue
            for b in range(C):
                if side[b] != 1:
                    continue
                d = _centre_distance(world, a, b)
                if d < best or d < eps_d_keep:      # equation 2's forward term once, for every test
                    fd = _forward_distance(world, a, b)
                    if d < best and fd < facing:
                        best = d
                        ba = a
                        bb = b
                    if d < eps_d_keep:
                        cd = fd + _up_distance(world, a, b)
                        if cd < eps_cos_keep:
                            keep = True
                        if d < eps_d and cd < eps_cos:
                            hit = True
        distance[f] = best if best < math.inf else math.nan
        offset[f, 0] = 0.0
        offset[f, 1] = 0.0
        offset[f, 2] = 0.0
        inline[f] = 1.0
        if ba >= 0 and best > 0.0:
            ax, ay, az = (world[ba, 1, 0] + world[bb, 1, 0], world[ba, 1, 1] + world[bb, 1, 1],
                          world[ba, 1, 2] + world[bb, 1, 2])
            na = math.sqrt(ax * ax + ay * ay + az * az)
            ox, oy, oz = (world[ba, 0, 0] - world[bb, 0, 0], world[ba, 0, 1] - world[bb, 0, 1],
                          world[ba, 0, 2] - world[bb, 0, 2])
            offset[f, 0] = ox / best
            offset[f, 1] = oy / best
            offset[f, 2] = oz / best
            if na > 0.0:
                inline[f] = abs(ox * ax + oy * ay + oz * az) / (best * na)
        connect[f] = hit
        connect_keep[f] = keep or hit


@njit(cache=True, error_model="numpy")
def nearest_connectable(obj_pos, axes, conn_obj, conn_local, inside, eps_d, eps_cos, out):
    """The nearest connector pair that meets equations 1 and 2 across a sub-assembly's border.

    obj_pos (O, 3), axes (O, 3, 3) of one frame; connectors as for
    ``pair_geometry``; ``inside[c]`` says whether connector c is on the
    sub-assembly. Fills ``out`` (2,) with (the inside connector, the outside
    one), or -1 twice: the same arithmetic as ``pair_geometry``'s Connect-flag.
    """
    C = conn_obj.shape[0]
    world = np.empty((C, 3, 3))
    _connectors_world(obj_pos, axes, conn_obj, conn_local, world)
    out[0] = -1
    out[1] = -1
    best = math.inf
    for a in range(C):
        if not inside[a]:
            continue
        for b in range(C):
            if inside[b]:
                continue
            d = _centre_distance(world, a, b)
            if d < eps_d and d < best and _aligned(world, a, b, eps_cos):
                best = d
                out[0] = a
                out[1] = b


@njit(cache=True, error_model="numpy")
def pair_distance(obj_pos, a, b, distance, connect):
    """Distance between the held objects ``a`` and ``b`` where the assemblies have no connectors.

    obj_pos (F, O, 3); fills distance (F,) and connect (F,) with False (no
    connector pair can connect).
    """
    for f in range(obj_pos.shape[0]):
        dx = obj_pos[f, a, 0] - obj_pos[f, b, 0]
        dy = obj_pos[f, a, 1] - obj_pos[f, b, 1]
        dz = obj_pos[f, a, 2] - obj_pos[f, b, 2]
        distance[f] = math.sqrt(dx * dx + dy * dy + dz * dz)
        connect[f] = False


@njit(cache=True, error_model="numpy")
def acted_on_step(dist, approach, heads, held, acted, radius, approach_speed, heading, hold, recede_speed):
    """ObjectActedOn of one frame for each hand, updating ``acted`` (H,) in place.

    Both forms run it (the batch form through ``acted_on_run``): the candidate is the nearest object
    within ``radius`` approached faster than ``approach_speed`` that the
    hand heads for (``heads`` (H, O), the cosine to its centre, at least
    ``heading``) rather than passes (never the hand's own); the current object stays
    while the empty hand keeps within ``hold`` of it without moving away
    faster than ``recede_speed``, unless the candidate is nearer.
    """
    H, O = dist.shape
    for h in range(H):
        mine = held[h]
        c = -1
        best = math.inf
        for o in range(O):
            d = dist[h, o]
            if d < radius and d < best and approach[h, o] > approach_speed and heads[h, o] >= heading \
                    and o != mine:
                c = o
                best = d
        cur = acted[h]
        if cur >= 0 and mine < 0 and dist[h, cur] < hold and approach[h, cur] > -recede_speed:
            if not (c >= 0 and c != cur and dist[h, c] < dist[h, cur]):
                c = cur
        acted[h] = c


@njit(cache=True, error_model="numpy")
def held_step(grip, held_in, given, dist, derived, prev_grip, grasp_radius, out):
    """ObjectInHand of one frame for each hand into ``out`` (H,).

    Given by the recording (``given``: ``held_in``), or derived from the grip:
    a grip that closes takes the nearest object (the first of equals; the
    first NaN distance, as ``np.argmin``) when it is within ``grasp_radius``
    and no other hand holds it, and keeps it while closed. ``derived`` and
    ``prev_grip`` (H,) carry that state from frame to frame.
    """
    H, O = dist.shape[0], dist.shape[1]
    for h in range(H):
        g = grip[h]
        if given:
            out[h] = held_in[h]
            derived[h] = held_in[h] if g else -1
        else:
            if g and not prev_grip[h]:
                o = -1
                if O > 0:
                    o = 0
                    best = dist[h, 0]
                    if best == best:
                        for j in range(1, O):
                            d = dist[h, j]
                            if d != d:
                                o = j
                                break
                            if d < best:
                                best = d
                                o = j
                ok = o >= 0 and dist[h, o] <= grasp_radius
                for k in range(H):
                    if k != h and derived[k] == o:
                        ok = False
                derived[h] = o if ok else -1
            elif not g:
                derived[h] = -1
            out[h] = derived[h]
        prev_grip[h] = g


@njit(cache=True, error_model="numpy")
def held_run(grip, held_in, given, dist, derived, prev_grip, grasp_radius, out):
    """``held_step`` frame after frame (the batch form): grip, held_in, out (n, H); given (n,); dist (n, H, O)."""
    for k in range(grip.shape[0]):
        held_step(grip[k], held_in[k], given[k], dist[k], derived, prev_grip, grasp_radius, out[k])


@njit(cache=True, error_model="numpy")
def frame_state(grip, held_in, given, DA, SA, derived, prev_grip, held, acted, moving, th):
    """The streaming form's per-frame state after its geometry, in one call.

    ObjectInHand (``held_step``), ObjectActedOn (``acted_on_step``) and Moving
    with hysteresis; DA (3, 1, H, O) distance, approach and heading, SA (2, 1, H) speed
    and angular speed; ``th`` the rules' :class:`~vrdemo.reasoner.rule_defs.HandThresholds`.
    """
    held_step(grip, held_in, given, DA[0, 0], derived, prev_grip, th.grasp_radius, held)
    acted_on_step(DA[0, 0], DA[1, 0], DA[2, 0], held, acted, th.acted_on_radius, th.approach_speed,
                  th.approach_heading, th.acted_on_hold, th.recede_speed)
    moving_step(SA[0, 0], SA[1, 0], moving, th.speed_on, th.speed_off, th.angular_on, th.angular_off)


@njit(cache=True, error_model="numpy")
def moving_step(speed, angular, moving, speed_on, speed_off, angular_on, angular_off):
    """Moving with hysteresis, one frame: speed, angular (H,); ``moving`` (H,) updated in place.

    A still hand starts moving when its speed or angular speed passes the
    ``on`` threshold; a moving hand stops when both are at or below ``off``.
    """
    for h in range(moving.shape[0]):
        if moving[h]:
            moving[h] = speed[h] > speed_off or angular[h] > angular_off
        else:
            moving[h] = speed[h] > speed_on or angular[h] > angular_on


@njit(cache=True, error_model="numpy")
def moving_run(speed, angular, moving, speed_on, speed_off, angular_on, angular_off, out):
    """``moving_step`` frame after frame (the batch form): speed, angular, out (n, H)."""
    for k in range(speed.shape[0]):
        moving_step(speed[k], angular[k], moving, speed_on, speed_off, angular_on, angular_off)
        out[k] = moving


@njit(cache=True, error_model="numpy")
def acted_on_run(dist, approach, heads, held, acted, radius, approach_speed, heading, hold, recede_speed, out):
    """ObjectActedOn over n frames (the batch form): ``acted_on_step`` frame after frame.

    ``dist``/``approach``/``heads`` (n, H, O), ``held`` (n, H); ``acted`` (H,) is the
    state before the first frame and is left at the last frame's; ``out`` (n, H).
    """
    for k in range(dist.shape[0]):
        acted_on_step(dist[k], approach[k], heads[k], held[k], acted, radius, approach_speed, heading, hold,
                      recede_speed)
        out[k] = acted


@njit(cache=True, error_model="numpy")
def box_pair_overlap(pa, Aa, ha, pb, Ab, hb, margin):
    """Separating-axis test of two oriented boxes in one frame (no allocation).

    pa, pb (3,) centres; Aa, Ab (3, 3) the boxes' own axes in world (rows);
    ha, hb (3,) half extents, each grown by ``margin``. True where the boxes
    overlap: no axis among their 6 face normals and 9 edge cross products
    separates them.
    """
    dx, dy, dz = pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]
    for k in range(15):
        if k < 3:
            x, y, z = Aa[k, 0], Aa[k, 1], Aa[k, 2]
        elif k < 6:
            x, y, z = Ab[k - 3, 0], Ab[k - 3, 1], Ab[k - 3, 2]
        else:
            i, j = (k - 6) // 3, (k - 6) % 3
            a0, a1, a2 = Aa[i, 0], Aa[i, 1], Aa[i, 2]
            b0, b1, b2 = Ab[j, 0], Ab[j, 1], Ab[j, 2]
            x, y, z = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
        if math.sqrt(x * x + y * y + z * z) <= 1e-9:
            continue
        ra = 0.0
        rb = 0.0
        for i in range(3):
            ra = ra + abs(x * Aa[i, 0] + y * Aa[i, 1] + z * Aa[i, 2]) * (ha[i] + margin)
            rb = rb + abs(x * Ab[i, 0] + y * Ab[i, 1] + z * Ab[i, 2]) * (hb[i] + margin)
        if abs(x * dx + y * dy + z * dz) > (ra + rb) * (1.0 + 1e-12):
            return False
    return True


@njit(cache=True, error_model="numpy")
def assemblies_touch(obj_pos, axes, ma, mb, half, margin):
    """One frame: does any box of assembly ``ma`` overlap any box of ``mb``?

    obj_pos (O, 3), axes (O, 3, 3), ma and mb object indices; stops at the
    first pair that overlaps.
    """
    for a in ma:
        for b in mb:
            if box_pair_overlap(obj_pos[a], axes[a], half[a], obj_pos[b], axes[b], half[b], margin):
                return True
    return False


@njit(cache=True, error_model="numpy")
def assemblies_touch_run(obj_pos, axes, ma, mb, half, margin, out):
    """``assemblies_touch`` frame after frame (the batch form): obj_pos (n, O, 3), axes (n, O, 3, 3), out (n,)."""
    for k in range(obj_pos.shape[0]):
        out[k] = assemblies_touch(obj_pos[k], axes[k], ma, mb, half, margin)
