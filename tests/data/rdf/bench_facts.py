"""Timing of the facts writer against rdflib (run by hand, not by pytest).

    python tests/data/rdf/bench_facts.py [frames] [rdflib_frames]

Synthetic attributes for 2 hands and 20 objects; the rdflib figure is for the
same triples (parsed from our own N-Triples of a smaller recording, then
``Graph.add`` one by one and ``serialize``).
"""
import os, shutil, sys, tempfile, time
import numpy as np
from rdflib import Graph
from vrdemo.reasoner.facts import write_facts
from vrdemo.reasoner.records import Attributes, Header, ObjectSpec


def synthetic(frames, chunk=10_000, seed=0):
    rng = np.random.default_rng(seed)
    header = Header(rate_hz=90.0, hands=("left", "right"),
                    objects=tuple(ObjectSpec(f"obj_{k}", "rod") for k in range(20)))
    acts = ["Idle", "Reach", "Take", "PutSomethingSomewhere", "Release"]
    chunks, labels = [], []
    for s in range(0, frames, chunk):
        n = min(chunk, frames - s)
        bv = rng.random(n) < 0.3
        chunks.append(Attributes(
            line=np.arange(s, s + n) + 2, t=np.arange(s, s + n) / 90.0,
            moving=rng.random((n, 2)) < 0.5, in_hand=rng.integers(-1, 20, (n, 2)).astype(np.int32),
            acted_on=rng.integers(-1, 20, (n, 2)).astype(np.int32), closed=rng.random((n, 2)) < 0.5,
            speed=rng.random((n, 2)), angular=rng.random((n, 2)), both_valid=bv,
            both_moving=rng.random(n) < 0.5, close=rng.random(n) < 0.5, collide=rng.random(n) < 0.5,
            connect=rng.random(n) < 0.5, distance=np.where(bv, rng.random(n), np.nan)))
        la = [acts[x] for x in rng.integers(0, 5, n)]
        labels.append({"left": la, "right": la[::-1], "both": [("Approach" if b else None) for b in bv]})
    return header, chunks, labels


def main(frames=324_000, small=20_000):
    header, chunks, labels = synthetic(frames)
    d = tempfile.mkdtemp()
    for ext in ("nt", "ttl"):
        p = os.path.join(d, "facts." + ext)
        t0 = time.perf_counter()
        n = write_facts(p, header, chunks, labels, [], rec_id="bench")
        dt = time.perf_counter() - t0
        print(f"write_facts .{ext}: {frames} frames, {n} triples in {dt:.2f} s = {n/dt:,.0f} triples/s,"
              f" {os.path.getsize(p)/1e6:.0f} MB")
    h2, c2, l2 = synthetic(small)
    p = os.path.join(d, "small.nt")
    write_facts(p, h2, c2, l2, [], rec_id="bench")
    triples = list(Graph().parse(p, format="nt"))
    t0 = time.perf_counter(); g = Graph()
    for tr in triples:
        g.add(tr)
    t1 = time.perf_counter()
    g.serialize(os.path.join(d, "rdflib.nt"), format="nt")
    t2 = time.perf_counter()
    g.serialize(os.path.join(d, "rdflib.ttl"), format="turtle")
    t3 = time.perf_counter()
    n = len(triples)
    print(f"rdflib ({small} frames, {n} triples): add {n/(t1-t0):,.0f}/s; add+serialize nt "
          f"{n/(t2-t0):,.0f}/s; add+serialize ttl {n/(t1-t0+t3-t2):,.0f}/s")
    shutil.rmtree(d)


if __name__ == "__main__":
    main(*map(int, sys.argv[1:]))
