"""One call from (scene, person, seed) to a recording file: the simulator's pipeline.

scene (:mod:`.scene`) -> a person's demonstration (:mod:`.humans`) -> a world
that plays it into frames (:mod:`.physics`: kinematic, or PyBullet) -> the
recording (:mod:`.recorder`).
"""
from __future__ import annotations

from pathlib import Path

from .humans import demonstrate, get_person
from .humans.styles import get_style
from .recorder import header_for, write_recording
from .scene import Scene, load_scene
from .thresholds import load_thresholds

__all__ = ["record", "frames_for"]


def frames_for(scene: Scene, person, seed: int, *, physics: bool = False, thresholds=None,
               style="reference"):
    """The demonstration and its frames (format v1 dicts, z-up) in the kinematic or PyBullet world."""
    demo = demonstrate(scene, person, seed, thresholds=thresholds or load_thresholds(), style=style)
    if physics:
        from .physics.bullet import play_physics      # PyBullet only when asked for
        return demo, play_physics(demo)
    from .physics.kinematic import play_kinematic
    return demo, play_kinematic(demo)


def record(scene, person, seed: int, out, physics: bool = True, *, axes: str = "z-up",
           omit=(), precision: int = 6, style="reference") -> Path:
    """Simulate a person demonstrating ``scene`` in ``style`` (:mod:`.humans.styles`) and write the
    recording to ``out``; the fields in ``omit`` and the style's are left out."""
    sc = scene if isinstance(scene, Scene) else load_scene(scene)
    p = get_person(person)
    st = get_style(style)
    demo, frames = frames_for(sc, p, seed, physics=physics, style=st)
    world = "pybullet" if physics else "kinematic"
    src = f"vrdemo.sim ({world} world); scene {sc.name}; person {p.id}; seed {int(seed)}"
    if st.name != "reference":
        src += f"; style {st.name}"
    return write_recording(out, header_for(demo.scene, rate_hz=90.0, hands=demo.hands, source=src), frames,
                           precision=precision, omit=tuple(omit) + st.omit, axes=axes)
