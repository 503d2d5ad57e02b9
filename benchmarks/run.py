"""Benchmarks of vrdemo: one entry point.

    python benchmarks/run.py [--quick] [--only NAME[,NAME...]] [--seed N]

NAME: streaming, tree, reason, facts, batch, sparql, store, crosscheck, sim, robot, camera, execute, import, live, live_robot. Each benchmark
prints its table (measured figure, target, ratio against a baseline measured
in the same run); a summary of every target with PASS/FAIL comes last.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
import time
import traceback

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common as C  # noqa: E402

#: Each benchmark's module and function, in the order they run.
RUNNERS = {"streaming": ("bench_streaming", "run"), "tree": ("bench_tree", "run"),
           "reason": ("bench_reason", "run"), "facts": ("bench_reason", "run_facts"),
           "batch": ("bench_batch", "run"),
           "sparql": ("bench_sparql", "run"), "store": ("bench_store", "run"), "crosscheck": ("bench_crosscheck", "run"),
           "sim": ("bench_sim", "run"), "robot": ("bench_robot", "run"), "camera": ("bench_camera", "run"),
           "execute": ("bench_execute", "run"), "import": ("bench_import", "run"), "live": ("bench_live", "run"),
           "live_robot": ("bench_live", "run_robot")}
ORDER = list(RUNNERS)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes (about 2 minutes), scaled figures marked")
    ap.add_argument("--only", default="", help="comma-separated benchmark names: " + ", ".join(ORDER))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    only = [x.strip() for x in args.only.split(",") if x.strip()] or ORDER
    unknown = [x for x in only if x not in ORDER]
    if unknown:
        ap.error(f"unknown benchmark(s) {', '.join(unknown)} (known: {', '.join(ORDER)})")
    C.CACHE.mkdir(parents=True, exist_ok=True)
    print(f"# vrdemo benchmarks ({'quick' if args.quick else 'full'}), seed {args.seed}, "
          f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, cache {C.CACHE}")
    t_all = time.perf_counter()
    timings = []
    reason_info = None
    for name in ORDER:
        if name not in only:
            continue
        t0 = time.perf_counter()
        try:
            module, function = RUNNERS[name]
            m = importlib.import_module(module)
            if name == "facts":            # the facts benchmark reuses the reason benchmark's recordings
                getattr(m, function)(args.quick, args.seed, reason_info)
            else:
                out = getattr(m, function)(args.quick, args.seed)
                if name == "reason":
                    reason_info = out
        except Exception as e:  # noqa: BLE001 - one broken benchmark must not hide the others
            traceback.print_exc()
            C.target(name, "benchmark run", f"ERROR: {type(e).__name__}: {str(e)[:100]}", "", False)
        timings.append((name, time.perf_counter() - t0))
    rows = [[r["bench"], r["what"], r["measured"], r["target"],
             "INFO" if r.get("info") else "SKIP" if r["ok"] is None else ("PASS" if r["ok"] else "FAIL"), r["note"]] for r in C.RESULTS]
    total = time.perf_counter() - t_all
    C.table(f"summary ({'quick' if args.quick else 'full'} run, {total:,.0f} s: "
            + ", ".join(f"{n} {t:.0f} s" for n, t in timings) + ")",
            ["benchmark", "what", "measured", "target", "result", "note"], rows)
    return 0 if all(r["ok"] is not False for r in C.RESULTS) else 1


if __name__ == "__main__":
    sys.exit(main())
