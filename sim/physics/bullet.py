"""The PyBullet world (DIRECT): a table, parts as boxes with mass, connectors with
their collision cube (CCC) and orientation cube (CCO) as in the paper's section
3.2, and two virtual hands driven kinematically by a demonstration.

Imperative shell: the decisions (what a closing grip takes, which snaps happen)
are the pure functions of ``state`` and ``scene.snap``; this module applies them
with fixed constraints. While both hands hold parts of different
sub-assemblies, collisions between those two sub-assemblies are switched off
(the person's hands win, as in a VR engine with held objects) and their
contacts come from ``getClosestPoints``; every other contact comes from
``getContactPoints``. Parts of one sub-assembly never collide with each other
(a pin sits inside its hole).
"""
from __future__ import annotations

import numpy as np

from ..humans import Demo
from ..humans.aim import Aiming
from ..poses import compose, frame_quat, relative
from ..scene import Scene
from ..scene.snap import plan_snaps
from .engine import BulletClient, bullet_client, pybullet
from .state import WorldState, connectable_of, frame_dict, grasp_target, observed_truth

__all__ = ["PhysicsWorld", "play_physics", "bullet_client", "SUBSTEP", "TABLE_THICKNESS"]

#: Physics step, s (a frame takes 1 to 8 of them).
SUBSTEP = 1.0 / 120.0
#: Thickness of the table's box, m (its top face is the scene's ``table.top``).
TABLE_THICKNESS = 0.05


