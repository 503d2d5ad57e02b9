"""1. Streaming: OnlineRecogniser.push per frame (attributes + tree + segmenter).

2 hands, 20 objects, frames of the seeded synthetic session fed one at a time
(a held part moves with its hand, the others stay still, tracking jitter);
each frame gets fresh pose arrays, as from a tracker. Target: p99 <= 50 us,
the median over three passes of the p99 of each pass (a shared machine's
noise comes in bursts that can spoil one pass).
Baselines in the same run: json.loads of one frame line of that session
(sparse and dense form), scikit-learn predict of one sample.
"""
from __future__ import annotations

import gc
import json
import time

import numpy as np

import common as C

NAME = "streaming"
TARGET_P99 = 50e-6


def _inputs(n: int, seed: int, derive: bool):
    from vrdemo.reasoner.attributes import FrameInput
    s = C.Session(seed)
    out = []
    for i, (t, hp, hq, grip, held, moved, op, oq, lab) in enumerate(s.frames(n)):
        out.append(FrameInput(
            t=t, hand_pos=hp.copy(), hand_quat=hq.copy(), grip=tuple(grip),
            obj_pos=op.copy(), obj_quat=oq.copy(),
            held=None if derive else tuple(held),
            contacts=None if derive else frozenset(),
            connectable=None if derive else frozenset(), line=i + 2))
    return out


def _stream(model, frames):
    from vrdemo.reasoner.online import OnlineRecogniser
    rec = OnlineRecogniser(C.header_record(), model)
    push = rec.push
    pc = time.perf_counter_ns
    ts = np.empty(len(frames))
    nlab = nseg = 0
    for i, f in enumerate(frames):
        t0 = pc()
        labels, segs = push(f)
        ts[i] = pc() - t0
        nlab += len(labels)
        nseg += len(segs)
    labels, segs = rec.flush()
    return ts * 1e-9, nlab + len(labels), nseg + len(segs)


def _frame_lines(n, seed):
    """Frame lines of the session as written (sparse, dense), from a small recording."""
    out = {}
    for dense in (False, True):
        p, _ = C.cached_session(n, seed, dense)
        with open(p, encoding="utf-8") as f:
            lines = f.read().splitlines()[2:]
        out[dense] = lines
    return out


def run(quick: bool, seed: int = 0):
    model, how = C.get_model()
    n = 3_000 if quick else 30_000
    rows = []
    res = {}
    passes = 3
    p99s = {}
    for derive in (False, True):
        frames = _inputs(n, seed, derive)
        runs = []
        for _ in range(passes):          # this machine's noise comes in bursts: three passes
            gc.collect()
            ts, nlab, nseg = _stream(model, frames)
            assert nlab == n, (nlab, n)
            runs.append(np.sort(ts))
        key = "derived held/contacts/connectable" if derive else "held/contacts/connectable given"
        p99s[derive] = sorted(float(np.percentile(r, 99)) for r in runs)
        st = runs[[float(np.percentile(r, 99)) for r in runs].index(p99s[derive][passes // 2])]
        res[derive] = st                 # the pass with the median p99
        rows.append([f"push, {key}", C.us(np.percentile(st, 50)), C.us(np.percentile(st, 99)),
                     C.us(st[-1]), C.us(st.mean()), f"{n:,} x {passes}", f"{nseg:,}"])

    # baselines, same run
    lines = _frame_lines(9_000, seed)
    base = {}
    for dense, ls in lines.items():
        sample = ls[1000:1000 + 2000]
        ts = []
        for ln in sample:
            t0 = time.perf_counter_ns()
            json.loads(ln)
            ts.append(time.perf_counter_ns() - t0)
        st = np.sort(np.array(ts) * 1e-9)
        base["json_dense" if dense else "json_sparse"] = st
        rows.append([f"json.loads one frame line ({'dense: 20 objects' if dense else 'sparse'},"
                     f" {np.mean([len(x) for x in sample]):,.0f} B)", C.us(np.percentile(st, 50)),
                     C.us(np.percentile(st, 99)), C.us(st[-1]), C.us(st.mean()), f"{len(sample):,}", ""])
    from sklearn.tree import DecisionTreeClassifier
    rng = np.random.default_rng(seed)
    X = rng.integers(0, 2, (200, 8)).astype(np.float64)
    y = rng.integers(0, 5, 200)
    clf = DecisionTreeClassifier(random_state=seed).fit(X, y)
    one = X[:1]
    ts = []
    for _ in range(2000):
        t0 = time.perf_counter_ns()
        clf.predict(one)
        ts.append(time.perf_counter_ns() - t0)
    st = np.sort(np.array(ts) * 1e-9)
    base["sklearn"] = st
    rows.append(["scikit-learn DecisionTreeClassifier.predict, 1 sample", C.us(np.percentile(st, 50)),
                 C.us(np.percentile(st, 99)), C.us(st[-1]), C.us(st.mean()), "2,000", ""])
    p99 = np.percentile(res[False], 99)
    p50 = np.percentile(res[False], 50)
    notes = [f"model: {how}; {n:,} frames of Session(seed={seed}), 2 hands, 20 objects; GC enabled; "
             f"{passes} passes, the row shows the pass with the median p99 "
             f"(p99 of each pass, given: {', '.join(C.us(x) for x in p99s[False])}; "
             f"derived: {', '.join(C.us(x) for x in p99s[True])}).",
             f"ratios (p50): push / json.loads dense line = {p50 / np.percentile(base['json_dense'], 50):.2f}x;"
             f" push / json.loads sparse line = {p50 / np.percentile(base['json_sparse'], 50):.2f}x;"
             f" push / sklearn predict = {p50 / np.percentile(base['sklearn'], 50):.2f}x",
             f"target: p99 <= {TARGET_P99 * 1e6:.0f} us (given held/contacts/connectable) -> "
             f"{'PASS' if p99 <= TARGET_P99 else 'FAIL'}"]
    C.table(f"streaming: OnlineRecogniser.push per frame{' (quick)' if quick else ''}",
            ["what", "p50", "p99", "max", "mean", "n", "segments"], rows, notes)
    C.target(NAME, "push p99 (held/contacts given)", C.us(p99), "<= 50 us", p99 <= TARGET_P99,
             f"p50 {C.us(p50)}, {p50 / np.percentile(base['json_dense'], 50):.2f}x json.loads dense line")
    p99d = np.percentile(res[True], 99)
    C.target(NAME, "push p99 (derived held/contacts)", C.us(p99d), "<= 50 us", p99d <= TARGET_P99)
