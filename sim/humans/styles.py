"""Styles: how the same task is done, apart from who does it.

A :class:`~.persons.Person` says how fast, steady and handed someone is; a
:class:`Style` says how the task's movements are made and what the recording
keeps of them: the speed profile of every movement, the gap a person leaves
between parts that touch, whether the push into a hole waits for the turn to
come to rest or flows out of it, whether the last centimetres, the turn and
the push are one movement, the tremor's size and frequency, where the parts
lie on the table, and which of the recording's optional fields are written.
Any person can work in any style; the recogniser is tuned on some styles and
people and measured on the others (``docs/accuracy.md``).

Every style keeps the script's meaning: a movement's truth begins in the
frame the hand begins to move and ends in the frame it stops, and the two
hands' truth follows the world's state (:mod:`.truth`).

>>> get_style("flowing").rest_before_push
False
>>> sorted(STYLES)[:3]
['bare', 'continuous', 'flowing']
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Style", "STYLES", "get_style", "PROFILES", "profile"]


# numpy is imported where it is used: the command line reads the style names without it

def _minjerk(t):
    import numpy as np
    t = np.clip(t, 0.0, 1.0)
    return t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)


def _bell(t, peak: float):
    """A position profile whose speed is a beta-shaped bell peaking at ``peak`` of the time.

    The speed ``t^(a-1) (1-t)^(b-1)`` with ``a, b > 2`` starts and ends with
    zero speed and acceleration, as a hand does, and peaks at ``(a-1)/(a+b-2)``.
    Reaching movements are often faster in their first part than their last
    (Plamondon's lognormal model of rapid movements, Biol. Cybern. 72, 1995);
    a peak past the middle is a movement that brakes hard at its target.
    """
    import numpy as np
    a = 2.0 + 4.0 * peak
    b = 2.0 + 4.0 * (1.0 - peak)
    grid = np.linspace(0.0, 1.0, 513)
    v = grid ** (a - 1.0) * (1.0 - grid) ** (b - 1.0)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]))])
    return np.interp(np.clip(t, 0.0, 1.0), grid, x / x[-1])


def _early(t):
    return _bell(t, 0.3)


def _late(t):
    return _bell(t, 0.7)


def _trapezoid(t, ramp: float = 0.25):
    """Constant speed between a smooth rise and fall of ``ramp`` of the time each (a cruise)."""
    import numpy as np
    grid = np.linspace(0.0, 1.0, 513)
    rise = np.clip(grid / ramp, 0.0, 1.0)
    fall = np.clip((1.0 - grid) / ramp, 0.0, 1.0)
    v = np.minimum(_minjerk(rise), _minjerk(fall))     # smooth ramps, no jump in acceleration
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]))])
    return np.interp(np.clip(t, 0.0, 1.0), grid, x / x[-1])


#: Position profiles ``[0, 1] -> [0, 1]`` of one movement, by name.
PROFILES = {"minjerk": _minjerk, "early": _early, "late": _late, "trapezoid": _trapezoid}


def profile(name: str):
    """The position profile ``name`` of :data:`PROFILES`."""
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f"speed profile {name!r}: one of {', '.join(sorted(PROFILES))}") from None


@dataclass(frozen=True)
class Style:
    """How a task's movements are made and what the recording keeps.

    ``profiles``: the speed profiles a movement draws from (each movement one,
    at random); ``turn_gap``: metres (low, high) between the parts' boxes
    while a part is turned into line on its mate; ``rest_before_push``: the
    push into the hole starts after the turn has come to rest (False: it flows
    out of the turn without stopping); ``continuous``: the last centimetres,
    the turn and the push are one movement; ``tremor_scale`` and
    ``tremor_hz``: the person's tremor amplitude times this, at frequencies
    drawn in this range; ``layout``: metres and degrees the parts lie from
    the scene's places (drawn per seed); ``omit``: the recording's optional
    fields left out (the reader then derives them).
    """
    name: str
    profiles: tuple[str, ...] = ("minjerk",)
    turn_gap: tuple[float, float] = (0.0003, 0.0003)
    rest_before_push: bool = True
    continuous: bool = False
    tremor_scale: float = 1.0
    tremor_hz: tuple[float, float] = (8.0, 11.0)
    layout: tuple[float, float] = (0.0, 0.0)
    omit: tuple[str, ...] = ()

    def __post_init__(self):
        for p in self.profiles:
            profile(p)
        if not (0.0 <= self.turn_gap[0] <= self.turn_gap[1] < 0.02):
            raise ValueError(f"style {self.name}: turn_gap must be 0 <= low <= high < 0.02 m")
        if self.tremor_scale < 0 or not (0 < self.tremor_hz[0] <= self.tremor_hz[1]):
            raise ValueError(f"style {self.name}: tremor must be a scale >= 0 and 0 < low <= high Hz")

    def shape(self, rng):
        """One movement's position profile, drawn from :attr:`profiles`."""
        name = self.profiles[int(rng.integers(len(self.profiles)))] if len(self.profiles) > 1 else self.profiles[0]
        return PROFILES[name]

    def gap(self, rng) -> float:
        """The gap kept between the boxes while turning a part, m (drawn per join)."""
        lo, hi = self.turn_gap
        return lo if hi <= lo else float(rng.uniform(lo, hi))

    def place(self, rng) -> tuple[float, float, float]:
        """How far a part lies from its scene place: dx, dy (m) and a turn about z (rad)."""
        dist, deg = self.layout
        if dist <= 0 and deg <= 0:
            return 0.0, 0.0, 0.0
        r = dist * math.sqrt(float(rng.random()))
        a = float(rng.uniform(-math.pi, math.pi))
        return r * math.cos(a), r * math.sin(a), math.radians(float(rng.uniform(-deg, deg)))


#: The styles the simulated people can work in.
STYLES = {s.name: s for s in (
    Style("reference"),
    # parts that touch lie apart by up to the contact margin, as a collider with a skin keeps them
    Style("gap", turn_gap=(0.001, 0.004)),
    # movements that peak early or brake late, or cruise
    Style("profiles", profiles=("early", "late", "trapezoid")),
    # the push into the hole flows out of the turn, with no rest between them
    Style("flowing", rest_before_push=False),
    # the last centimetres, the turn and the push in one movement
    Style("continuous", continuous=True, rest_before_push=False),
    # a slower, larger tremor (an older or tired person: 4-7 Hz, twice the amplitude)
    Style("tremor", tremor_scale=2.0, tremor_hz=(4.0, 7.0)),
    # the parts lie up to 6 cm and 30 degrees from the scene's places
    Style("layout", layout=(0.06, 30.0)),
    # a recording with poses and grips only: held, contacts, connectable and snaps are derived
    Style("bare", omit=("held", "contacts", "connectable", "events")),
)}


def get_style(name: str | Style) -> Style:
    """The style ``name`` of :data:`STYLES` (a :class:`Style` is returned as it is)."""
    if isinstance(name, Style):
        return name
    try:
        return STYLES[name]
    except KeyError:
        raise ValueError(f"style {name!r}: one of {', '.join(sorted(STYLES))}") from None
