"""A movement's label begins where the hand sets off and ends where it comes to rest.

Synthetic recordings of an empty open hand moving between two rests, with the two speed profiles a
person and an animation most often follow (minimum jerk, whose speed rises from zero slowly, and a
half-sine, which sets off briskly), tracking noise and tremor: the label (Release: moving, empty,
open) must start and end within a few frames of the true start and end at the median. The trees'
0.3 s window alone spreads both edges by up to half its length (benchmarks/accuracy.py edges gives
the figures per profile; docs/accuracy.md quotes them).
"""
import json

import numpy as np
import pytest

from vrdemo.reasoner.pipeline import reason
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.tree import load_model

PROFILES = {"minjerk": lambda u: u ** 3 * (10 - 15 * u + 6 * u * u),
            "sine": lambda u: (1 - np.cos(np.pi * u)) / 2}


def _recording(path, profile, amplitude, duration, rng):
    rate, before, after = 90.0, 0.8, 0.8
    n = int((before + duration + after) * rate)
    t = np.cumsum(np.clip(1 + rng.normal(0, 0.06, n), 0.5, 1.6)) / rate
    u = np.clip((t - before) / duration, 0, 1)
    p = np.array([0.3, 0.2, 1.0]) + (amplitude * PROFILES[profile](u))[:, None] * np.array([0.0, -1.0, 0.0])
    p = p + 0.0004 * np.sin(2 * np.pi * 9.0 * t)[:, None] * np.array([0.6, 0.0, 0.8])
    p = p + np.clip(rng.normal(0, 0.0007, (n, 3)), -0.0021, 0.0021)
    header = {"format": "vr-demonstration", "version": 1, "rate_hz": rate, "hands": ["right"],
              "objects": [{"id": "block", "type": "block", "size": [0.05, 0.05, 0.05]}]}
    lines = [json.dumps(header)]
    for k in range(n):
        f = {"t": float(t[k]), "hands": {"right": {"pos": p[k].tolist(), "quat": [0, 0, 0, 1], "grip": 0}}}
        if k == 0:
            f["objects"] = {"block": {"pos": [0.3, 0.9, 0.8], "quat": [0, 0, 0, 1]}}   # behind the hand
        lines.append(json.dumps(f))
    path.write_text("\n".join(lines) + "\n")
    return int(np.searchsorted(t, before)), int(np.searchsorted(t, before + duration))


@pytest.mark.parametrize("profile", sorted(PROFILES))
def test_a_movements_label_starts_and_ends_where_the_hand_does(profile, tmp_path):
    model = load_model(None, load_rules())
    rng = np.random.default_rng(4)
    starts, ends = [], []
    for amplitude in (0.05, 0.1, 0.3):
        for duration in (0.5, 1.0, 1.4):
            path = tmp_path / f"{amplitude}_{duration}.jsonl"
            k0, k1 = _recording(path, profile, amplitude, duration, rng)
            labels = reason(path, model).labels("right")
            moving = [i for i, x in enumerate(labels) if x == "Release"]
            assert moving, (amplitude, duration)
            assert set(labels[:k0 - 20]) == {"Idle"} and set(labels[k1 + 30:]) == {"Idle"}
            starts.append(moving[0] - k0)
            ends.append(moving[-1] + 1 - k1)
    # the slowest movements (5 cm in 1.4 s) are under any floor for their first and last frames; the
    # trees' window alone starts them 12 frames late on the mean (minimum jerk; 9 for a half-sine)
    assert np.median(np.abs(starts)) <= 3 and np.mean(np.abs(starts)) <= 6, starts
    assert np.median(np.abs(ends)) <= 6, ends
