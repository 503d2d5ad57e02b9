"""Stacking, before any learning: the Stack truth frames are reported unknown (reasoner/unknown.py).

Three three-block stacking demonstrations, recorded in-process as
tests/sim/test_stacking.py does (people and seeds other than those the rule
was tuned on or reported on), reasoned with the shipped rules and model. The
bar (docs/unknown.md): at least 95% of the Stack truth frames lie in an
unknown segment; each unknown segment is a release whose effect is
``on_top_of(upper, lower)`` for a pair of the tower, in the order it was built;
and the segments cover the lowering, not the carry before it.
"""
from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.sim

H = 0.05                      # the blocks' edge, m
#: (person, seed, PyBullet world)
CASES = [(2, 7, True), (5, 8, True), (7, 4, False)]
_CACHE: dict = {}


@pytest.fixture(scope="module")
def model():
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.reasoner.tree import load_model
    return load_model(None, load_rules())


def tower_of(last: np.ndarray, ids: list[str]) -> list[str]:
    """The tower in the final poses ``last`` (O, 3), base first."""
    chain = [int(np.argmax(last[:, 2]))]
    while True:
        p = last[chain[-1]]
        below = [j for j in range(len(ids)) if j not in chain and abs(p[2] - last[j, 2] - H) < 0.002
                 and np.linalg.norm(p[:2] - last[j, :2]) < 0.008]
        if not below:
            return [ids[j] for j in chain[::-1]]
        chain.append(below[0])


def demo(tmp_path_factory, model, person, seed, physics):
    key = (person, seed, physics)
    if key not in _CACHE:
        from vrdemo.reasoner.pipeline import reason
        from vrdemo.reasoner.recording import read_recording
        from vrdemo.reasoner.unknown import unknown_segments
        from vrdemo.sim.record import record
        out = tmp_path_factory.mktemp("stack_unknown") / f"stack_p{person}_s{seed}.jsonl.gz"
        record("stacking", person, seed, out, physics=physics)
        header, chunk, _ = read_recording(out)
        res = reason(out, model)
        _CACHE[key] = (res, unknown_segments(res, model.rules, model=model),
                       tower_of(chunk.obj_pos[-1], [o.id for o in header.objects]))
    return _CACHE[key]


@pytest.mark.parametrize("person,seed,physics", CASES)
def test_the_stack_frames_are_unknown(tmp_path_factory, model, person, seed, physics):
    res, unknown, tower = demo(tmp_path_factory, model, person, seed, physics)
    assert len(tower) == 3, tower
    hits = stack = flagged = 0
    for h in res.header.hands:
        truth = np.array([x == "Stack" for x in res.truth[h]])
        mask = np.zeros(res.frames, bool)
        for u in unknown:
            if u.channel == h:
                mask[u.start:u.end + 1] = True
        hits += int((truth & mask).sum())
        stack += int(truth.sum())
        flagged += int(mask.sum())
    assert stack > 40
    assert hits >= 0.95 * stack, (hits, stack)
    # the segments are the lowerings (and the hover over the block below), not the whole carries
    assert hits >= 0.6 * flagged, (hits, flagged)


@pytest.mark.parametrize("person,seed,physics", CASES)
def test_each_unknown_segment_names_on_top_of_with_the_pair_of_the_tower(tmp_path_factory, model, person,
                                                                         seed, physics):
    res, unknown, tower = demo(tmp_path_factory, model, person, seed, physics)
    assert [u.effect and u.effect["effect"] for u in unknown] == ["on_top_of", "on_top_of"], \
        [u.why for u in unknown]
    assert [u.effect["objects"] for u in unknown] == [[tower[1], tower[0]], [tower[2], tower[1]]]
    for u in unknown:
        assert u.effect["relation"] == "on_top_of" and u.objects == tuple(u.effect["objects"])
        k = res.header.hands.index(u.channel)
        held = [res.header.objects[o].id if o >= 0 else None for o in res.in_hand[u.start:u.end + 2, k]]
        # held from its first frame to its last; let go in the frame after
        assert set(held[:-1]) == {u.objects[0]} and held[-1] != u.objects[0]
        truth = res.truth[u.channel]
        assert truth[u.end] == "Stack" and "Stack" not in u.why
        assert f"being set on {u.objects[1]}" in u.why
