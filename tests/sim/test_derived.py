"""The derived path: a recording without held, contacts, connectable and snap events means what it
means with them.

The simulated people record the same demonstration twice, once with every field and once with poses
and grips only, in the style whose parts that touch lie 1 to 4 mm apart (within the contact margin)
and with their tracking noise. The reasoner derives held (grip and grasp radius), the Collide-flag
(boxes within contact_margin, kept within contact_keep), the Connect-flag (equations 1 and 2, kept
within the looser bounds) and the snaps (a connectable pair let go) by the rules of
rules/attributes.yaml; they must agree with what the world gave.
"""
import csv

import numpy as np
import pytest

from vrdemo.reasoner.pipeline import reason
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.tree import load_model
from vrdemo.sim.record import record

pytestmark = pytest.mark.sim

OMITTED = ("held", "contacts", "connectable", "events")


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("scene,person,seed", [("truss_small", 3, 5), ("screw", 6, 2)])
def test_derived_flags_and_snaps_agree_with_the_given_ones(tmp_path, scene, person, seed):
    full = record(scene, person, seed, tmp_path / "full.jsonl.gz", physics=False, style="gap")
    bare = record(scene, person, seed, tmp_path / "bare.jsonl.gz", physics=False, style="gap", omit=OMITTED)
    model = load_model(None, load_rules())
    given = reason(full, model, frames_csv=tmp_path / "given.csv")
    derived = reason(bare, model, frames_csv=tmp_path / "derived.csv")
    g, d = _rows(tmp_path / "given.csv"), _rows(tmp_path / "derived.csv")
    assert len(g) == len(d) > 1000
    for h in ("left", "right"):
        assert all(r[f"{h}_ObjectInHand_source"] == "given" for r in g)
        assert all(r[f"{h}_ObjectInHand_source"] == "derived" for r in d)
        same = np.mean([a[f"{h}_ObjectInHand"] == b[f"{h}_ObjectInHand"] for a, b in zip(g, d)])
        assert same == 1.0, (h, same)
    both = [(a, b) for a, b in zip(g, d) if a["CollideFlag"] and b["CollideFlag"]]
    assert len(both) > 300
    for column in ("CollideFlag", "ConnectFlag"):
        assert all(a[f"{column}_source"] == "given" and b[f"{column}_source"] == "derived" for a, b in both)
        agree = np.mean([a[column] == b[column] for a, b in both])
        assert agree >= 0.99, (column, agree)
        assert any(a[column] == "True" for a, _ in both)
    # every join the world made is derived, at the frame it was made
    assert [(s["frame"], sorted(s["connectors"])) for s in given.snaps] == \
        [(s["frame"], sorted(s["connectors"])) for s in derived.snaps]
    assert given.snaps and all(s["derived"] for s in derived.snaps) and not any(s["derived"] for s in given.snaps)
    # and the labels follow: the same activity on at least 99 % of each channel's frames
    for ch in ("left", "right", "both"):
        agree = np.mean([a == b for a, b in zip(given.labels(ch), derived.labels(ch))])
        assert agree >= 0.99, (ch, agree)
