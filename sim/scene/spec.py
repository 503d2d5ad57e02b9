"""What a scene is made of: parts with their connectors, the table, the task steps.

Connector geometry follows the paper's connector mechanism (section 3.2) and
the recording format: a connector is the reasoner's
:class:`~vrdemo.reasoner.records.Connector` (``pos`` in the part's own frame,
``forward`` its own z axis, ``up`` its own y axis, and ``kind``). Two
connectors mate when their frames coincide in world: a rod end's ``forward``
points out of the rod, a node's ``forward`` points into the node, so both
point the same way at the joint. :data:`MATCHES` says which kinds mate.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...reasoner.records import Connector

__all__ = ["PartSpec", "Table", "Step", "Scene", "MATCHES", "CONNECTOR_KINDS"]

#: Which connector kinds snap together (a pin into a hole, a screw into a thread).
MATCHES = frozenset({("pin", "hole"), ("hole", "pin"), ("screw", "thread"), ("thread", "screw")})
CONNECTOR_KINDS = frozenset(k for k, _ in MATCHES)


@dataclass(frozen=True)
class PartSpec:
    """A part: a box of ``size`` (m) and ``mass`` (kg) at its start pose, with connectors."""
    id: str
    type: str
    size: tuple[float, float, float]
    mass: float
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    connectors: tuple[Connector, ...] = ()
    color: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)

    @property
    def half(self) -> np.ndarray:
        """Half extents of the box."""
        return np.asarray(self.size, float) / 2.0

    def connector(self, cid: str) -> Connector:
        """The connector ``cid`` of this part (``KeyError`` naming ``part.connector``)."""
        for c in self.connectors:
            if c.id == cid:
                return c
        raise KeyError(f"{self.id}.{cid}")


@dataclass(frozen=True)
class Table:
    """The table top: centre (x, y) and size (m), height of its top face."""
    centre: tuple[float, float]
    size: tuple[float, float]
    top: float


@dataclass(frozen=True)
class Step:
    """``join``: bring ``bring`` (object.connector, from the table) onto ``onto``
    (held by the other hand); ``put_down``: lay the held assembly at ``at``;
    ``stack``: build a tower of ``height`` of the parts ``blocks``, in an order
    the person draws (:func:`~vrdemo.sim.humans.script.stack_step`)."""
    kind: str
    bring: str = ""
    onto: str = ""
    at: tuple[float, float] = (0.0, 0.0)
    yaw_deg: float = 0.0
    blocks: tuple[str, ...] = ()
    height: int = 0


@dataclass(frozen=True)
class Scene:
    """A scene: its parts, the table, the task steps and where the person stands.

    ``person_x`` is the person's position along x (m), ``meet_height`` how high
    above the table the hands bring parts together, ``ccc_size`` the edge of
    each connector's collision cube (m).
    """
    name: str
    path: str
    task: str
    table: Table
    parts: tuple[PartSpec, ...]
    steps: tuple[Step, ...] = ()
    person_x: float = -0.55
    meet_height: float = 0.40
    ccc_size: float = 0.02
    extra: dict = field(default_factory=dict, compare=False)

    def part(self, pid: str) -> PartSpec:
        """The part ``pid`` (``KeyError`` when there is none)."""
        for p in self.parts:
            if p.id == pid:
                return p
        raise KeyError(pid)

    @property
    def ids(self) -> tuple[str, ...]:
        """The parts' ids in scene order."""
        return tuple(p.id for p in self.parts)
