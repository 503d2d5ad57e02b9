"""5. SPARQL: each shipped query on the task graph of an hour of assembly.

The task graph is an hour (--quick: six minutes) of truss assembly: the
shipped simulated demonstrations, reasoned in process and laid end to end
with their parts renamed (``assembly_hour``), so every query has something to
find: thousands of steps in one chain, hundreds of pin-in-holes and snaps. It
is loaded once into a pyoxigraph Store with ``load_store`` (N-Triples written
straight from the graph, one subject after another). Each query:
``run_query(store, text)`` median of up to 20 runs (after one warm-up; a query
still running at its time limit is reported as TIMEOUT); ``steps_depending_on``
is bound to the middle step, and to the first (every step depends on it).
Baseline, same run, same graph and query: rdflib's prepared query, result
rows materialised, with the same time limit and RecursionError caught.
Each (engine, query) runs in a forked child so a runaway query can be stopped.
Target: <= 50 ms each, but for the queries across demonstrations (ACROSS), which
are measured here (INFO) and held to their target over a store of 1,000
demonstrations (bench_store.py): on this one graph of 140 demonstrations laid end
to end they see one demonstration of thousands of steps. The seed is not used:
the demonstrations are the shipped ones.
"""
from __future__ import annotations

import multiprocessing as mp
import statistics
import time

import common as C

NAME = "sparql"
TARGET = 0.050
#: The shipped queries that answer across the demonstrations of a store (docs/store.md).
ACROSS = ("joins_per_demonstration", "join_orders", "join_durations", "join_goal_spread")


def _child(conn, fn, runs, budget):
    try:
        n_rows = fn()                                 # warm-up (and the row count)
        ts = []
        t_end = time.perf_counter() + budget
        while len(ts) < runs and (not ts or time.perf_counter() < t_end):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
        conn.send(("ok", ts, n_rows))
    except RecursionError:
        conn.send(("RecursionError", [], None))
    except BaseException as e:                        # noqa: BLE001
        conn.send((f"{type(e).__name__}: {str(e)[:80]}", [], None))
    finally:
        conn.close()


def _timed(fn, runs, budget, limit):
    ctx = mp.get_context("fork")
    a, b = ctx.Pipe(duplex=False)
    p = ctx.Process(target=_child, args=(b, fn, runs, budget))
    t0 = time.perf_counter()
    p.start()
    b.close()
    if a.poll(limit):
        try:
            res = a.recv()
        except EOFError:
            res = ("child died", [], None)
    else:
        res = (f"TIMEOUT > {limit:.0f} s", [], None)
    p.kill() if p.is_alive() else None
    p.join()
    return res, time.perf_counter() - t0


def assembly_hour(frames: int, model):
    """Segments, snaps and header of ``frames`` frames of truss assembly.

    The shipped simulated demonstrations (eight people assembling the small
    truss, the full truss, a screw) are reasoned here, then laid one after
    another, each with its parts renamed (``node_1`` -> ``node_1-r7``), until
    ``frames`` frames: a person assembling one truss after another for an
    hour. Hands carry over from one to the next, so the steps form one chain.
    """
    from dataclasses import replace
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.records import Header
    from vrdemo.sim.examples import EXAMPLES_DIR
    demos = [reason(p, model) for p in sorted(EXAMPLES_DIR.glob("*.jsonl.gz"))]
    segments, snaps, objects = [], [], []
    frame0, t0, k = 0, 0.0, 0
    while frame0 < frames:
        res = demos[k % len(demos)]
        n = max(s.end for s in res.segments) + 1
        dt = max(s.t_end for s in res.segments) + 1.0 / res.header.rate_hz

        def ren(o, k=k):
            return f"{o}-r{k}" if o else o
        for s in res.segments:
            segments.append(replace(s, start=s.start + frame0, end=s.end + frame0, t_start=s.t_start + t0,
                                    t_end=s.t_end + t0, object_in_hand=ren(s.object_in_hand),
                                    object_acted_on=ren(s.object_acted_on), objects=tuple(map(ren, s.objects))))
        for sn in res.snaps:
            snaps.append({**sn, "t": sn["t"] + t0, "frame": sn["frame"] + frame0,
                          "connectors": [ren(c.split(".", 1)[0]) + "." + c.split(".", 1)[1]
                                         for c in sn["connectors"]]})
        objects += [replace(o, id=ren(o.id)) for o in res.header.objects]
        frame0, t0, k = frame0 + n, t0 + dt, k + 1
    header = Header(rate_hz=demos[0].header.rate_hz, hands=demos[0].header.hands, objects=tuple(objects))
    return segments, snaps, header, k


