"""The shipped example recordings (kinematic world, with ground truth)."""
from __future__ import annotations

from pathlib import Path

from .record import record

__all__ = ["make_examples", "EXAMPLES_DIR"]

EXAMPLES_DIR = Path(__file__).parent / "examples"


def make_examples(out_dir=EXAMPLES_DIR, n_persons: int = 8, seed: int = 0) -> list[Path]:
    """``truss_p{n}.jsonl.gz`` for persons 1..n_persons (the small truss: one node, two
    rods), a screw, one full truss written in Unity axes, and one without the
    optional ``held``/``contacts``/``connectable`` fields."""
    out = Path(out_dir)
    paths = []
    for n in range(1, n_persons + 1):
        paths.append(record("truss_small", n, seed, out / f"truss_p{n}.jsonl.gz", physics=False,
                            precision=5))
    paths.append(record("screw", 1, seed, out / "screw_p1.jsonl.gz", physics=False, precision=5))
    paths.append(record("truss", 6, seed, out / "truss_full_unity_p6.jsonl.gz", physics=False,
                        precision=5, axes="unity"))
    paths.append(record("truss_small", 2, seed + 1, out / "truss_minimal_p2.jsonl.gz", physics=False,
                        precision=5, omit=("held", "contacts", "connectable")))
    return paths


if __name__ == "__main__":   # python -m vrdemo.sim.examples
    for p in make_examples():
        print(p, p.stat().st_size)
