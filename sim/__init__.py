"""Simulation: the virtual truss assembly in PyBullet, demonstrators, the UR5 robot."""

# Light imports only (no PyBullet): the world and replay modules import it themselves.
_LAZY = {"SceneError": "scene", "load_scene": "scene", "PERSONS": "demonstrator",
         "Person": "demonstrator", "demonstrate": "demonstrator"}


def __getattr__(name):          # imported on first use: `vrdemo --help` need not load scenes
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(name)
