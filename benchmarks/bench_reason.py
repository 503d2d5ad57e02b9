"""3. ``vrdemo reason`` over a one-hour recording, and 4. its ``--facts`` writer.

The recording: the seeded synthetic session (2 hands, 20 objects, 90 Hz,
324,000 frames, spec v1 JSONL, cached in ~/.cache/vrdemo-bench/), in two forms:
sparse (an object is written only in the frames where it moves) and dense
(every object in every frame: the json.loads baseline's worst case).

Each command runs in a fresh process (wall time, and the child's own peak RSS
from ``getrusage(RUSAGE_CHILDREN)`` in a wrapper). Baselines, same run, same
file, each in a fresh process: ``orjson.loads`` of every line (the bar), and
``json.loads`` of every line. The three commands take turns (orjson, json,
reason; three times each, median), so that the machine's load falls on all
of them alike.
Targets: <= 2x orjson.loads, <= 300 MB peak; also <= 15 s and <= 2x json.loads.
Facts: >= 500,000 triples/s, against rdflib ``Graph.add`` + ``serialize`` of
the same triples (on a sample).
--quick uses a 32,400-frame (6 minute) recording; its times are also shown
scaled x10 to one hour (marked "scaled").
"""
from __future__ import annotations

import importlib.util
import statistics
import sys
import tempfile
import time
from pathlib import Path

import common as C

NAME = "reason one hour"
T_WALL, T_RATIO, T_RSS = 15.0, 2.0, 300.0
T_ORJSON = 2.0
T_TRIPLES = 500_000
REPS = 3

#: The baselines: every non-blank line of the file parsed, nothing kept.
JSON_BASELINE = r"""
import json, sys
n = 0
with open(sys.argv[1], encoding="utf-8") as f:
    for line in f:
        if line.strip():
            json.loads(line)
            n += 1
"""
ORJSON_BASELINE = r"""
import orjson, sys
n = 0
with open(sys.argv[1], "rb") as f:
    for line in f:
        if line.strip():
            orjson.loads(line)
            n += 1
"""


def _reader_available() -> bool:
    try:
        import vrdemo.reasoner.recording as r  # noqa: F401
        return hasattr(r, "open_recording")
    except ImportError:
        return False


def _warm(path: Path):
    with open(path, "rb") as f:
        while f.read(1 << 24):
            pass


def _count_lines(path: Path) -> int:
    n = 0
    with open(path, "rb") as f:
        while True:
            b = f.read(1 << 24)
            if not b:
                return n
            n += b.count(b"\n")


def _measured(cmd: list[str], what: str) -> dict:
    r = C.run_measured(cmd)
    if r["rc"] != 0:
        raise RuntimeError(f"{what} failed: {r['stderr']}")
    return r


