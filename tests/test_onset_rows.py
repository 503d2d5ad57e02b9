"""The onset stage frame by frame on rows as the attribute stage makes them (tuples): copy on write.

The online recogniser hands each frame's hand attributes to
:meth:`OnsetRefiner.push` as the FrameAttributes tuples; only a frame the
onset rule rewrites may become lists, and every frame's values must be what
the compiled stage gives for the same frames in arrays.
"""
import numpy as np

from vrdemo.reasoner.onsets import OnsetRefiner, refine_onsets

PAIRS = {0: {1, 2}, 3: {4}}
TAKES = {1: (1, 0, 1, 0), 2: (1, -1, 0, -1), 4: (1, 1, -1, 1)}


def frames(n, rng):
    """Runs of still and moving activities of two hands, speeds that rise and fall, random attributes."""
    runs = np.repeat(rng.integers(0, 5, n), rng.integers(1, 9, n))[:n]
    codes = np.stack([runs, runs[::-1]], 1)
    speed = np.abs(np.cumsum(rng.normal(0, 0.01, (n, 2)), 0)) + rng.uniform(0, 0.004, (n, 2))
    attrs = np.stack([rng.integers(0, 2, (n, 2)), rng.integers(-1, 4, (n, 2)), rng.integers(-1, 4, (n, 2)),
                      rng.integers(0, 2, (n, 2))], 1)
    return codes, speed, attrs


def test_tuple_rows_give_the_compiled_stage_and_stay_tuples_unless_rewritten():
    rng = np.random.default_rng(11)
    codes, speed, attrs = frames(800, rng)
    want_c, want_a = refine_onsets(codes, speed, attrs, PAIRS, TAKES, 0.005, 6)
    r = OnsetRefiner(PAIRS, 0.005, 6, 2, TAKES)
    given = [tuple(tuple(row) for row in a) for a in attrs.tolist()]
    out = []
    for c, s, a in zip(codes.tolist(), speed.tolist(), given):
        f = r.push(c, s, [0.0, 0.0], a)
        if f is not None:
            out.append(f)
    c, a = r.flush()
    got_c = [f[0] for f in out] + c.tolist()
    got_a = [[list(row) for row in f[1]] for f in out] + a.tolist()
    assert np.array_equal(got_c, want_c) and np.array_equal(got_a, want_a)
    # a frame comes out as the very tuple it went in as unless the rule gave it a movement's values
    # (then lists); only a relabelled frame's values change
    changed = (want_a[:len(out)] != attrs[:len(out)]).any(axis=(1, 2))
    assert (changed <= (want_c[:len(out)] != codes[:len(out)]).any(1)).all()
    kept = np.array([f[1] is g for f, g in zip(out, given)])
    assert changed.any() and kept.any()
    assert not (kept & changed).any()
    assert all(type(f[1]) is list and all(type(row) is list for row in f[1])
               for f, w in zip(out, changed) if w)
