"""Recognition accuracy where it was not tuned: the simulated people's styles, held out, and recordings
made elsewhere. Prints markdown tables (docs/accuracy.md quotes them).

    python benchmarks/accuracy.py styles            # 8 styles x 8 people, tuned on some, held out on the rest
    python benchmarks/accuracy.py edges             # movement edges against synthetic truth, per speed profile
    python benchmarks/accuracy.py other DIR         # recordings with truth from another simulator (not shipped)

``styles`` records the truss scene (PyBullet world) for every style and person with one seed (cached
in ``~/.cache/vrdemo-bench/styles``, or ``VRDEMO_BENCH_CACHE``) and scores:

* tuned on: the styles and people the thresholds and stages were chosen on (reference, gap, profiles,
  tremor; people 1 to 4), against held out: the others (flowing, continuous, layout, bare; people 5 to
  8), per activity, with the gap between them;
* leave one style out and leave one person out: the trees learnt from every other style's (person's)
  recordings, scored on that style's (person's);
* the stage after the trees (the onsets) on and off, on both sets.

Frame scores are given with every frame counted (tolerance 0) and with the frames within 1 and 3
frames of a change of the truth's label left out (``vrdemo evaluate --tolerance``), where a boundary
depends on a threshold the recording format leaves to the reader.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
CACHE = Path(os.environ.get("VRDEMO_BENCH_CACHE", Path.home() / ".cache" / "vrdemo-bench")) / "styles"
TUNED_STYLES = ("reference", "gap", "profiles", "tremor")
HELD_STYLES = ("flowing", "continuous", "layout", "bare")
TUNED_PEOPLE = (1, 2, 3, 4)
HELD_PEOPLE = (5, 6, 7, 8)
TABLE5 = ("Reach", "Take", "Release", "Idle", "Approach", "Revolve", "PinInHole")
TWO_HAND = ("Approach", "Revolve", "PinInHole")
SHOWN = TABLE5 + ("PutSomethingSomewhere",)
TOLERANCES = (0, 1, 3)


def _record(job):
    from vrdemo.sim.record import record
    scene, style, person, seed = job
    path = CACHE / f"{scene}_{style}_p{person}_s{seed}.jsonl.gz"
    if not path.exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        record(scene, person, seed, path, physics=True, style=style)
    return str(path)


def recordings(scene: str, seed: int, workers: int) -> dict:
    """``{(style, person): path}`` for every style and person, recorded once and cached."""
    from vrdemo.sim.humans.styles import STYLES
    jobs = [(scene, st, p, seed) for st in STYLES for p in range(1, 9)]
    with ProcessPoolExecutor(workers) as ex:
        paths = list(ex.map(_record, jobs))
    return {(st, p): path for (_, st, p, _), path in zip(jobs, paths)}


def _reason(args):
    from vrdemo.reasoner.pipeline import reason
    path, model_file, rules_dir = args
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.reasoner.tree import load_model
    rules = load_rules([rules_dir] if rules_dir else ())
    return reason(path, load_model(model_file, rules))


def scores(paths, tolerance: int, model_file=None, rules_dir=None, workers: int = 2):
    """The evaluation report of ``paths`` (one pooled confusion), at ``tolerance``."""
    from vrdemo.reasoner.evaluate import evaluate_recordings
    from vrdemo.reasoner.rules import load_rules
    rules = load_rules([rules_dir] if rules_dir else ())
    with ProcessPoolExecutor(workers) as ex:
        results = dict(zip(paths, ex.map(_reason, [(p, model_file, rules_dir) for p in paths])))
    return evaluate_recordings(paths, lambda p: results[p], rules, tolerance=tolerance).report


def summary(report) -> dict:
    """Per activity (precision %, recall %), the mean recall over table 5's seven, two-hand Idle."""
    per = report.confusion.per_class()
    out = {a: (100 * per[a].precision, 100 * per[a].recall) if a in per else (float("nan"),) * 2 for a in SHOWN}
    out["macro"] = float(np.mean([out[a][1] for a in TABLE5]))
    for k in report.by_kind:
        if k.activity == "Idle" and k.channel == "both":
            out["Idle (two hands)"] = (100 * k.precision, 100 * k.recall)
    return out


def _fmt(x):
    return "-" if x != x else f"{x:.1f}"


def table(title, header, rows):
    print(f"\n### {title}\n")
    print("| " + " | ".join(header) + " |")
    print("| " + " | ".join("---" for _ in header) + " |")
    for r in rows:
        print("| " + " | ".join(str(c) for c in r) + " |")
    sys.stdout.flush()


def _models_without(groups: dict, rules, tmp: Path) -> dict:
    """For each key of ``groups`` (key -> paths), a model learnt from every other group's recordings."""
    from vrdemo.reasoner.tree import save_model, train_model
    from vrdemo.reasoner.tree.training import SampleSet, samples_from_recordings
    per_path = {}
    for paths in groups.values():
        for p in paths:
            per_path[p] = samples_from_recordings([p], rules)[0]
    out = {}
    for key, mine in groups.items():
        merged = SampleSet()
        for p, s in per_path.items():
            if p not in mine:
                for scope, counts in s.counts.items():
                    merged.counts[scope].update(counts)
        path = tmp / f"model_without_{key}.json"
        save_model(train_model(rules, merged, info={"left out": str(key)}), path)
        out[key] = str(path)
    return out


