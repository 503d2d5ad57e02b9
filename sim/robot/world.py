"""The robot's world (imperative shell): a scene's table and parts, the UR5, its cameras, the snap.

The table and the parts are built exactly as for the people
(:class:`vrdemo.sim.world.PhysicsWorld`, with no hands); the :class:`Arm`
stands on its pedestal beyond the table; :class:`Perception` sees the parts
through :func:`table_cameras`. The connector mechanism is the people's:
when the gripper opens on a part (the arm's ``held`` goes from a body to
None), :func:`vrdemo.sim.scene.snap.plan_snaps` decides, with the released part
in the opening "hand" and every other sub-assembly held by the world (the
table is the robot's second hand), whether a connectable pair (equations 1
and 2) snaps; :meth:`PhysicsWorld.apply_snap` applies it, and the joined
pair is recorded in :attr:`RobotWorld.events`.

Only this module's snap and judge code reads the simulator's true poses
(:meth:`RobotWorld.end_state`, the snap hook). The executor is given
:meth:`RobotWorld.robot`: the arm, the perception and the joined pairs.

Start poses: the scene's layout, each part moved by up to ``shift`` m and
turned by up to ``yaw_deg`` about z, drawn from ``numpy.random.default_rng(seed)``
(:func:`start_poses`); seed 0 is the layout itself.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..physics.replay import PICTURE_HEIGHT, PICTURE_WIDTH, picture_camera, render_picture
from ..scene import Scene
from ..scene.snap import HeldState, connectable_pairs, plan_snaps
from ..thresholds import load_thresholds
from ..world import PhysicsWorld, bullet_client
from .arm import Arm
from .camera import Perception, table_cameras
from .check import EndState
from .perception import perturbed_poses

__all__ = ["RobotWorld", "Robot", "start_poses", "trusted", "HOLE_EVERY"]

#: Every how many arm steps the world looks whether a held part's pin meets a hole.
HOLE_EVERY = 4

SETTLE_STEPS = 60


class trusted:
    """Marks a block as the world's own (snap, judge) reading of true poses.

    A client may carry an integer ``trusted`` attribute (a test's guard
    wraps the client and refuses pose reads of parts while it is 0); this
    context manager raises it for the block. Plain clients are untouched.
    """

    def __init__(self, client):
        self.c = client

    def __enter__(self):
        if hasattr(self.c, "trusted"):
            self.c.trusted += 1
        return self.c

    def __exit__(self, *exc):
        if hasattr(self.c, "trusted"):
            self.c.trusted -= 1
        return False


def start_poses(scene: Scene, seed: int = 0, shift: float = 0.03, yaw_deg: float = 15.0) -> dict:
    """Part id -> (pos, quat) at the start: the layout, perturbed with ``seed`` (0: not at all)."""
    if seed == 0 or (shift == 0 and yaw_deg == 0):
        return {p.id: (np.asarray(p.pos, float), np.asarray(p.quat, float)) for p in scene.parts}
    return perturbed_poses(scene.parts, np.random.default_rng(seed), shift=shift, yaw_deg=yaw_deg)


@dataclass(frozen=True)
class Robot:
    """What the executor may use: the arm (proprioception, motion), the camera, and the
    connector mechanism's report of joined pairs (``joined() -> set of frozenset``)."""
    arm: Arm
    perception: Perception
    joined: Callable[[], set]
    sizes: dict
    table_top: float