def measure_reason(quick: bool, seed: int = 0, reps: int | None = None):
    frames = 32_400 if quick else C.ONE_HOUR
    scale = C.ONE_HOUR / frames
    reps = reps or REPS
    if not _reader_available():
        msg = "SKIPPED: vrdemo.reasoner.recording (the reader) is missing"
        C.table("reason one hour", ["what", "result"], [["vrdemo reason", msg]])
        C.target(NAME, "vrdemo reason", msg, f"<= {T_ORJSON:g}x orjson.loads", None)
        return None
    # orjson is the bar's baseline; without it those rows and targets say SKIPPED
    has_orjson = importlib.util.find_spec("orjson") is not None
    mfile = C.model_file()
    py = sys.executable
    rows, info = [], {}
    startup = C.run_measured([py, "-m", "vrdemo", "--version"])
    for dense in (False, True):
        path, gen = C.cached_session(frames, seed, dense)
        size = path.stat().st_size
        _warm(path)
        ob, jb, rs = [], [], []
        for _ in range(reps):                # in turns, so that load falls on each alike
            if has_orjson:
                ob.append(_measured([py, "-c", ORJSON_BASELINE, str(path)], "the orjson baseline"))
            jb.append(_measured([py, "-c", JSON_BASELINE, str(path)], "the json baseline"))
            rs.append(_measured([py, "-m", "vrdemo", "reason", str(path), "--model", str(mfile)], "vrdemo reason"))
        wall = lambda runs: statistics.median(x["wall"] for x in runs)  # noqa: E731
        rss = lambda runs: max(x["maxrss_kb"] for x in runs) / 1024  # noqa: E731
        o_wall = wall(ob) if has_orjson else None
        j_wall, r_wall, r_rss = wall(jb), wall(rs), rss(rs)
        form = "dense" if dense else "sparse"
        info[form] = dict(path=path, o_wall=o_wall, j_wall=j_wall, r_wall=r_wall, r_rss=r_rss, size=size)
        gen_s = f", generated in {gen:.1f} s" if gen else ", cached"
        sc = f" (scaled x{scale:g}: {r_wall * scale:.1f} s)" if quick else ""
        vs_o = lambda w: f"{w / o_wall:.2f}x" if has_orjson else "SKIPPED"  # noqa: E731
        if has_orjson:
            rows.append([f"{form}: orjson.loads every line (baseline)", f"{o_wall:.2f} s", f"{rss(ob):,.0f} MB",
                         "1.00x", f"{o_wall / j_wall:.2f}x", f"{frames:,} frames, {size / 1e6:,.0f} MB{gen_s}"])
        else:
            rows.append([f"{form}: orjson.loads every line (baseline)", "SKIPPED: orjson is not installed",
                         "", "", "", ""])
        rows.append([f"{form}: json.loads every line (baseline)", f"{j_wall:.2f} s", f"{rss(jb):,.0f} MB",
                     vs_o(j_wall), "1.00x", "" if has_orjson else f"{frames:,} frames, {size / 1e6:,.0f} MB{gen_s}"])
        rows.append([f"{form}: vrdemo reason", f"{r_wall:.2f} s", f"{r_rss:,.0f} MB", vs_o(r_wall),
                     f"{r_wall / j_wall:.2f}x", f"{frames / r_wall:,.0f} frames/s{sc}"])
    rows.append(["python -m vrdemo --version (start-up)", f"{startup['wall']:.2f} s",
                 f"{startup['maxrss_kb'] / 1024:,.0f} MB", "", "", "included in the reason times"])
    C.table(f"reason one hour{' (quick: 32,400 frames, scaled x10 where marked)' if quick else ''}",
            ["what", f"wall (median of {reps})", "peak RSS", "vs orjson", "vs json", "notes"], rows,
            [f"targets: <= {T_ORJSON:g}x orjson.loads, <= {T_RSS:.0f} MB peak RSS; also <= {T_WALL:.0f} s "
             f"for 324,000 frames, <= {T_RATIO:g}x json.loads",
             f"runs in turns (orjson, json, reason) x{reps}, each a fresh process"])
    for form, d in info.items():
        if has_orjson:
            ratio = d["r_wall"] / d["o_wall"]
            C.target(NAME, f"{form}: vs orjson.loads", f"{ratio:.2f}x", f"<= {T_ORJSON:g}x", ratio <= T_ORJSON)
        else:
            C.target(NAME, f"{form}: vs orjson.loads", "SKIPPED: orjson is not installed",
                     f"<= {T_ORJSON:g}x", None)
        C.target(NAME, f"{form}: peak RSS" + (" (6 min file)" if quick else ""), f"{d['r_rss']:,.0f} MB",
                 f"<= {T_RSS:.0f} MB", d["r_rss"] <= T_RSS)
        wall = d["r_wall"] * scale
        label = f"{form}: wall" + (" (scaled x10)" if quick else "")
        C.target(NAME, label, f"{wall:.1f} s", f"<= {T_WALL:.0f} s", wall <= T_WALL)
        ratio = d["r_wall"] / d["j_wall"]
        C.target(NAME, f"{form}: vs json.loads", f"{ratio:.2f}x", f"<= {T_RATIO:g}x", ratio <= T_RATIO)
    return info


