"""Store: 1,000 demonstrations' task graphs into a persistent store, the shipped queries over all of them.

The task graphs are the shipped demonstrations' (``sim/examples``: eleven
recordings), each reasoned once in process and written as N-Triples (what
``vrdemo reason REC --taskgraph plan.nt`` writes), then copied to 1,000 files
(--quick: 100) with renamed demonstration ids: in copy 42 of truss_p1 every
IRI under ``data:truss_p1/`` is under ``data:truss_p1-c0042/`` instead.

Measured:

* ``vrdemo store FOLDER --store DIR`` in a fresh process: every file read,
  checked (one demonstration, which), and the graphs bulk-loaded into a new
  on-disk Oxigraph store. Target: under a minute (wall, Python's start
  included). Then the same again into the filled store, every graph replaced:
  the triple count must not change (its time is INFO: removing a graph from
  the on-disk store costs about as much as loading it).
* ``vrdemo store FOLDER --endpoint URL`` into ``oxigraph serve`` on loopback,
  one Graph Store Protocol PUT a demonstration (INFO; skipped without the
  ``oxigraph`` command).
* Each shipped query over the union of every stored demonstration:
  ``run_query`` on the on-disk store opened read only (what ``vrdemo query
  --store DIR NAME`` runs), median of up to 10 runs after a warm-up. Target:
  under a second each. Through the endpoint: INFO.

Baseline, same run: the same triples bulk-loaded into an in-memory pyoxigraph
Store (the files read, nothing checked, no disk), and each query on it.
The seed is not used: the demonstrations are the shipped ones.
"""
from __future__ import annotations

import math
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import common as C

NAME = "store"
LOAD_TARGET = 60.0
QUERY_TARGET = 1.0