class PhysicsWorld:
    """A scene in a PyBullet client: the table, the parts with their connector cubes, the hands.

    ``state`` is the :class:`~.state.WorldState` both worlds share; ``body``
    maps part ids to PyBullet bodies, ``hand_body`` hand names to theirs.
    A client passed in is reset and kept open; without one a DIRECT client is made.
    """

    def __init__(self, scene: Scene, thresholds: dict, hands=("left", "right"),
                 client: BulletClient | None = None):
        self.scene = scene
        self.thr = thresholds
        self.c = client if client is not None else bullet_client()
        c = self.c
        c.resetSimulation()
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(SUBSTEP)
        c.setPhysicsEngineParameter(numSolverIterations=20, deterministicOverlappingPairs=1)
        t = scene.table
        half = [t.size[0] / 2, t.size[1] / 2, TABLE_THICKNESS / 2]
        self.table = c.createMultiBody(
            0, c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half),
            c.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=[0.55, 0.4, 0.3, 1]),
            [t.centre[0], t.centre[1], t.top - TABLE_THICKNESS / 2])
        c.changeDynamics(self.table, -1, lateralFriction=0.8)
        self.body: dict[str, int] = {}
        for p in scene.parts:
            self.body[p.id] = self._part(p, scene.ccc_size)
        self.hands = tuple(hands)
        self.hand_body = {}
        for h in self.hands:
            vis = c.createVisualShape(pybullet.GEOM_SPHERE, radius=0.02, rgbaColor=[0.9, 0.75, 0.65, 1])
            b = c.createMultiBody(0, -1, vis, [0, 0, 2])
            self.hand_body[h] = b
        self.state = WorldState(scene, thresholds)
        self.state.held = {h: None for h in self.hands}
        self.grasp_cids: dict[str, list[int]] = {h: [] for h in self.hands}
        self.snap_cids: list[int] = []
        self._disabled: set[tuple[int, int]] = set()
        self.id_of = {b: o for o, b in self.body.items()}

    def _part(self, p, ccc):
        c = self.c
        half = list(p.half)
        col = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
        vis = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=list(p.color))
        n = len(p.connectors)
        ccc_vis = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=[ccc / 2] * 3, rgbaColor=[0.2, 0.8, 0.3, 0.5])
        cco_vis = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=[ccc / 4] * 3, rgbaColor=[0.9, 0.1, 0.1, 0.8])
        links_pos, links_orn, vis_idx = [], [], []
        for k in p.connectors:       # each connector: a CCC and a CCO (visual cubes, fixed links)
            q = frame_quat(k.forward, k.up).tolist()
            for v in (ccc_vis, cco_vis):
                links_pos.append(list(k.pos))
                links_orn.append(q)
                vis_idx.append(v)
        m = 2 * n
        body = c.createMultiBody(
            p.mass, col, vis, list(p.pos), list(p.quat),
            linkMasses=[1e-4] * m, linkCollisionShapeIndices=[-1] * m, linkVisualShapeIndices=vis_idx,
            linkPositions=links_pos, linkOrientations=links_orn,
            linkInertialFramePositions=[[0, 0, 0]] * m, linkInertialFrameOrientations=[[0, 0, 0, 1]] * m,
            linkParentIndices=[0] * m, linkJointTypes=[pybullet.JOINT_FIXED] * m,
            linkJointAxis=[[0, 0, 1]] * m)
        c.changeDynamics(body, -1, lateralFriction=0.8, spinningFriction=0.001, rollingFriction=0.0001,
                         linearDamping=0.04, angularDamping=0.04)
        return body

    # ---- state from the engine
    def read_poses(self):
        """The parts' poses from the engine into ``state.pose``."""
        for o, b in self.body.items():
            p, q = self.c.getBasePositionAndOrientation(b)
            self.state.pose[o] = (np.array(p), np.array(q))

    def set_collisions(self, a_objs, b_objs, enable: bool):
        """Switch collisions between every part of ``a_objs`` and every part of ``b_objs`` on or off."""
        for a in a_objs:
            for b in b_objs:
                key = tuple(sorted((self.body[a], self.body[b])))
                if enable and key in self._disabled:
                    self.c.setCollisionFilterPair(key[0], key[1], -1, -1, 1)
                    self._disabled.discard(key)
                elif not enable and key not in self._disabled:
                    self.c.setCollisionFilterPair(key[0], key[1], -1, -1, 0)
                    self._disabled.add(key)

    def restore_collisions(self):
        """Switch collisions back on between parts of different sub-assemblies (a snap's stay off)."""
        for key in list(self._disabled):
            a, b = self.id_of[key[0]], self.id_of[key[1]]
            if self.state.root[a] != self.state.root[b]:
                self.c.setCollisionFilterPair(key[0], key[1], -1, -1, 1)
                self._disabled.discard(key)

    def _held_pair(self):
        o = [self.state.held.get(h) for h in self.hands]
        if len(o) == 2 and None not in o and self.state.root[o[0]] != self.state.root[o[1]]:
            return self.state.members(o[0]), self.state.members(o[1])
        return None

    # ---- actions
    def grasp(self, h, hp, hq):
        """Hand ``h`` at pose ``(hp, hq)`` closes its grip: the part it takes hangs on the hand."""
        o = grasp_target(self.state, hp, h)
        self.state.held[h] = o
        if o is None:
            return
        for m in self.state.members(o):
            self._pin(h, m, hp, hq)

    def _pin(self, h, m, hp, hq):
        """Every part of a held sub-assembly hangs on the hand directly (no sagging chain)."""
        rp, rq = relative(hp, hq, *self.state.pose[m])
        cid = self.c.createConstraint(self.hand_body[h], -1, self.body[m], -1, pybullet.JOINT_FIXED,
                                      [0, 0, 0], rp.tolist(), [0, 0, 0], rq.tolist(), [0, 0, 0, 1])
        self.c.changeConstraint(cid, maxForce=300)
        self.grasp_cids[h].append(cid)

    def let_go(self, h):
        """Hand ``h`` opens its grip."""
        for cid in self.grasp_cids[h]:
            self.c.removeConstraint(cid)
        self.grasp_cids[h] = []
        self.state.held[h] = None

    def apply_snap(self, s, hand_poses):
        """Carry out snap ``s``: move the moving sub-assembly onto the fixed one and join them."""
        c = self.c
        for m in self.state.members(s.moving_object):
            p, q = compose(s.delta_pos, s.delta_quat, *self.state.pose[m])
            c.resetBasePositionAndOrientation(self.body[m], p.tolist(), q.tolist())
            self.state.pose[m] = (p, q)
        fo, mo = s.fixed_object, s.moving_object
        v, w = c.getBaseVelocity(self.body[fo])
        for m in self.state.members(mo):
            c.resetBaseVelocity(self.body[m], v, w)
        self.set_collisions(self.state.members(mo), self.state.members(fo), False)
        rp, rq = relative(*self.state.pose[fo], *self.state.pose[mo])
        cid = c.createConstraint(self.body[fo], -1, self.body[mo], -1, pybullet.JOINT_FIXED, [0, 0, 0],
                                 rp.tolist(), [0, 0, 0], rq.tolist(), [0, 0, 0, 1])
        c.changeConstraint(cid, maxForce=400)
        self.snap_cids.append(cid)
        moving = self.state.members(mo)
        self.state.merge(mo, fo)
        for h, o in self.state.held.items():   # the hand holding the fixed part carries the new parts
            if o is not None and self.state.root[o] == self.state.root[fo] and h in hand_poses:
                for m in moving:
                    self._pin(h, m, *hand_poses[h])

    def contacts(self):
        """Touching pairs ``[a, b]`` of parts of different sub-assemblies, sorted."""
        pairs = set()
        for cp in self.c.getContactPoints():
            a, b = self.id_of.get(cp[1]), self.id_of.get(cp[2])
            if a and b and self.state.root[a] != self.state.root[b]:
                pairs.add(tuple(sorted((a, b))))
        hp = self._held_pair()
        if hp:
            for a in hp[0]:
                for b in hp[1]:
                    if self.c.getClosestPoints(self.body[a], self.body[b], self.thr["contact_margin"], -1, -1):
                        pairs.add(tuple(sorted((a, b))))
        return [list(p) for p in sorted(pairs)]


