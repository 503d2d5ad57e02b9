"""11. Many recordings at once: ``vrdemo reason FOLDER --out OUT --segments`` with 1 and 2 workers.

The recordings: 200 made by the simulator (kinematic world,
``record(scene, person, seed, path, physics=False)``), the small truss (one
node, two rods), persons 1..8, seeds 0..24 (--quick: 40, seeds 0..4), cached
in ``batch_truss_small_v1/`` of the cache folder (made on first use, on all
cores).

Measured in one run, each command in a fresh process:

* the batch with ``--workers 1`` (in the command's own process, no Dask) and
  ``--workers 2`` (a local Dask cluster of two worker processes, one thread
  each): the whole command's wall time, and its batch phase, from the first
  recording handed out to the last result in (``--verbose`` says it). The
  batch phase leaves out what a batch pays once, however many recordings it
  has: Python's start, imports, the model, the cluster's start and each
  worker's warm-up (numba's kernels are loaded on first use: each worker
  reasons one shipped example first). Target: batch phase with 1 worker /
  with 2 >= 1.7. Best of 2 runs each (--quick: 1), alternated.
* the cost of a recording: the batch's worker-seconds a recording (batch
  phase x workers / recordings; Dask's scheduling, the results' transfer and
  the two workers sharing the machine with the scheduler included), against
  what one ``vrdemo reason REC --segments S.json`` spends on a recording: the
  command line's ``main()`` timed in a fresh process after its start-up
  (imports, the model loaded once, the same warm-up), on every 5th recording
  (median of 3 each), scaled to the batch's mean recording by frames. What a
  single command pays to start (about 2 s: Python, imports, the model, numba's
  kernels) is its own, not a recording's. Target: the batch's <= 1.15 x the
  single command's.

Baseline (same run): the single command's cost of a recording; and the
machine's own scaling for this work, without Dask: the same single command run
in two processes at once, each on the same recordings, whose cost of a
recording against one process alone says what two cores give here (2x on two
free cores; less where the two share a physical core or memory bandwidth, or
the machine is busy). The scaling target is measured against 1.7 all the same.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import common as C

NAME = "batch"
T_SCALING = 1.7
T_COST = 1.15
SCENE = "truss_small"

SINGLE = r"""
import contextlib, io, json, os, statistics, sys, tempfile, time
import vrdemo.cli as cli
from vrdemo.batch import WARM_UP_EXAMPLE
from vrdemo.reasoner.pipeline import reason
from vrdemo.sim.examples import example_path
model = cli._model(cli.build_parser().parse_args(["reason", "x"]), extend=True)
reason(example_path(WARM_UP_EXAMPLE), model)            # the warm-up each batch worker does
cli._model = lambda args, extend=False: model            # loaded once: the command's start-up
out = os.path.join(tempfile.mkdtemp(), "s.json")
reps, res = int(sys.argv[1]), {}
for p in sys.argv[2:]:
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            code = cli.main(["reason", p, "--segments", out])
        ts.append(time.perf_counter() - t0)
        assert code == 0, code
    res[p] = statistics.median(ts)