def make_plans(folder: Path, copies: int) -> tuple[int, int, float]:
    """``copies`` plan files in ``folder`` from the shipped demonstrations: (files, triples, seconds to reason)."""
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.taskgraph import task_graph_from_results, task_graph_rdf_text
    from vrdemo.sim.examples import EXAMPLES_DIR
    model, _ = C.get_model()
    t0 = time.perf_counter()
    texts = {}
    for path in sorted(EXAMPLES_DIR.glob("*.jsonl.gz")):
        G = task_graph_from_results([reason(path, model)], model.rules)
        texts[G.graph["rec_id"]] = task_graph_rdf_text(G, fmt="nt")
    seconds = time.perf_counter() - t0
    names, triples = sorted(texts), 0
    for k in range(copies):
        base = names[k % len(names)]
        text = texts[base].replace(f"/data/{base}/", f"/data/{base}-c{k:04d}/")
        assert f"/data/{base}/" not in text
        (folder / f"{base}-c{k:04d}.nt").write_text(text, encoding="utf-8")
        triples += text.count("\n")
    return copies, triples, seconds


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve(location: Path):
    """``oxigraph serve`` on loopback: (process, URL), or (None, why not)."""
    exe = shutil.which("oxigraph")
    if exe is None:
        return None, "no oxigraph command (pip install oxigraph)"
    port = _free_port()
    url = f"http://127.0.0.1:{port}"
    proc = subprocess.Popen([exe, "serve", "--location", str(location), "--bind", f"127.0.0.1:{port}"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            urllib.request.urlopen(f"{url}/query?query=ASK%7B%7D", timeout=1).read()
            return proc, url
        except OSError:
            time.sleep(0.1)
    proc.kill()
    proc.wait()
    return None, "oxigraph serve did not answer"


def _store_command(folder, *where) -> dict:
    return C.run_measured([sys.executable, "-m", "vrdemo", "store", str(folder), *where, "-q"])


def _median(fn, runs: int = 10, budget: float = 10.0) -> tuple[float, int]:
    fn()                                          # warm-up
    ts, t_end = [], time.perf_counter() + budget
    while len(ts) < runs and (not ts or time.perf_counter() < t_end):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), len(ts)


def _same(a: str, b: str) -> bool:
    """Whether two CSV answers hold the same rows, numbers equal to 1e-9 (a sum's last digits
    depend on the order the engine adds in)."""
    def cells(text):
        out = []
        for line in sorted(text.splitlines()):
            row = []
            for c in line.split(","):
                try:
                    row.append(float(c))
                except ValueError:
                    row.append(c)
            out.append(row)
        return out
    ra, rb = cells(a), cells(b)
    return len(ra) == len(rb) and all(
        len(x) == len(y) and all(u == v or (isinstance(u, float) and isinstance(v, float)
                                          and math.isclose(u, v, rel_tol=1e-9, abs_tol=1e-12)) for u, v in zip(x, y))
        for x, y in zip(ra, rb))


def run(quick: bool, seed: int = 0):
    import pyoxigraph as ox
    from vrdemo.reasoner.knowledge.sparql import run_query, shipped_queries, shipped_query
    from vrdemo.reasoner.knowledge.store import EndpointStore, LocalStore, graph_iri, read_rdf_source
    copies = 100 if quick else 1000
    work = Path(tempfile.mkdtemp(prefix="vrdemo-bench-store-", dir=C.CACHE))
    server = None
    try:
        plans, disk = work / "plans", work / "store"
        plans.mkdir()
        n, triples, reasoned = make_plans(plans, copies)

        # baseline: the same triples straight into an in-memory store's default graph (what the union is)
        t0 = time.perf_counter()
        memory = ox.Store()
        memory.bulk_load(b"".join(p.read_bytes() for p in sorted(plans.iterdir())), format=ox.RdfFormat.N_TRIPLES)
        base_load = time.perf_counter() - t0

        first = _store_command(plans, "--store", str(disk))
        again = _store_command(plans, "--store", str(disk))
        with LocalStore.open_read_only(disk) as s:
            counts = s.triples()
        same = len(counts) == n and sum(counts.values()) == len(memory) == triples
        served = None
        proc, url = _serve(work / "served")
        if proc is not None:
            server = proc
            served = _store_command(plans, "--endpoint", url)
        rows = [["reason the shipped demonstrations once (in process)", C.ms(reasoned), "", "", ""],
                [f"vrdemo store: {n:,} plan files into a new on-disk store", f"{first['wall']:.1f} s",
                 f"{first['maxrss_kb'] / 1024:,.0f} MB", f"{base_load / first['wall']:.2f}x",
                 "PASS" if first["rc"] == 0 and first["wall"] < LOAD_TARGET else "FAIL"],
                [f"vrdemo store: the same again (every graph replaced)", f"{again['wall']:.1f} s",
                 f"{again['maxrss_kb'] / 1024:,.0f} MB", f"{base_load / again['wall']:.2f}x",
                 ("INFO" if again["rc"] == 0 and same else "FAIL")],
                ["baseline: the same triples bulk-loaded into an in-memory Store", f"{base_load:.1f} s", "", "1x", ""]]
        if served is not None:
            rows.insert(3, [f"vrdemo store --endpoint (oxigraph serve, loopback, a PUT each)",
                            f"{served['wall']:.1f} s", f"{served['maxrss_kb'] / 1024:,.0f} MB",
                            f"{base_load / served['wall']:.2f}x", "INFO" if served["rc"] == 0 else "FAIL"])
        C.table(f"store: {n:,} demonstrations' task graphs ({triples:,} triples) stored"
                + (" (quick: 100)" if quick else ""),
                ["what", "wall", "peak RSS", "baseline / this", f"< {LOAD_TARGET:.0f} s"], rows,
                ["wall: the whole command in a fresh process (Python's start and imports included); "
                 f"after storing twice the store holds {len(counts):,} graphs, {sum(counts.values()):,} triples "
                 f"({'as stored once' if same else 'NOT as stored once'})."
                 + ("" if served is not None else f" Endpoint skipped: {url}.")])
        C.target(NAME, f"store {n:,} task graphs", f"{first['wall']:.1f} s", f"< {LOAD_TARGET:.0f} s",
                 first["rc"] == 0 and first["wall"] < LOAD_TARGET, first["stderr"][-80:] if first["rc"] else "")
        C.target(NAME, "store them again: every graph replaced, none doubled", f"{sum(counts.values()):,} triples",
                 f"{triples:,} triples", again["rc"] == 0 and same, f"in {again['wall']:.1f} s")

        local = LocalStore.open_read_only(disk)
        endpoint = EndpointStore(url, timeout=120) if served is not None and served["rc"] == 0 else None
        qrows = []
        some = read_rdf_source(sorted(plans.iterdir())[0]).demonstration
        for name in shipped_queries():
            text = shipped_query(name)
            bind = {"step": f"data:{some}/step/3"} if name == "steps_depending_on" else None
            answer = run_query(local, text, fmt="csv", bindings=bind)
            n_rows = answer.count("\n") - 1
            same_rows = _same(run_query(memory, text, fmt="csv", bindings=bind), answer)
            t_disk, runs = _median(lambda: run_query(local, text, bindings=bind))
            t_mem, _ = _median(lambda: run_query(memory, text, bindings=bind))
            t_end = None
            if endpoint is not None:
                t_end, _ = _median(lambda: run_query(endpoint, text, bindings=bind), runs=5)
            ok = t_disk < QUERY_TARGET and same_rows
            qrows.append([name + (" (?step bound)" if bind else ""), f"{n_rows:,}", C.ms(t_disk), runs,
                          C.ms(t_end) if t_end is not None else "skipped", C.ms(t_mem),
                          "yes" if same_rows else "NO", f"{t_mem / t_disk:.2f}x", "PASS" if ok else "FAIL"])
            C.target(NAME, f"query {name} over {n:,} demonstrations", C.ms(t_disk), f"< {QUERY_TARGET:.0f} s",
                     ok, f"{n_rows:,} rows; in memory {C.ms(t_mem)}")
        local.close()
        C.table(f"store: each shipped query over the union of {n:,} demonstrations",
                ["query", "rows", "on-disk store median", "runs", "endpoint median", "baseline: in-memory Store",
                 "same rows", "baseline / this", f"< {QUERY_TARGET:.0f} s"], qrows,
                ["run_query (what vrdemo query --store DIR NAME runs), the answer as a table; median of up to "
                 "10 runs after one warm-up (the endpoint: 5, over HTTP on loopback)."])
    finally:
        if server is not None:
            server.terminate()
            server.wait()
        shutil.rmtree(work, ignore_errors=True)