def cmd_styles(a) -> int:
    from vrdemo.reasoner.rules import load_rules
    recs = recordings(a.scene, a.seed, a.workers)
    tuned = [recs[(s, p)] for s in TUNED_STYLES for p in TUNED_PEOPLE]
    held = [recs[(s, p)] for s in HELD_STYLES for p in HELD_PEOPLE]
    print(f"{len(recs)} recordings of the {a.scene} scene, seed {a.seed}: tuned on {len(tuned)} "
          f"({', '.join(TUNED_STYLES)}; people {TUNED_PEOPLE[0]} to {TUNED_PEOPLE[-1]}), held out {len(held)} "
          f"({', '.join(HELD_STYLES)}; people {HELD_PEOPLE[0]} to {HELD_PEOPLE[-1]})")
    for tol in TOLERANCES:
        t, h = summary(scores(tuned, tol, workers=a.workers)), summary(scores(held, tol, workers=a.workers))
        rows = [[act, _fmt(t[act][0]), _fmt(t[act][1]), _fmt(h[act][0]), _fmt(h[act][1]),
                 _fmt(h[act][1] - t[act][1])] for act in list(SHOWN) + ["Idle (two hands)"] if act in t and act in h]
        rows.append(["mean recall, table 5's seven", "", _fmt(t["macro"]), "", _fmt(h["macro"]),
                     _fmt(h["macro"] - t["macro"])])
        table(f"Tuned on and held out, tolerance {tol} frames",
              ["activity", "tuned: precision %", "tuned: recall %", "held out: precision %", "held out: recall %",
               "recall gap (points)"], rows)
    rules = load_rules()
    with tempfile.TemporaryDirectory() as tmp:
        for kind, keys, pick in (("style", list(TUNED_STYLES + HELD_STYLES), lambda k: [recs[(k, p)] for p in range(1, 9)]),
                                 ("person", list(range(1, 9)), lambda k: [recs[(s, k)] for s in TUNED_STYLES + HELD_STYLES])):
            groups = {k: pick(k) for k in keys}
            models = _models_without(groups, rules, Path(tmp))
            for tol in (0, 1):
                rows = []
                for k in keys:
                    s = summary(scores(groups[k], tol, models[k], workers=a.workers))
                    rows.append([k, _fmt(s["macro"])] + [_fmt(s[x][0]) for x in TWO_HAND]
                                + [_fmt(s[x][1]) for x in ("Reach", "Take", "Release", "PutSomethingSomewhere")])
                table(f"Leave one {kind} out (the trees learnt without it), tolerance {tol} frames",
                      [kind, "mean recall %", "Approach precision %", "Revolve precision %", "PinInHole precision %",
                       "Reach recall %", "Take recall %", "Release recall %", "PutSomethingSomewhere recall %"], rows)
        off = Path(tmp) / "no_onsets"
        off.mkdir()
        (off / "attributes.yaml").write_text("version: 1\nthresholds:\n  onset_max_back: 0.0\n")
        for tol in (0, 1, 3):
            rows = []
            for name, rdir in (("the trees alone", str(off)), ("+ onsets (reasoner/onsets.py)", None)):
                t = summary(scores(tuned, tol, rules_dir=rdir, workers=a.workers))
                h = summary(scores(held, tol, rules_dir=rdir, workers=a.workers))
                rows.append([name, _fmt(t["macro"]), _fmt(h["macro"])]
                            + [_fmt(h[x][1]) for x in ("Reach", "Take", "Release", "PutSomethingSomewhere")])
            table(f"The stage after the trees, tolerance {tol} frames",
                  ["stages", "tuned: mean recall %", "held out: mean recall %", "held out: Reach recall %",
                   "Take recall %", "Release recall %", "PutSomethingSomewhere recall %"], rows)
    return 0


def cmd_other(a) -> int:
    """Recordings made elsewhere: scored as held out, per file and pooled."""
    paths = sorted(str(p) for p in Path(a.folder).glob("*.jsonl*"))
    if not paths:
        print(f"{a.folder}: no recordings", file=sys.stderr)
        return 2
    for tol in TOLERANCES:
        rows = []
        for group in [[p] for p in paths] + [paths]:
            s = summary(scores(group, tol, workers=a.workers))
            name = Path(group[0]).name.split(".")[0] if len(group) == 1 else "all"
            rows.append([name, _fmt(s["macro"])] + [_fmt(s[x][0]) for x in TWO_HAND]
                        + [_fmt(s[x][1]) for x in TABLE5])
        table(f"Recordings from another simulator, tolerance {tol} frames",
              ["recording", "mean recall %", "Approach precision %", "Revolve precision %", "PinInHole precision %"]
              + [f"{x} recall %" for x in TABLE5], rows)
    return 0


