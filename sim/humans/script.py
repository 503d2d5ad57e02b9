"""The assembly script: the phases of a ``join``, a ``put_down`` and a ``stack`` step.

A join (paper section 4.2): the holding hand takes (or keeps) the fixed
sub-assembly and brings it to the meeting point; the other hand takes the
part from the table, lifts it to a ready pose, approaches, revolves it into
line and pushes it in, lets go (the part snaps) and retreats. Each hand's
segments carry the label the script means; the two-hand phases (waiting,
approaching, turning, inserting) are written on the plan as the script enters
and leaves them (:mod:`.truth` says how they become labels). Nothing here reads
the rules' thresholds.

A stack (scene step ``stack: {blocks: [b1, b2, ...], height: N}``,
:func:`stack_step`): the person draws the tower from its seeded rng, N of the
listed blocks in a random order (so the order varies with seed and person;
the plan keeps it in ``plan.towers``). The first block drawn is the base and
stays where it lies; for each next block the dominant hand reaches it and
takes it (Reach, Take), lifts and carries it to a hover pose above the block
below, its bottom 0.45 to 0.7 of its own height above that block's top,
aligned with it (centres within 2 mm, turned to it modulo 90 degrees for a
square footprint, 180 otherwise, within a degree) (PutSomethingSomewhere);
stops; lowers it straight down until its bottom is 6 to 9 mm above the lower
block's top, waits for the grip button (both ``Stack``), lets go (the block
drops those millimetres and rests on the lower one), rests open (Idle) and
retreats up and back (Release), then rests (Idle). As in a join, the
person aims at the lower block where it is seen (:mod:`.aim`: watched while
the block is held still just after the grasp, the correction applied over
the carry and let go over the retreat). The other hand is Idle
throughout. The blocks must lie upright (a face on the table); blocks stay
separate parts (nothing snaps), resting on each other.
"""
from __future__ import annotations

import math

import numpy as np

from ...reasoner.geometry import quat_multiply, quat_normalise, quat_rotate
from ..poses import axis_angle, box_corners, compose, frame_quat, inverse, obb_overlap, \
    relative, shortest_arc, yaw_quat
from ..scene.snap import mated_pose
from .aim import Aim
from .motion import lerp_motion
from .timeline import Plan

__all__ = ["join_step", "put_down_step", "stack_step", "STACK_GAP", "STACK_HOVER"]

#: How far above the lower block's top the carried block's bottom is let go (m, uniform):
#: more than the tracking noise of any person's hand (at most about 5 mm), so the
#: held block never presses into the lower one, and the drop is a short one.
STACK_GAP = (0.006, 0.009)
#: How high above the lower block's top the lowering starts: the carried block's bottom
#: this fraction of its own height above it (uniform), plus the let-go gap.
STACK_HOVER = (0.45, 0.7)


def _outward(c, part) -> np.ndarray:
    """Direction (own frame) from the part toward the outside at connector ``c``."""
    f = np.asarray(c.forward, float)
    s = float(np.asarray(c.pos, float) @ f)
    return f if s >= 0 else -f


def join_step(plan: Plan, A: str, B: str, bring: str, onto: str):
    """Hand ``B`` brings ``bring`` (object.connector) onto ``onto``, which hand ``A`` holds."""
    xo, xc = bring.split(".")
    yo, yc = onto.split(".")
    cx, cy = plan.spec[xo].connector(xc), plan.spec[yo].connector(yc)
    # 1. the holder takes (or already has) Y's sub-assembly and brings it to the meet pose
    _bring_to_meet(plan, A, B, yo, cy)
    # 2. the other hand takes X from the table; each hold of X (a re-grasp's too) is
    # both hands holding their parts still
    t_reach = plan.t[B]
    plan.reach_and_take(B, xo)
    plan.sync({A: "Take", B: "Take"})
    for t0, t1 in _take_runs(plan, B, t_reach):
        _both(plan, t0, t1, "waiting")
    path = _Insertion(plan, B, xo, yo, cx, cy)
    # 3. lift X to a ready pose, far from Y, roughly facing it; hold still
    t_watch = _lift_ready(plan, A, B, path)
    # 4. approach, revolve, push in: one parametric path per phase; the person
    # aims them at where Y and X are seen to be as the carry begins (:mod:`.aim`)
    t_look = plan.t[B]
    mate_pose = (path.yp.copy(), path.yq.copy())
    part_offset = tuple(np.array(v, float) for v in plan.offset[B][xo])
    t_aimed = _push_in(plan, B, path)
    # 5. let go: the part snaps (belief: exactly mated), the hand retreats
    t_release, t_done = _let_go(plan, A, B, path)
    plan.aims.append(Aim(B, xo, yo, mate_pose, part_offset, t_watch, t_look, t_aimed, t_release, t_done))


