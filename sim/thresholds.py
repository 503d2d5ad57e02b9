"""The world's thresholds, read from the rules' attributes.yaml (never edited here)."""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import yaml

__all__ = ["load_thresholds", "ATTRIBUTES"]

ATTRIBUTES = Path(__file__).resolve().parent.parent / "rules" / "attributes.yaml"


@lru_cache(maxsize=4)
def _read(path: str) -> tuple:
    with open(path, encoding="utf-8") as f:
        doc = yaml.safe_load(f)
    t = doc["thresholds"]
    return tuple((k, float(t[k])) for k in ("epsilon_d", "epsilon_cos", "grasp_radius", "contact_margin"))


def load_thresholds(path=None) -> dict:
    """``epsilon_d``, ``epsilon_cos``, ``grasp_radius``, ``contact_margin`` (SI units)."""
    p = Path(path) if path else ATTRIBUTES
    if not p.exists():   # installed without the rules folder next to sim/
        from importlib.resources import files
        p = Path(str(files("vrdemo.rules") / "attributes.yaml"))
    return dict(_read(str(p)))