print(json.dumps(res))
"""


def _make(job):
    person, seed, path = job
    from vrdemo.sim.record import record
    record(SCENE, person, seed, path, physics=False)        # written whole or not at all
    return path


def recordings(quick: bool) -> tuple[Path, float | None]:
    """The folder of simulated recordings (made when missing); seconds spent making them."""
    seeds = range(5 if quick else 25)
    folder = C.CACHE / "batch_truss_small_v1"
    folder.mkdir(parents=True, exist_ok=True)
    jobs = [(person, seed, folder / f"{SCENE}_p{person}_s{seed}.jsonl.gz")
            for seed in seeds for person in range(1, 9)]
    missing = [j for j in jobs if not j[2].exists()]
    if not missing:
        return folder, None
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=os.cpu_count() or 1) as ex:
        list(ex.map(_make, missing))
    return folder, time.perf_counter() - t0


def _subset(folder: Path, quick: bool) -> Path:
    """A folder of links to the recordings of this run (quick: seeds 0..4 of the 200)."""
    n_seeds = 5 if quick else 25
    names = [f"{SCENE}_p{person}_s{seed}.jsonl.gz" for seed in range(n_seeds) for person in range(1, 9)]
    sub = Path(tempfile.mkdtemp(prefix="vrdemo-bench-batch-in-", dir=C.CACHE))
    for n in names:
        os.symlink(folder / n, sub / n)
    return sub


def _batch(folder: Path, workers: int) -> dict:
    out = Path(tempfile.mkdtemp(prefix="vrdemo-bench-batch-out-", dir=C.CACHE))
    cmd = [sys.executable, "-m", "vrdemo", "reason", str(folder), "--out", str(out), "--segments",
           "--workers", str(workers), "-v"]
    try:
        t0 = time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if r.returncode != 0:
            raise RuntimeError(f"vrdemo reason failed ({r.returncode}): {r.stderr[-2000:]}")
        ready = float(re.search(r"^ready in ([\d.]+) s", r.stderr, re.M).group(1))
        m = re.search(r"^batch: ([\d,]+) recordings, ([\d,]+) frames in ([\d.]+) s", r.stderr, re.M)
        n, frames, phase = int(m.group(1).replace(",", "")), int(m.group(2).replace(",", "")), float(m.group(3))
        per = {line.rsplit(": ", 1)[0]: int(re.search(r": ([\d,]+) frames", line).group(1).replace(",", ""))
               for line in r.stdout.splitlines() if line.strip()}
        written = sum(1 for _ in out.iterdir())
    finally:
        shutil.rmtree(out, ignore_errors=True)
    if written != n:
        raise RuntimeError(f"{written} segment files written for {n} recordings")
    return dict(wall=wall, ready=ready, phase=phase, n=n, frames=frames, per=per)


def _single(paths: list[str], reps: int, at_once: int = 1) -> list[dict]:
    """The single command's seconds a recording, in ``at_once`` processes started together."""
    procs = [subprocess.Popen([sys.executable, "-c", SINGLE, str(reps), *paths], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(at_once)]
    out = []
    for proc in procs:
        stdout, stderr = proc.communicate()
        if proc.returncode != 0:
            raise RuntimeError(f"the single command failed: {stderr[-2000:]}")
        out.append(json.loads(stdout.strip().splitlines()[-1]))
    return out


def run(quick: bool, seed: int = 0):
    del seed                                   # the recordings' seeds are fixed: the cache is reused
    src, made = recordings(quick)
    folder = _subset(src, quick)
    reps = 1 if quick else 2
    try:
        runs = {1: [], 2: []}
        for _ in range(reps):
            for w in (1, 2):
                runs[w].append(_batch(folder, w))
        best = {w: min(rs, key=lambda d: d["phase"]) for w, rs in runs.items()}
        per_frames = best[1]["per"]
        sample = sorted(per_frames)[::5]
        [single] = _single(sample, 3)
        pair = _single(sample, 3, at_once=2)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    n, frames = best[1]["n"], best[1]["frames"]
    minutes = frames / 90.0 / 60.0
    mean_frames = frames / n
    single_cost = sum(single.values()) / sum(per_frames[p] for p in single) * mean_frames
    rows = []
    for w in (1, 2):
        d = best[w]
        cost = d["phase"] * w / n
        rows.append([f"--workers {w}" + (" (this process, no Dask)" if w == 1 else " (local Dask cluster)"),
                     f"{d['wall']:.2f} s", f"{d['ready']:.2f} s", f"{d['phase']:.2f} s",
                     f"{d['frames'] / d['phase']:,.0f}", f"{cost * 1e3:.1f} ms", f"{cost / single_cost:.2f}x"])
    rows.append([f"one vrdemo reason REC, after its start-up ({len(single)} recordings, median of 3)", "", "",
                 "", f"{mean_frames / single_cost:,.0f}", f"{single_cost * 1e3:.1f} ms", "1.00x"])
    scaling = best[1]["phase"] / best[2]["phase"]
    shared = sum(sum(d.values()) for d in pair) / 2 / sum(single.values())
    machine = 2 / shared
    rows.append([f"two of that command at once, no Dask (the machine's own scaling)", "", "", "",
                 f"{mean_frames / (single_cost * shared):,.0f}", f"{single_cost * shared * 1e3:.1f} ms",
                 f"{shared:.2f}x"])
    whole = best[1]["wall"] / best[2]["wall"]
    cost2 = best[2]["phase"] * 2 / n / single_cost
    made_s = f"made in {made:.0f} s" if made else "cached"
    C.table(f"batch: {n} recordings, {frames:,} frames ({minutes:.0f} minutes of demonstration, {made_s})"
            + (" (quick)" if quick else ""),
            ["what", "whole command", "start-up", "batch phase", "frames/s", "a recording", "vs one command"],
            rows,
            [f"scaling, batch phase 1 worker / 2 workers: {scaling:.2f}x (target >= {T_SCALING}); whole "
             f"command: {whole:.2f}x; two single commands at once: {machine:.2f}x (this machine's own "
             f"scaling for this work, the most 2 workers could give)",
             f"a recording: worker-seconds of the batch phase / recordings; mean recording {mean_frames:,.0f} "
             f"frames ({mean_frames / 90:.1f} s); best of {reps} runs each"])
    C.target(NAME, "batch phase, 1 worker / 2 workers" + (" (quick)" if quick else ""), f"{scaling:.2f}x",
             f">= {T_SCALING}x", scaling >= T_SCALING)
    C.target(NAME, "a recording's cost, 2 workers vs one vrdemo reason", f"{cost2:.2f}x", f"<= {T_COST}x",
             cost2 <= T_COST)
    C.target(NAME, "whole command, 1 worker / 2 workers", f"{whole:.2f}x", "", None, info=True)
    C.target(NAME, "this machine: two single commands at once / one", f"{machine:.2f}x", "", None, info=True)
    return dict(best=best, single_cost=single_cost, scaling=scaling, cost2=cost2, machine=machine)


if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    run("--quick" in sys.argv)