def _bring_to_meet(plan: Plan, A: str, B: str, yo: str, cy):
    rng, sc = plan.rng, plan.scene
    sideB = -1.0 if B == "right" else 1.0
    if plan.held[A] is None or plan.root[plan.held[A]] != plan.root[yo]:
        if plan.held[A] is not None:
            raise ValueError(f"scene {sc.name}: hand {A} holds another sub-assembly")
        plan.hold(A, plan.dur(0.4), "Idle")
        plan.reach_and_take(A, yo)
        lift = 0.10
    else:
        lift = 0.0
    yp, yq = plan.obj[yo]
    o_w = quat_rotate(yq, _outward(cy, plan.spec[yo]))
    yaw = float(rng.uniform(-0.25, 0.25))
    D = np.array([math.sin(yaw), sideB * math.cos(yaw), 0.0])
    dq = shortest_arc(o_w, D)
    cpos = yp + quat_rotate(yq, np.asarray(cy.pos, float))
    M = np.array([-0.08 + rng.uniform(-0.03, 0.03), -sideB * (0.05 + rng.uniform(-0.02, 0.02)),
                  sc.table.top + sc.meet_height + rng.uniform(-0.03, 0.03)])
    if lift > 0:
        cpos = cpos + np.array([0, 0, lift])
    plan.carry_to(A, M, dq, cpos, lift=lift)
    plan.sync({A: "Take", B: "Idle"})


class _Insertion:
    """How hand ``B`` brings X's connector onto Y's: X's pose at a distance ``s`` out along
    Y's connector axis, turned by ``th`` about a drawn axis and offset sideways by ``lat``."""

    def __init__(self, plan: Plan, B: str, xo: str, yo: str, cx, cy):
        rng = plan.rng
        self.gap = plan.style.gap(rng)    # m kept between the boxes while revolving
        self.xo, self.yo = xo, yo
        self.yp, self.yq = plan.obj[yo]
        self.target = mated_pose((self.yp, self.yq), cy, cx)                # X's pose when joined
        self.F = compose(self.yp, self.yq, np.asarray(cy.pos, float), _fq(cy))  # fixed connector frame
        o = self.o = quat_rotate(self.yq, _outward(cy, plan.spec[yo]))
        self.Cx = (np.asarray(cx.pos, float), _fq(cx))
        self.hinv = inverse(*plan.offset[B][xo])                           # X in hand frame, inverted
        perp = np.cross(o, [0, 0, 1.0])
        if np.linalg.norm(perp) < 1e-6:
            perp = np.cross(o, [1.0, 0, 0])
        perp /= np.linalg.norm(perp)
        perp2 = np.cross(o, perp)
        phi = float(rng.uniform(0.3, 1.0))
        rax = perp * math.cos(phi) + o * math.sin(phi) * (1 if rng.random() < 0.5 else -1)
        rax = rax + perp2 * float(rng.uniform(-0.4, 0.4))
        self.rax = rax / np.linalg.norm(rax)
        self.th0 = float(rng.uniform(0.45, 0.7))          # 26..40 degrees off at first contact
        self.th_res = float(rng.uniform(0.005, 0.03))
        lat0 = (perp * rng.uniform(-1, 1) + perp2 * rng.uniform(-1, 1))
        self.lat0 = lat0 / np.linalg.norm(lat0) * float(rng.uniform(0.003, 0.006))
        self.hx, self.hy = plan.spec[xo].half, plan.spec[yo].half

    def xpose(self, s, th, lat):
        """X's pose on the path."""
        cq = quat_normalise(quat_multiply(axis_angle(self.rax, th), self.F[1]))
        cp = self.F[0] + self.o * s + lat
        return compose(cp, cq, *inverse(*self.Cx))

    def hand_of(self, s, th, lat):
        """The hand's pose that puts X there."""
        xp_, xq_ = self.xpose(s, th, lat)
        return compose(xp_, xq_, *self.hinv)

    def s_touch(self, th, lat):
        """The smallest ``s`` at which X's box clears Y's (bisection)."""
        lo, hi = -0.03, 0.25
        for _ in range(22):
            mid = 0.5 * (lo + hi)
            xp_, xq_ = self.xpose(mid, th, lat)
            if obb_overlap(xp_, xq_, self.hx, self.yp, self.yq, self.hy):
                lo = mid
            else:
                hi = mid
        return hi


