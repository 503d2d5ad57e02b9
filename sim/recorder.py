"""Write recordings in format v1 (docs/recording-format.md).

JSON Lines, gzip when the name ends in ``.gz`` (mtime 0, so the same inputs
give the same bytes), numbers rounded, written to a temporary file in the
target folder and renamed into place. Frames come in as dicts in z-up axes;
with ``axes="unity"`` positions, rotations and the header's connector
geometry are converted to Unity's left-handed y-up axes (the inverse of the
reader's RUF to FLU mapping).
"""
from __future__ import annotations

import gzip
import json
import math
from pathlib import Path
from typing import Iterable

import numpy as np

from ..reasoner.atomic import atomic_write
from ..reasoner.geometry import unity_quat_to_flu, unity_to_flu
from .scene import Scene

__all__ = ["header_for", "write_recording"]


def header_for(scene: Scene, *, rate_hz: float = 90.0, hands=("left", "right"), source: str = "",
               axes: str = "z-up") -> dict:
    """The header of a recording of ``scene`` (format v1): objects with sizes and connectors."""
    objs = []
    for p in scene.parts:
        o = {"id": p.id, "type": p.type, "size": list(p.size)}
        if p.connectors:
            o["connectors"] = [{"id": c.id, "pos": list(c.pos), "forward": list(c.forward),
                                "up": list(c.up)} for c in p.connectors]
        objs.append(o)
    return {"format": "vr-demonstration", "version": 1, "rate_hz": rate_hz, "axes": axes,
            "hands": list(hands), "objects": objs, "task": scene.task, "source": source}


def _r(x, nd):
    v = round(float(x), nd) + 0.0          # + 0.0: no negative zero
    if not math.isfinite(v):
        raise ValueError(f"non-finite number {x!r} in a recording")
    return v


def _clean(obj, nd):
    if isinstance(obj, dict):
        return {k: _clean(v, nd) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v, nd) for v in obj]
    if isinstance(obj, np.ndarray):
        return [_clean(v, nd) for v in obj.tolist()]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return _r(obj, nd)
    return obj


def _unity_header(h: dict) -> dict:
    h = json.loads(json.dumps(h))
    h["axes"] = "unity"
    for o in h["objects"]:
        if "size" in o:
            o["size"] = unity_to_flu(o["size"], inverse=True, extents=True)    # along Unity's x, y, z
        for c in o.get("connectors", []):
            for k in ("pos", "forward", "up"):
                c[k] = unity_to_flu(c[k], inverse=True)
    return h


def _unity_frame(f: dict) -> dict:
    g = dict(f)
    g["hands"] = {h: {**v, "pos": unity_to_flu(v["pos"], inverse=True),
                      "quat": unity_quat_to_flu(v["quat"], inverse=True)}
                  for h, v in f["hands"].items()}
    if "objects" in f:
        g["objects"] = {o: {"pos": unity_to_flu(v["pos"], inverse=True),
                            "quat": unity_quat_to_flu(v["quat"], inverse=True)}
                        for o, v in f["objects"].items()}
    return g


def write_recording(path, header: dict, frames: Iterable[dict], *, precision: int = 6,
                    omit: Iterable[str] = (), axes: str = "z-up") -> Path:
    """Write ``header`` and ``frames`` to ``path`` atomically; returns the path."""
    path = Path(path)
    omit = set(omit)
    if axes == "unity":
        header = _unity_header(header)
    lines = [json.dumps(_clean(header, 9), separators=(",", ":"))]
    for f in frames:
        if omit:
            f = {k: v for k, v in f.items() if k not in omit}
        if axes == "unity":
            f = _unity_frame(f)
        lines.append(json.dumps(_clean(f, precision), separators=(",", ":")))
    data = ("\n".join(lines) + "\n").encode("utf-8")
    if path.name.endswith(".gz"):
        import io
        buf = io.BytesIO()
        with gzip.GzipFile(filename="", mode="wb", fileobj=buf, mtime=0, compresslevel=9) as gz:
            gz.write(data)
        data = buf.getvalue()
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, "wb") as fh:
        fh.write(data)
    return path