class RobotWorld:
    """A scene with the UR5, its cameras and the connector mechanism.

    Parameters
    ----------
    scene : Scene
        The scene; its parts start at :func:`start_poses` of ``seed``.
    seed : int
        The start perturbation (0: the layout).
    client : BulletClient, optional
        A PyBullet client (DIRECT by default); the world resets it.
    shift, yaw_deg : float
        The perturbation's bounds (m, degrees).
    """

    def __init__(self, scene: Scene, seed: int = 0, client=None, thresholds: dict | None = None,
                 shift: float = 0.03, yaw_deg: float = 15.0):
        self.seed = seed
        poses = start_poses(scene, seed, shift, yaw_deg)
        parts = tuple(dataclasses.replace(p, pos=tuple(map(float, poses[p.id][0])),
                                          quat=tuple(map(float, poses[p.id][1]))) for p in scene.parts)
        self.scene = dataclasses.replace(scene, parts=parts)
        self.layout = scene
        self.thr = dict(thresholds or load_thresholds())
        self.thr.setdefault("ccc_size", scene.ccc_size)
        self.c = client if client is not None else bullet_client()
        self.world = PhysicsWorld(self.scene, self.thr, hands=(), client=self.c)
        self.events: list[dict] = []
        self._held: int | None = None
        self._open: frozenset = frozenset()     # sub-assemblies (roots) a held pin may pass into
        self._hooks: list = []
        self._steps = 0
        self.arm = Arm(self.c, on_step=self._on_step)
        for b in (self.world.table, *self.world.body.values()):
            self.c.changeDynamics(b, -1, frictionAnchor=1)   # no creep of an assembly resting tipped
        for _ in range(SETTLE_STEPS):
            self.c.stepSimulation()
        self.perception = Perception.from_client(self.c, table_cameras(top=scene.table.top),
                                                 ids=dict(self.world.body),
                                                 sizes={p.id: p.size for p in scene.parts})

    # ------------------------------------------------------------------ the executor's view
    def robot(self) -> Robot:
        """The arm, the camera and the joined pairs: everything the executor is given."""
        events = self.events
        return Robot(self.arm, self.perception,
                     lambda: {frozenset(e["connectors"]) for e in events},
                     {p.id: tuple(p.size) for p in self.layout.parts}, float(self.layout.table.top))

    # ------------------------------------------------------------------ the connector mechanism
    def every(self, n: int, fn: Callable[[], None]) -> None:
        """Call ``fn`` after every ``n``-th step the arm takes (pictures for a video)."""
        self._hooks.append((max(1, int(n)), fn))

    def _on_step(self) -> None:
        self._steps += 1
        for n, fn in self._hooks:
            if self._steps % n == 0:
                fn()
        held = self.arm.held
        was, self._held = self._held, held
        if held is not None and self._steps % HOLE_EVERY == 0:
            self._open_holes(held)
        if was is None or held is not None:
            return
        part = self._part_seen(was)
        if part is None:
            return
        w = self.world
        roots = {w.state.root[o] for o in w.state.pose} - {w.state.root[part]}
        hs = HeldState({"robot": part, **{f"table:{r}": r for r in sorted(roots)}}, ("robot",),
                       dict(w.state.root))
        for s in plan_snaps(w.state.pose, w.state.conns, hs, self.thr):
            w.apply_snap(s, {})
            self.events.append({"type": "snap", "connectors": [s.moving, s.fixed],
                                "t": round(self.arm.sim_time, 4)})
        self._set_open(part, frozenset())   # a part let go unjoined collides again (a joined one never does)

    def _part_seen(self, body: int) -> str | None:
        """The part of ``body`` (None for another body), with every part's true pose read."""
        part = self.world.id_of.get(body)
        if part is not None:
            with trusted(self.c):
                self.world.read_poses()
        return part

    def _open_holes(self, body: int) -> None:
        """The parts are boxes without holes: a held part's pin may go into a mate's hole once
        their connectors' collision cubes meet, aligned (equation 2), as a VR engine lets a
        held part through; collisions between the two sub-assemblies are off while they do."""
        part = self._part_seen(body)
        if part is None:
            return
        st = self.world.state
        others = [o for o in st.pose if st.root[o] != st.root[part]]
        way_in = {**self.thr, "epsilon_d": float(self.thr["ccc_size"])}
        pairs = connectable_pairs(st.pose, st.conns, st.members(part), others, way_in)
        self._set_open(part, frozenset(st.root[fixed.split(".")[0]] for _, _, fixed in pairs))

    def _set_open(self, part: str, roots: frozenset) -> None:
        """Collisions off between ``part``'s sub-assembly and each of ``roots``', back on for the
        others; nothing is switched while the open set stays the same."""
        if roots == self._open:
            return
        w = self.world
        w.restore_collisions()
        for r in roots:
            w.set_collisions(w.state.members(part), w.state.members(r), False)
        self._open = roots

    # ------------------------------------------------------------------ the judge
    def end_state(self) -> EndState:
        """The joined pairs and every part's true pose now (for the judge only)."""
        with trusted(self.c):
            self.world.read_poses()
            poses = {o: (p.copy(), q.copy()) for o, (p, q) in self.world.state.pose.items()}
        return EndState({frozenset(e["connectors"]) for e in self.events}, poses)

    def step(self, seconds: float) -> None:
        """Step the bare world (the arm standing still) for ``seconds`` of simulated time."""
        for _ in range(int(round(seconds / self.arm.dt))):
            self.c.stepSimulation()

    def image(self, width: int = PICTURE_WIDTH, height: int = PICTURE_HEIGHT) -> np.ndarray:
        """An RGB picture of the scene from the person's side, the arm beyond the table.

        Taken with the camera of a replay's snapshot of the person's
        demonstration (:func:`~vrdemo.sim.physics.replay.picture_camera` of
        the scene's table), so the two assemblies compare at the same place
        and scale.
        """
        return render_picture(self.c, picture_camera(self.scene.table, width, height))

    def close(self) -> None:
        self.c.disconnect()