def _lift_ready(plan: Plan, A: str, B: str, path: _Insertion) -> float:
    """Lift X and carry it to the ready pose in one movement, then hold still; returns when the hold begins."""
    rng = plan.rng
    th_r = path.th0 + float(rng.uniform(0.2, 0.5))
    ready = path.hand_of(0.17 + rng.uniform(0, 0.05), th_r, path.lat0 + np.array([0, 0, 0.05]))
    hp, hq = plan.pose[B]
    up = hp + np.array([0, 0, 0.10])
    plan.move_via(B, up, *ready, plan.dur(0.45), plan.move_time(up, hq, *ready), "PutSomethingSomewhere")
    plan.sync({A: "Take", B: "Take"})
    t_idle = plan.t[B]
    plan.hold(B, plan.dur(0.5), "Take")
    plan.sync({A: "Take", B: "Take"})
    _both(plan, t_idle, plan.t[B], "waiting")
    return t_idle


def _push_in(plan: Plan, B: str, path: _Insertion) -> float:
    """Approach, turn, push in; returns when the carry from the ready pose ends.

    In the person's style (:mod:`.styles`) the push waits for the turn to come
    to rest, or flows out of it; or the carry from the ready pose, the last
    centimetres, the turn and the push are one movement.
    """
    rng, gap = plan.rng, path.gap
    th0, th_res, lat0 = path.th0, path.th_res, path.lat0
    hand_of = path.hand_of
    st0 = path.s_touch(th0, lat0)
    k1 = (st0 + 0.025, th0, lat0)
    k2 = (st0 + gap, th0, lat0)
    lat1 = lat0 * 0.6
    lat2 = lat0 * 0.1
    s_end = float(rng.uniform(0.0015, 0.004))
    style = plan.style
    d_carry = plan.move_time(*plan.pose[B], *hand_of(*k1))
    reach = None if not style.continuous else float(rng.uniform(0.07, 0.11))
    grid = np.linspace(0, 1, 13)
    sts = np.array([path.s_touch(th0 + (th_res - th0) * g, lat0 + (lat1 - lat0) * g) for g in grid])

    def revolve(u):
        """Hand poses while X turns into line, kept ``gap`` off Y's box."""
        ths = th0 + (th_res - th0) * u
        ss = np.interp(u, grid, sts) + gap
        out = [hand_of(s, th, lat0 + (lat1 - lat0) * uu) for s, th, uu in zip(ss, ths, u)]
        return np.array([p for p, _ in out]), np.array([q for _, q in out])

    turned = hand_of(sts[-1] + gap, th_res, lat1)
    k4 = hand_of(s_end, th_res, lat2)
    d_last, d_turn, d_push = plan.dur(0.35), plan.dur(0.5 + 1.2 * (th0 - th_res)), plan.dur(0.45)
    if style.continuous:
        # one movement from the ready pose to the pin in its hole
        ready = plan.pose[B]
        t_aimed, t_touch, t_in_line, _ = plan.chain(B, [
            (lerp_motion(*ready, *hand_of(*k1)), d_carry), (lerp_motion(*hand_of(*k1), *hand_of(*k2)), d_last),
            (revolve, d_turn), (lerp_motion(*turned, *k4), d_push)], "PutSomethingSomewhere", k4)
        t_homing = _homing_time(plan, B, path, reach)
    else:
        plan.move(B, *hand_of(*k1), d_carry, "PutSomethingSomewhere")
        t_aimed = plan.t[B]
        # the carry from the ready pose is one movement; the person starts aligning X
        # once it is within a hand's width of Y's connector (drawn per join): before
        # that X is carried, not yet approached to Y
        t_homing = _homing_time(plan, B, path, float(rng.uniform(0.07, 0.11)))
        plan.move(B, *hand_of(*k2), d_last, "PutSomethingSomewhere")
        t_touch = plan.t[B]       # X's box now rests ``gap`` off Y's, turned th0 out of line
        if style.rest_before_push:
            plan.add(B, revolve, d_turn, "PutSomethingSomewhere", turned)
            t_in_line = plan.t[B]     # turned into line (th_res): from here the pin goes in
            plan.move(B, *k4, d_push, "PutSomethingSomewhere")
        else:                     # the push flows out of the turn without a stop
            t_in_line, _ = plan.chain(B, [(revolve, d_turn), (lerp_motion(*turned, *k4), d_push)],
                                      "PutSomethingSomewhere", k4)
    _both(plan, t_homing, t_touch, "approaching")
    _both(plan, t_touch, t_in_line, "turning")
    # still, the part in place, waiting for the grip button: holding, as every still hold is
    plan.hold(B, max(0.0, rng.normal(plan.person.grip_delay, 0.02)), "Take")
    _both(plan, t_in_line, plan.t[B], "inserting")    # until the grip opens
    return t_aimed