def build_graph(quick: bool):
    from vrdemo.reasoner.knowledge.sparql import load_store
    from vrdemo.reasoner.taskgraph import build_task_graph, task_graph_to_rdf
    frames = 32_400 if quick else C.ONE_HOUR
    model, _ = C.get_model()
    times = {}
    t0 = time.perf_counter()
    segments, snaps, header, demos = assembly_hour(frames, model)
    times[f"reason the shipped demonstrations, lay {demos} of them end to end"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    G = build_task_graph(segments, snaps, header, rec_id="bench")
    times["build_task_graph"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    store = load_store(G)
    times["load_store(task graph): N-Triples written and bulk-loaded"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    g = task_graph_to_rdf(G, "bench")
    times["baseline: task_graph_to_rdf (an rdflib Graph, for the rdflib runs)"] = time.perf_counter() - t0
    return frames, segments, snaps, G, g, store, times


def run(quick: bool, seed: int = 0):
    from rdflib.plugins.sparql import prepareQuery
    from vrdemo.reasoner.knowledge.sparql import DEFAULT_PREFIXES, run_query, shipped_queries, shipped_query
    frames, segments, snaps, G, g, store, btimes = build_graph(quick)
    n_steps, n_trip = G.number_of_nodes(), len(g)
    C.table(f"sparql: building the task graph ({frames:,} frames)", ["stage", "time"],
            [[k, f"{v:.2f} s"] for k, v in btimes.items()],
            [f"{len(segments):,} segments, {len(snaps):,} snaps -> {n_steps:,} steps, "
             f"{G.number_of_edges():,} edges, {n_trip:,} triples"])
    runs = 20
    budget = 5.0 if quick else 15.0
    limit = 10.0 if quick else 60.0
    mid = f"data:bench/step/{n_steps // 2}"
    first = "data:bench/step/0"
    # steps_depending_on needs ?step bound (unbound it would list every pair of
    # dependent steps): the middle step is the target; the first, on which every
    # step depends, is the worst case, measured and shown (INFO) but no target
    jobs = [(q, shipped_query(q), {"step": mid} if q == "steps_depending_on" else None, q in ACROSS)
            for q in shipped_queries()]
    jobs.append(("steps_depending_on, ?step = first step (worst case)", shipped_query("steps_depending_on"),
                 {"step": first}, True))
    rows = []
    for name, text, bind, info in jobs:
        def ox_fn(text=text, bind=bind):
            out = run_query(store, text, bindings=bind)
            return int(out.rstrip().splitlines()[-1].strip("()").split()[0])       # "(N rows)"
        initb = None
        if bind:
            from rdflib import URIRef
            from vrdemo.reasoner.knowledge.sparql import expand_iri
            initb = {k: URIRef(expand_iri(v, DEFAULT_PREFIXES)) for k, v in bind.items()}
        pq = prepareQuery(text, initNs=dict(DEFAULT_PREFIXES))

        def rdf_fn(pq=pq, initb=initb):
            r = g.query(pq, initBindings=initb) if initb else g.query(pq)
            return len(list(r))
        (st_o, ts_o, rows_o), _ = _timed(ox_fn, runs, budget, limit)
        (st_r, ts_r, rows_r), _ = _timed(rdf_fn, runs, budget, limit)
        med_o = statistics.median(ts_o) if ts_o else None
        med_r = statistics.median(ts_r) if ts_r else None
        ok = med_o is not None and med_o <= TARGET
        n_rows = f"{rows_o:,} rows" if rows_o is not None else ""
        same = "" if rows_o is None or rows_r is None else ("yes" if rows_o == rows_r else f"NO ({rows_r:,})")
        rows.append([name, n_rows, C.ms(med_o) if med_o is not None else st_o, len(ts_o),
                     C.ms(med_r) if med_r is not None else st_r, len(ts_r), same,
                     f"{med_r / med_o:,.1f}x" if med_o and med_r else "",
                     "INFO" if info else "PASS" if ok else "FAIL"])
        C.target(NAME, name, C.ms(med_o) if med_o is not None else st_o, "<= 50 ms", ok,
                 f"{n_rows or st_o}; rdflib {C.ms(med_r) if med_r is not None else st_r}", info=info)
    C.table(f"sparql: shipped queries on the task graph ({n_steps:,} steps, {n_trip:,} triples)"
            + (" (quick: six minutes of assembly)" if quick else ""),
            ["query", "rows", "pyoxigraph run_query median", "runs", "rdflib median", "runs",
             "same rows in rdflib", "rdflib / ours", "<= 50 ms"], rows,
            [f"time limit per (engine, query) {limit:.0f} s; up to {runs} runs within {budget:.0f} s "
             "after one warm-up."])