def measure_facts(quick: bool, info, seed: int = 0):
    name = "facts"
    if info is None or not _reader_available():
        msg = "SKIPPED: the reader is missing"
        C.table("facts", ["what", "result"], [["vrdemo reason --facts", msg]])
        C.target(name, "triples/s", msg, ">= 500,000/s", None)
        return
    from rdflib import Graph
    mfile = C.model_file()
    if "sparse" not in info:                 # run on its own: time the plain pass once
        frames = 32_400 if quick else C.ONE_HOUR
        path, _ = C.cached_session(frames, seed, False)
        _warm(path)
        r = C.run_measured([sys.executable, "-m", "vrdemo", "reason", str(path), "--model", str(mfile)])
        info["sparse"] = dict(path=path, r_wall=r["wall"])
    d = info["sparse"]
    out_dir = Path(tempfile.mkdtemp(prefix="vrdemo-bench-facts-", dir=C.CACHE))
    out = out_dir / "facts.nt"
    try:
        r = C.run_measured([sys.executable, "-m", "vrdemo", "reason", str(d["path"]), "--model",
                            str(mfile), "--facts", str(out)])
        if r["rc"] != 0:
            raise RuntimeError(f"vrdemo reason --facts failed: {r['stderr']}")
        n = _count_lines(out)
        mb = out.stat().st_size / 1e6
        extra = max(r["wall"] - d["r_wall"], 1e-9)
        rate_all = n / r["wall"]
        rate_inc = n / extra
        # rdflib baseline on a sample of the same triples
        k = 20_000 if quick else 100_000
        sample = out_dir / "sample.nt"
        with open(out, encoding="utf-8") as f, open(sample, "w", encoding="utf-8") as g:
            for i, line in enumerate(f):
                if i >= k:
                    break
                g.write(line)
        triples = list(Graph().parse(str(sample), format="nt"))
        t0 = time.perf_counter()
        gr = Graph()
        for tr in triples:
            gr.add(tr)
        t1 = time.perf_counter()
        gr.serialize(str(out_dir / "rdflib.nt"), format="nt", encoding="utf-8")
        t2 = time.perf_counter()
        m = len(triples)
        rdf_rate = m / (t2 - t0)
        rows = [
            ["vrdemo reason --facts facts.nt (whole command)", f"{n:,}", f"{r['wall']:.2f} s",
             f"{rate_all:,.0f}", f"{rate_all / rdf_rate:.1f}x", f"{r['maxrss_kb'] / 1024:,.0f} MB"],
            ["  the facts part alone (minus plain reason)", f"{n:,}", f"{extra:.2f} s",
             f"{rate_inc:,.0f}", f"{rate_inc / rdf_rate:.1f}x", ""],
            [f"rdflib Graph.add + serialize nt (first {m:,} triples)", f"{m:,}", f"{t2 - t0:.2f} s",
             f"{rdf_rate:,.0f}", "1.0x", ""],
            ["  rdflib Graph.add alone", f"{m:,}", f"{t1 - t0:.2f} s", f"{m / (t1 - t0):,.0f}", "", ""],
        ]
        frames = 32_400 if quick else C.ONE_HOUR
        C.table(f"facts ({frames:,}-frame sparse recording, {mb:,.0f} MB of N-Triples)",
                ["what", "triples", "time", "triples/s", "vs rdflib", "peak RSS"], rows,
                [f"rdflib on the whole file would take about {n / rdf_rate:,.0f} s (scaled from the sample).",
                 f"target: >= {T_TRIPLES:,} triples/s (whole command) -> "
                 f"{'PASS' if rate_all >= T_TRIPLES else 'FAIL'}"])
        C.target(name, "triples/s, whole reason --facts", f"{rate_all:,.0f}/s", f">= {T_TRIPLES:,}/s",
                 rate_all >= T_TRIPLES, f"facts part alone {rate_inc:,.0f}/s; rdflib {rdf_rate:,.0f}/s")
    finally:
        for p in out_dir.iterdir():
            p.unlink()
        out_dir.rmdir()


def run(quick: bool, seed: int = 0):
    return measure_reason(quick, seed)


def run_facts(quick: bool, seed: int = 0, info=None):
    measure_facts(quick, info if info is not None else {}, seed)