def _homing_time(plan: Plan, B: str, path: _Insertion, reach: float) -> float:
    """When X, carried by hand ``B``'s last movement, first comes within ``reach`` of Y's connector.

    Read off the script's own (noiseless) movement, sampled finely; the end of
    the movement when it never does.
    """
    seg = plan.segs[B][-1]
    tau = np.linspace(0.0, 1.0, 241)
    hp, hq = seg.at(tau)
    xrel = plan.offset[B][path.xo]
    cpos = np.asarray(path.Cx[0], float)
    for k in range(len(tau)):
        xp_, xq_ = compose(hp[k], hq[k], *xrel)
        if np.linalg.norm(xp_ + quat_rotate(xq_, cpos) - path.F[0]) < reach:
            return seg.t0 + float(tau[k]) * (seg.t1 - seg.t0)
    return seg.t1


def _let_go(plan: Plan, A: str, B: str, path: _Insertion) -> tuple[float, float]:
    """Open, retreat, rest; returns when the grip opens and when the retreat ends."""
    rng, xo, yo = plan.rng, path.xo, path.yo
    t_release = plan.t[B]
    plan.open(B)
    delta = compose(*path.target, *inverse(*plan.obj[xo]))
    for m in plan.members(xo):
        plan.obj[m] = compose(*delta, *plan.obj[m])
    new_root = plan.root[yo]
    for m in plan.members(xo):
        plan.root[m] = new_root
    hp, hq = plan.pose[A]
    plan.offset[A] = {m: relative(hp, hq, *plan.obj[m]) for m in plan.members(yo)}
    plan.hold(B, plan.dur(0.06), "Idle")         # open and still: table 2's Idle until the hand moves
    bp, bq = plan.pose[B]
    back = bp + path.o * float(rng.uniform(0.08, 0.14)) + np.array([0, 0, 0.05])
    plan.move(B, back, bq, plan.dur(0.6), "Release")
    t_done = plan.t[B]
    plan.hold(B, plan.dur(0.5), "Idle")
    plan.sync({A: "Take", B: "Idle"})
    return t_release, t_done


def _fq(c):
    return frame_quat(c.forward, c.up)


def _take_runs(plan, B, since):
    """``(t0, t1)`` of each run of Take segments of hand B that starts at ``since`` or later."""
    runs = []
    for seg in plan.segs[B]:
        if seg.t0 < since or seg.label != "Take":
            continue
        if runs and abs(runs[-1][1] - seg.t0) < 1e-12:
            runs[-1][1] = seg.t1
        else:
            runs.append([seg.t0, seg.t1])
    return [tuple(r) for r in runs]


def _both(plan, t0, t1, phase):
    """The two-hand phase ``phase`` (a key of :data:`.truth.BOTH_PHASES`) over [t0, t1)."""
    if t1 > t0:
        plan.both.append((t0, t1, phase))


def put_down_step(plan: Plan, A: str, at, yaw_deg=0.0):
    """Hand ``A`` lays the assembly it holds on the table at ``at``, turned to ``yaw_deg``."""
    sc, rng = plan.scene, plan.rng
    o = plan.held[A]
    if o is None:
        return
    root = plan.root[o]
    rp, rq = plan.obj[root]
    z_r = quat_rotate(rq, np.array([0, 0, 1.0]))
    dq = shortest_arc(z_r, [0, 0, 1.0])
    x1 = quat_rotate(quat_multiply(dq, rq), np.array([1.0, 0, 0]))
    dq = quat_multiply(yaw_quat(math.radians(yaw_deg) - math.atan2(x1[1], x1[0])), dq)
    low = math.inf
    for m in plan.members(o):
        mp, mq = plan.obj[m]
        mp2 = quat_rotate(dq, mp - rp)
        mq2 = quat_multiply(dq, mq)
        low = min(low, float(np.min(box_corners(mp2, mq2, plan.spec[m].half)[:, 2])))
    target = np.array([at[0], at[1], sc.table.top + 0.008 - low])
    above = target + np.array([0, 0, 0.08])
    plan.carry_to(A, above, dq, rp, lift=0.0)
    hp, hq = plan.pose[A]
    plan.move(A, hp - np.array([0, 0, 0.08]), hq, plan.dur(0.6), "PutSomethingSomewhere")
    # still, the part in place, waiting for the grip button: holding, as every still hold is
    plan.hold(A, max(0.0, rng.normal(plan.person.grip_delay, 0.02)), "Take")
    plan.open(A)
    plan.hold(A, plan.dur(0.06), "Idle")         # open and still until the hand moves away
    hp, hq = plan.pose[A]
    plan.move(A, hp + np.array([-0.05, 0, 0.12]), hq, plan.dur(0.6), "Release")
    plan.hold(A, plan.dur(0.5), "Idle")