# ----------------------------------------------------------------------------------- edges

def _profile(name):
    from vrdemo.sim.humans.styles import PROFILES, _trapezoid
    if name == "sine":
        return lambda t: (1 - np.cos(np.pi * np.clip(t, 0, 1))) / 2
    if name == "brisk":
        return lambda t: _trapezoid(t, 0.1)
    return PROFILES[name]


def _edge_recording(path, profile, amplitude, duration, jitter, tremor, hz, rng):
    """A recording of an empty open hand moving ``amplitude`` m in ``duration`` s between rests; returns
    the frame indices where the movement begins and ends."""
    import json
    rate, before, after = 90.0, 0.8, 0.8
    n = int((before + duration + after) * rate)
    t = np.cumsum(np.clip(1 + rng.normal(0, 0.06, n), 0.5, 1.6)) / rate
    s = _profile(profile)(np.clip((t - before) / duration, 0, 1))
    d = rng.normal(0, 1, 3)
    d /= np.linalg.norm(d)
    p = np.array([0.3, 0.2, 1.0]) + (amplitude * s)[:, None] * np.array([0.0, -1.0, 0.0])
    p = p + tremor * np.sin(2 * np.pi * hz * t + rng.uniform(0, 6.28))[:, None] * d
    p = p + np.clip(rng.normal(0, jitter, (n, 3)), -3 * jitter, 3 * jitter)
    header = {"format": "vr-demonstration", "version": 1, "rate_hz": rate, "hands": ["right"],
              "objects": [{"id": "block", "type": "block", "size": [0.05, 0.05, 0.05]}]}
    lines = [json.dumps(header)]
    for k in range(n):
        f = {"t": round(float(t[k]), 6), "hands": {"right": {"pos": [round(float(x), 6) for x in p[k]],
                                                            "quat": [0, 0, 0, 1], "grip": 0}}}
        if k == 0:
            f["objects"] = {"block": {"pos": [0.3, 0.9, 0.8], "quat": [0, 0, 0, 1]}}   # behind the hand
        lines.append(json.dumps(f))
    Path(path).write_text("\n".join(lines) + "\n")
    return int(np.searchsorted(t, before)), int(np.searchsorted(t, before + duration))


def cmd_edges(a) -> int:
    """Where a movement's label begins and ends against where the hand begins and stops moving."""
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.reasoner.tree import load_model
    model = load_model(None, load_rules())
    rng = np.random.default_rng(a.seed)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for prof in ("minjerk", "sine", "early", "late", "trapezoid", "brisk"):
            starts, ends = [], []
            for amp in (0.05, 0.15, 0.40):
                for dur in (0.4, 0.8, 1.4):
                    for jit, tre, hz in ((0.0005, 0.0003, 9.0), (0.0012, 0.0006, 10.0), (0.0008, 0.0016, 5.0)):
                        path = Path(tmp) / "m.jsonl"
                        k0, k1 = _edge_recording(path, prof, amp, dur, jit, tre, hz, rng)
                        lab = reason(path, model).labels("right")
                        moving = [i for i, x in enumerate(lab) if x == "Release"]   # an empty open hand moving
                        if not moving:
                            starts.append(np.nan)
                            ends.append(np.nan)
                            continue
                        first, last = moving[0], moving[-1] + 1
                        starts.append(first - k0)
                        ends.append(last - k1)
            s, e = np.array(starts, float), np.array(ends, float)
            rows.append([prof, f"{np.nanmedian(s):+.0f}", f"{np.nanmedian(np.abs(s)):.0f}",
                         f"{np.nanpercentile(np.abs(s), 90):.0f}", f"{np.nanmedian(e):+.0f}",
                         f"{np.nanmedian(np.abs(e)):.0f}", f"{np.nanpercentile(np.abs(e), 90):.0f}",
                         str(int(np.isnan(s).sum()))])
    table("A movement's label against the true start and end, frames at 90 Hz (negative: early)",
          ["speed profile", "start: median", "start: median |off|", "start: P90 |off|", "end: median",
           "end: median |off|", "end: P90 |off|", "not seen"], rows)
    print("\n27 movements a profile: 5, 15 and 40 cm; 0.4, 0.8 and 1.4 s; three kinds of noise (jitter 0.5 to "
          "1.2 mm, tremor 0.3 to 1.6 mm at 5 to 10 Hz).")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("styles")
    s.add_argument("--scene", default="truss")
    s.add_argument("--seed", type=int, default=21)
    s.add_argument("--workers", type=int, default=2)
    s.set_defaults(func=cmd_styles)
    o = sub.add_parser("other")
    o.add_argument("folder")
    o.add_argument("--workers", type=int, default=2)
    o.set_defaults(func=cmd_other)
    e = sub.add_parser("edges")
    e.add_argument("--seed", type=int, default=0)
    e.set_defaults(func=cmd_edges)
    a = ap.parse_args(argv)
    return a.func(a)


if __name__ == "__main__":
    sys.exit(main())
