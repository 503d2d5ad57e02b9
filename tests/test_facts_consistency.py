"""HermiT judges the facts of every example recording against the ontology.

The facts type each labelled frame with its activity class; HermiT gets one
individual per distinct (scope, attribute values, class) of a recording's
frames (all frames would take minutes, the distinct ones a few
seconds) together with the core ontology and the generated definitions.
The frames CSV of the same pass must agree with the definitions too: the
onset stage writes the attributes it gave its relabelled frames in both.
"""
from __future__ import annotations

from collections import Counter
from pathlib import Path

import csv

import pytest
from builders import NEEDS_JAVA

from vrdemo.reasoner.knowledge import owl  # noqa: F401 (a broken OWL adapter must fail these tests)
from vrdemo.reasoner.knowledge.namespace import VR
from vrdemo.reasoner.knowledge.naming import class_name
from vrdemo.reasoner.knowledge.signatures import FrameSignature, consistent, frame_signatures
from vrdemo.reasoner.pipeline import reason
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.tree import code_of
from vrdemo.reasoner.tree.persist import load_model

EXAMPLES = sorted((Path(__file__).parent.parent / "sim" / "examples").glob("*.jsonl.gz"))
pytestmark = NEEDS_JAVA


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """Example name -> (facts path, frames CSV path), as `vrdemo reason --facts --frames` writes them."""
    model = load_model(None, load_rules())
    out = {}
    for path in EXAMPLES:
        d = tmp_path_factory.mktemp("facts")
        reason(path, model, facts=d / "facts.nt", frames_csv=d / "frames.csv")
        out[path.name.split(".")[0]] = (d / "facts.nt", d / "frames.csv")
    return out


@pytest.fixture(scope="module")
def signatures(written):
    """Example name -> Counter of the frame signatures of its facts."""
    rules = load_rules()
    return {name: frame_signatures(facts, rules) for name, (facts, _) in written.items()}


def agrees(sig: FrameSignature, rules) -> bool:
    """The label's definition in the rules holds for the frame's written attribute values."""
    if sig.activity is None:
        return True
    (act,) = [a for a in rules.activities if a.scope == sig.scope
              and class_name(a.scope, a.name, rules) == sig.activity]
    have = sig.values()
    return all(att in have and have[att] == val for att, val in act.when)


def test_every_example_has_labelled_frames_of_both_scopes(signatures):
    assert len(signatures) == len(EXAMPLES) >= 10
    for name, sigs in signatures.items():
        scopes = {s.scope for s in sigs if s.activity is not None}
        assert scopes == {"hand", "both"}, name


def test_hermit_verdict_follows_the_definitions(signatures):
    """Consistent for the frames whose label agrees with its definition; each disagreeing one alone is not."""
    rules = load_rules()
    union = set().union(*signatures.values())
    good = sorted(s for s in union if agrees(s, rules))
    bad = sorted(s for s in union if not agrees(s, rules))
    assert len(good) >= 9                                  # every packaged activity is labelled somewhere
    assert consistent(good)
    for s in bad:
        assert not consistent([s]), s


def test_facts_of_every_example_are_consistent(signatures):
    """One HermiT run over every example's distinct frames (consistent together iff each is)."""
    rules = load_rules()
    if consistent(set().union(*signatures.values())):
        return
    bad = {name: dict(sum((Counter({s.scope: n}) for s, n in sigs.items() if not agrees(s, rules)), Counter()))
           for name, sigs in signatures.items()}
    raise AssertionError(f"HermiT: the examples' facts are inconsistent; frames whose label "
                         f"contradicts its attributes, per example and scope: {bad}")


def _csv_values(row, hand):
    """The hand attribute values of one frames CSV row, as the rules spell them."""
    return {"Moving": row[f"{hand}_Moving"], "HandState": row[f"{hand}_HandState"],
            "ObjectInHand": "Something" if row[f"{hand}_ObjectInHand"] else "Null",
            "ObjectActedOn": "Something" if row[f"{hand}_ObjectActedOn"] else "Null"}


def test_every_label_of_the_frames_csv_meets_its_definition_or_says_which_stage_gave_it(written, signatures):
    """Each hand label of the CSV is true of the row's attribute values, unless the row says the onset
    stage gave it (``<hand>_refined_by``); two-hand labels on the columns the CSV has (it writes no
    two-hand Moving), which no stage refines."""
    rules = load_rules()
    defs = {(a.scope, a.name): a for a in rules.activities}
    refined = 0
    for name, (_, frames) in written.items():
        both_frames = refined_both = 0
        with open(frames, newline="") as f:
            for row in csv.DictReader(f):
                for hand in ("left", "right"):
                    if row[f"{hand}_refined_by"]:       # (it may have given the frame no activity)
                        assert row[f"{hand}_refined_by"] == "onsets", (name, row["t"], hand)
                        refined += 1
                    elif row[hand]:
                        act = defs[("hand", row[hand])]
                        assert act.matches(_csv_values(row, hand)), (name, row["t"], hand, row[hand])
                if row["both"]:
                    # every two-hand label, refined or not, is true of the flags and the distance: the
                    # stage only moved where the pair moves, with its hands
                    have = {"ObjectDistance": row["ObjectDistance"], "CollideFlag": row["CollideFlag"],
                            "ConnectFlag": row["ConnectFlag"]}
                    assert all(have[a] == v for a, v in defs[("both", row["both"])].when if a in have), \
                        (name, row["t"], row["both"])
                assert row["both_refined_by"] in ("", "onsets")
                both_frames += bool(row["both"]) and not row["both_refined_by"]
                refined_both += bool(row["both_refined_by"])
        # the CSV and the facts type as many two-hand frames where no stage refined them
        labelled = Counter()
        for s, n in signatures[name].items():
            if s.activity is not None:
                labelled[s.scope] += n
        assert both_frames <= labelled["both"] <= both_frames + refined_both, name
    assert refined > 0                      # the onset stage did relabel frames, and said so


def test_the_model_labels_every_written_frame_as_it_is_labelled(signatures):
    """Every frame's written class is the model's label of its written attributes, the frames the
    onset stage relabelled too (their stage's label is a separate property): hand and two-hand
    frames, no activity included."""
    rules = load_rules()
    model = load_model(None, rules)
    names = {scope: [class_name(scope, c, rules) for c in model.classes] + [None] for scope in ("hand", "both")}
    for name, sigs in signatures.items():
        for s in sigs:
            values = s.values()
            if len(values) < 4:                 # a frame with no two-hand attributes
                continue
            assert names[s.scope][model.code_tables[s.scope][code_of(s.scope, values)]] == s.activity, (name, s)


def test_the_pairs_moving_is_its_hands(written):
    """Where both hands hold parts, the frame's Moving is Move exactly when a hand-frame's is (either
    moves), after the onset stage made some hands move."""
    moving_p, hand_frame_p = f"<{VR.moving}>", f"<{VR.handFrame}>"
    move = f"<{VR.Moving_Move}>"
    for name, (facts, _) in written.items():
        moving, parts = {}, {}
        with open(facts, encoding="utf-8") as f:
            for line in f:
                s, p, o = line.rstrip(" .\n").split(" ", 2)
                if p == moving_p:
                    moving[s] = o == move
                elif p == hand_frame_p:
                    parts.setdefault(s, []).append(o)
        pairs = [fr for fr in parts if fr in moving]
        assert pairs, name                      # both hands hold parts somewhere
        for fr in pairs:
            assert moving[fr] == any(moving[hf] for hf in parts[fr]), (name, fr)
