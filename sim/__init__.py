"""Simulation: the virtual truss assembly in PyBullet, demonstrators, the UR5 robot."""