def _yaw(q) -> float:
    x = quat_rotate(np.asarray(q, float), np.array([1.0, 0, 0]))
    return math.atan2(x[1], x[0])


def stack_step(plan: Plan, A: str, B: str, blocks, height: int):
    """Hand ``B`` builds a tower of ``height`` of ``blocks``, in an order drawn from the
    person's rng (module docstring); hand ``A`` is idle. Returns the tower's order."""
    rng = plan.rng
    order = [blocks[i] for i in rng.permutation(len(blocks))[:height]]
    plan.towers.append(tuple(order))
    for lower, top in zip(order, order[1:]):
        _stack_one(plan, B, top, lower)
        plan.sync({A: "Idle", B: "Idle"})
    return order


def _stack_one(plan: Plan, B: str, top: str, lower: str):
    """Hand ``B`` takes ``top`` from the table and sets it down on ``lower``."""
    rng = plan.rng
    plan.reach_and_take(B, top)
    t_watch = plan.segs[B][-1].t0        # the hold just after the (last) grasp: the person looks
    t_look = plan.t[B]
    part_offset = tuple(np.array(v, float) for v in plan.offset[B][top])
    mate_pose = tuple(np.array(v, float) for v in plan.obj[lower])
    lp, lq = plan.obj[lower]
    tp, tq = plan.obj[top]
    lh, th = plan.spec[lower].half, plan.spec[top].half
    l_top = float(np.max(box_corners(lp, lq, lh)[:, 2]))
    # turn the block to the lower one's yaw, the nearest way round its footprint's symmetry
    period = math.pi / 2 if abs(th[0] - th[1]) < 1e-9 and abs(lh[0] - lh[1]) < 1e-9 else math.pi
    d = _yaw(lq) - _yaw(tq)
    d = (d + period / 2) % period - period / 2
    d += float(np.clip(rng.normal(0.0, math.radians(0.4)), -math.radians(1.0), math.radians(1.0)))
    dq = yaw_quat(d)
    tq2 = quat_multiply(dq, tq)
    low_off = float(tp[2] - np.min(box_corners(tp, tq2, th)[:, 2]))        # centre above the bottom
    t_height = 2.0 * low_off
    gap = float(rng.uniform(*STACK_GAP))
    hover = t_height * float(rng.uniform(*STACK_HOVER))
    err = np.clip(rng.normal(0.0, 0.001, 2), -0.002, 0.002)
    rest = np.array([lp[0] + err[0], lp[1] + err[1], l_top + low_off])   # resting on the lower block
    above = rest + np.array([0.0, 0.0, gap + hover])
    lift = max(0.10, (above[2] - tp[2]) + 0.03)
    # lift and carry in one movement (the pivot lifted with the hand), to the hover pose
    plan.carry_to(B, above, dq, tp + np.array([0.0, 0.0, lift]), lift=lift)
    t_aimed = plan.t[B]
    # lower it onto the block below, wait for the grip button: Stack
    hp, hq = plan.pose[B]
    plan.move(B, hp - np.array([0.0, 0.0, hover]), hq, plan.dur(0.5), "Stack")
    plan.hold(B, max(0.0, rng.normal(plan.person.grip_delay, 0.02)), "Stack")
    t_release = plan.t[B]
    plan.open(B)
    plan.obj[top] = (rest, quat_normalise(tq2))      # belief: dropped the gap, resting on it
    plan.hold(B, plan.dur(0.06), "Idle")             # open and still until the hand moves away
    hp, hq = plan.pose[B]
    plan.move(B, hp + np.array([-0.05, 0.0, 0.12]), hq, plan.dur(0.6), "Release")
    # the person sets the block on the lower one where it is seen (:mod:`.aim`): watched
    # while held still just after the grasp, aimed over the carry, let go over the retreat
    plan.aims.append(Aim(B, top, lower, mate_pose, part_offset, t_watch, t_look, t_aimed,
                         t_release, plan.t[B]))
    plan.hold(B, plan.dur(0.5), "Idle")
