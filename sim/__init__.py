"""Simulation: the virtual truss assembly in PyBullet, demonstrators, the UR5 robot."""

# Light imports only (no PyBullet): the world and replay modules import it themselves.
from .scene import SceneError, load_scene  # noqa: E402,F401
from .demonstrator import PERSONS, Person, demonstrate  # noqa: E402,F401