def play_physics(demo: Demo, client: BulletClient | None = None):
    """Frames (spec v1 dicts, z-up) of the demonstration in the PyBullet world."""
    w = PhysicsWorld(demo.scene, demo.thresholds, demo.hands, client)
    c = w.c
    hands = demo.hands
    for _ in range(24):                      # let the parts settle on the table
        c.stepSimulation()
    w.read_poses()
    prev = np.zeros(len(hands), np.int8)
    last: dict[str, tuple] = {}
    frames = []
    t_prev = 0.0
    aiming = Aiming(demo.aims, hands)
    cmd = {h: (demo.hand_pos[0][i], demo.hand_quat[0][i]) for i, h in enumerate(hands)}

    def seen(aim):                       # the mate, and the part in the hand's frame, as they are
        o = w.state.held.get(aim.hand)
        if o is None or w.state.root[o] != w.state.root[aim.part]:
            return aim.mate_pose, aim.part_offset
        return w.state.pose[aim.mate], relative(*cmd[aim.hand], *w.state.pose[aim.part])

    for k in range(len(demo.t)):
        g = demo.grip[k]
        hp, hq = aiming.hand_poses(demo.t[k], demo.hand_pos[k], demo.hand_quat[k], seen)
        for i, h in enumerate(hands):
            c.resetBasePositionAndOrientation(w.hand_body[h], hp[i].tolist(), hq[i].tolist())
            cmd[h] = (hp[i], hq[i])
        n = int(np.clip(round((demo.t[k] - t_prev) / SUBSTEP), 1 if k else 0, 8))
        t_prev = demo.t[k]
        for _ in range(n):
            c.stepSimulation()
        w.read_poses()
        events = []
        opening = [h for i, h in enumerate(hands) if prev[i] == 1 and g[i] == 0]
        if opening:
            for s in plan_snaps(w.state.pose, w.state.conns, w.state.held_state(opening), w.thr,
                                  w.state.connectable):
                w.apply_snap(s, {h: (hp[i], hq[i]) for i, h in enumerate(hands)})
                events.append({"type": "snap", "connectors": [s.moving, s.fixed]})
            for h in opening:
                w.let_go(h)
        for i, h in enumerate(hands):
            if prev[i] == 0 and g[i] == 1:
                w.grasp(h, hp[i], hq[i])
        pair = w._held_pair()
        if pair:
            w.set_collisions(pair[0], pair[1], False)
        else:                                 # re-enable what is no longer held by both hands
            w.restore_collisions()
        prev = g.copy()
        objects = {}
        for o, (p, q) in w.state.pose.items():
            lp = last.get(o)
            if k == 0 or lp is None or np.max(np.abs(lp[0] - p)) > 2e-5 or np.max(np.abs(lp[1] - q)) > 2e-5:
                objects[o] = {"pos": p, "quat": q}
                last[o] = (p, q)
        contacts, connectable = w.contacts(), connectable_of(w.state, hands)
        frames.append(frame_dict(demo.t[k], hands, hp, hq, g, objects, dict(w.state.held), contacts,
                                 connectable, events,
                                 observed_truth(w.state, hands, demo.truth[k], contacts, connectable)))
    if client is None:
        c.disconnect()
    return frames
