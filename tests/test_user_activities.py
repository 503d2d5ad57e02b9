"""Definitions govern the model: user activities are used or named, never silently dropped."""
import json
import shutil
from collections import Counter
from pathlib import Path

import pytest

from vrdemo.cli import main
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.tree import (NO_ACTIVITY, SampleSet, code_of, definition_at, extend_model, governed,
                                  load_model, train_model, unknown_codes)

ROOT = Path(__file__).parent.parent
EXAMPLE = str(ROOT / "sim" / "examples" / "truss_p3.jsonl.gz")
HOVER = {"Moving": "NotMove", "ObjectInHand": "Something", "ObjectActedOn": "Something", "HandState": "Close"}
CARRY = {"Moving": "Move", "ObjectDistance": "far", "CollideFlag": "False", "ConnectFlag": "False"}
NEEDS_JAVA = pytest.mark.skipif(shutil.which("java") is None, reason="needs Java")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def hover_dir(tmp_path):
    """The README's Hover example, as a user's rules folder."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = readme.split("```yaml\nactivities:\n  - name: Hover\n", 1)[1].split("```", 1)[0]
    d = tmp_path / "user"
    d.mkdir()
    (d / "hover.yaml").write_text("activities:\n  - name: Hover\n" + block, encoding="utf-8")
    rules = load_rules([d])
    assert rules.activity("Hover", "hand").pattern == HOVER
    return d


def test_carrying_far_apart_is_no_two_hand_activity_by_definition_and_by_the_model():
    rules = load_rules()
    code = code_of("both", CARRY)
    assert definition_at("both", code, rules) is None and code in unknown_codes("both", rules)
    assert load_model(None, rules).classify("both", CARRY) is None
    still = dict(CARRY, Moving="NotMove")
    assert definition_at("both", code_of("both", still), rules) == "Idle"       # table 4's Idle


def test_samples_against_a_definition_are_overruled_and_unknown_combinations_learnt_as_none():
    rules = load_rules()
    ss = SampleSet()
    carry, reach = code_of("both", CARRY), code_of("hand", {"Moving": "Move", "ObjectInHand": "Null",
                                                            "ObjectActedOn": "Something", "HandState": "Open"})
    ss.counts["both"].update({(carry, "Approach"): 500, (carry, NO_ACTIVITY): 30})
    ss.counts["hand"].update({(reach, "Reach"): 100, (reach, "Release"): 40, (reach, "Wave"): 7})
    kept, overruled = governed(ss, rules)
    assert kept.counts["both"] == Counter({(carry, NO_ACTIVITY): 30})
    assert kept.counts["hand"] == Counter({(reach, "Reach"): 100})
    assert overruled["both"] == Counter({(carry, "Approach"): 500})
    assert overruled["hand"] == Counter({(reach, "Release"): 40, (reach, "Wave"): 7})
    model = train_model(rules, ss)
    assert model.classify("both", CARRY) is None            # 500 Approach samples do not make it Approach
    assert model.info["overruled"] == {"hand": 47.0, "both": 500.0}
    for scope in ("hand", "both"):                           # the tree is the definitions, everywhere
        assert model.tables[scope] == [definition_at(scope, c, rules) for c in range(16)]


def test_an_activity_the_rules_do_not_define_is_still_learnt_where_no_definition_covers():
    rules = load_rules()
    ss = SampleSet()
    ss.counts["hand"][(code_of("hand", HOVER), "Hold")] += 50
    model = train_model(rules, ss)
    assert model.classify("hand", HOVER) == "Hold" and "Hold" in model.classes


def test_extend_model_learns_a_user_activity_and_leaves_a_model_that_knows_it(hover_dir):
    rules = load_rules([hover_dir])
    packaged = load_model(None, rules)
    assert packaged.classify("hand", HOVER) is None
    extended, missed = extend_model(packaged)
    assert missed == ("Hover",) and extended.classify("hand", HOVER) == "Hover"
    assert extended.info["extended_for"] == ["Hover"]
    for scope in ("hand", "both"):
        assert extended.tables[scope] == [definition_at(scope, c, rules) for c in range(16)]
    again, missed = extend_model(extended)
    assert again is extended and missed == ()


def test_reason_with_a_users_activity_uses_it_and_says_so(hover_dir, capsys):
    code, plain, err = run(capsys, "reason", EXAMPLE)
    assert code == 0 and "Hover" not in plain and "note:" not in err
    code, out, err = run(capsys, "reason", EXAMPLE, "--rules", str(hover_dir))
    assert code == 0 and out != plain
    assert "Hover" in out.split("-------", 1)[-1]           # a segment of it in the timeline
    (note,) = [ln for ln in err.splitlines() if ln.startswith("note:")]
    assert "does not label Hover" in note and "vrdemo train" in note and "--rules" in note


def test_a_model_trained_with_a_users_activity_labels_it(hover_dir, tmp_path, capsys):
    model = tmp_path / "hover.json"
    code, out, _ = run(capsys, "train", EXAMPLE, "--rules", str(hover_dir), "-o", str(model))
    assert code == 0 and "Hover" in out
    rules = load_rules([hover_dir])
    assert load_model(model, rules).classify("hand", HOVER) == "Hover"
    code, out, err = run(capsys, "reason", EXAMPLE, "--rules", str(hover_dir), "--model", str(model))
    assert code == 0 and "Hover" in out and "note:" not in err


@pytest.mark.java
@NEEDS_JAVA
def test_check_fails_on_a_user_activity_the_model_does_not_know(hover_dir, capsys):
    code, out, _ = run(capsys, "check", "--rules", str(hover_dir))
    assert code == 1
    assert "tree says none, the definitions Hover" in out and "FAILED" in out


def _relabel(node, old, new):
    if "children" in node:
        return any([_relabel(c, old, new) for _, c in node["children"]])
    if node["label"] == old:                 # the label and the class weights it comes from
        node["label"] = new
        dist = dict(node["dist"])
        dist[new], dist[old] = dist[old], dist[new]
        node["dist"] = [[k, v] for k, v in dist.items()]
        return True
    return False


@pytest.mark.java
@NEEDS_JAVA
def test_check_fails_on_a_relabelled_leaf(tmp_path, capsys):
    d = json.loads((ROOT / "reasoner" / "models" / "default.json").read_text())
    assert _relabel(d["trees"]["both"]["tree"], "Revolve", "Approach")
    bad = tmp_path / "relabelled.json"
    bad.write_text(json.dumps(d))
    code, out, _ = run(capsys, "check", "--model", str(bad), "--json")
    res = json.loads(out)
    assert code == 1 and res["ok"] is False
    assert {(c["tree"], tuple(c["definitions"])) for c in res["disagreements"]} == {("Approach", ("Revolve",))}


def test_an_activity_defined_for_any_moving_is_still_set_off_into_at_an_onset():
    # Reach leaves Moving out (a still hand at its target reaches too); an Idle hand that
    # starts to move still sets off into it (reasoner/onsets.py)
    from vrdemo.reasoner.onsets import onset_pairs
    rules = load_rules()
    classes = load_model(None, rules).classes
    named = {classes[s]: sorted(classes[m] for m in ms) for s, ms in onset_pairs(rules, classes).items()}
    assert named == {"Idle": ["Reach", "Release"], "Take": ["PutSomethingSomewhere"]}
