"""The simulated VR engine's thresholds: the rules' own values (``load_rules``).

The world decides what a closing grip takes (``grasp_radius``), which
connector pairs are connectable (``epsilon_d``, ``epsilon_cos``, and while a
pair stays so ``epsilon_d_keep``, ``epsilon_cos_keep``) and which
parts touch (``contact_margin``) with the same numbers the recogniser uses to
derive ``held``, ``connectable`` and ``contacts`` when a recording leaves them
out, so a recording with and without those fields means the same thing.
"""
from __future__ import annotations

from functools import lru_cache

from ..reasoner.rules import Rules, load_rules

__all__ = ["load_thresholds", "WORLD_THRESHOLDS"]

#: The rules' thresholds the simulated world uses (SI units).
WORLD_THRESHOLDS = ("epsilon_d", "epsilon_cos", "epsilon_d_keep", "epsilon_cos_keep", "grasp_radius",
                    "contact_margin")


@lru_cache(maxsize=1)
def _packaged() -> tuple:
    t = load_rules().thresholds
    return tuple((k, float(getattr(t, k))) for k in WORLD_THRESHOLDS)


def load_thresholds(rules: Rules | None = None) -> dict:
    """The world's thresholds (:data:`WORLD_THRESHOLDS`) of ``rules`` (default: the packaged
    rules), as a new dict.

    >>> load_thresholds()["grasp_radius"]
    0.1
    """
    if rules is None:
        return dict(_packaged())
    return {k: float(getattr(rules.thresholds, k)) for k in WORLD_THRESHOLDS}
