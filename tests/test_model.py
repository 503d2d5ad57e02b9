import json

import numpy as np
import pytest

from vrdemo.reasoner.tree import (ModelError, SampleSet, frame_codes, load_model, save_model,
                                  train_model)
from vrdemo.reasoner.records import Attributes
from vrdemo.reasoner.rules import load_rules

RULES = load_rules()


def attrs(moving, in_hand, acted, closed, both=None):
    n = len(moving)
    z = np.zeros(n, bool)
    b = both or {}
    return Attributes(np.arange(n), np.arange(n) / 90, np.array(moving, bool).reshape(n, 1),
                      np.array(in_hand, np.int32).reshape(n, 1), np.array(acted, np.int32).reshape(n, 1),
                      np.array(closed, bool).reshape(n, 1), np.zeros((n, 1)), np.zeros((n, 1)),
                      np.array(b.get("valid", z)), np.array(b.get("moving", z)), np.array(b.get("close", z)),
                      np.array(b.get("collide", z)), np.array(b.get("connect", z)), np.full(n, np.nan))


def test_rules_alone_give_the_papers_tables():
    m = train_model(RULES)
    for scope in ("hand", "both"):
        for values, act in RULES.samples(scope):
            assert m.classify(scope, values) == act
    text = m.to_text()
    assert "Step 1" in text and "Step 2" in text and "Number of Leaves" in text


def test_frame_codes_and_labels():
    a = attrs([1, 0, 1, 0], [-1, 3, -1, -1], [2, -1, -1, -1], [0, 1, 0, 0])
    m = train_model(RULES)
    hand, both = frame_codes(a)
    assert hand[:, 0].tolist() == [0b1010, 0b0101, 0b1000, 0b0000]
    assert (both == -1).all()
    hc, bc = m.label_codes(a)
    assert [m.classes[c] for c in hc[:, 0]] == ["Reach", "Take", "Release", "Idle"]
    assert (bc == -1).all()


def test_recording_samples_outweigh_rules_where_they_disagree():
    # recordings say that standing still next to the object you reached is still Reach
    a = attrs([0] * 50, [-1] * 50, [1] * 50, [0] * 50)
    ss = SampleSet()
    ss.add_frames(a, [{"left": "Reach"}] * 50, ("left",), RULES.canonical)
    m = train_model(RULES, ss)
    assert m.classify("hand", {"Moving": "NotMove", "ObjectInHand": "Null",
                               "ObjectActedOn": "Something", "HandState": "Open"}) == "Reach"
    # and the rule patterns are still there
    assert m.classify("hand", {"Moving": "NotMove", "ObjectInHand": "Null",
                               "ObjectActedOn": "Null", "HandState": "Open"}) == "Idle"


def test_aliases_in_truth_are_canonical():
    a = attrs([0] * 10, [1] * 10, [-1] * 10, [1] * 10)
    ss = SampleSet()
    ss.add_frames(a, [{"left": "Grasp"}] * 10, ("left",), RULES.canonical)
    assert ss.counts["hand"][(0b0101, "Take")] == 10


@pytest.mark.parametrize("algorithm", ["c45", "cart"])
def test_save_and_load_round_trip(tmp_path, algorithm):
    m = train_model(RULES, algorithm=algorithm)
    p = tmp_path / "m.json"
    save_model(m, p)
    m2 = load_model(p, RULES)
    assert m2.tables == m.tables and m2.algorithm == algorithm
    assert list(tmp_path.iterdir()) == [p]


def test_packaged_default_model_loads_and_covers_the_rules():
    m = load_model(None, RULES)
    assert m.algorithm == "c45"
    for values, act in RULES.samples("hand"):
        assert m.classify("hand", values) == act, values


_HINT = "a model is the JSON file that vrdemo train RECORDINGS -o MODEL.json writes"
_MODEL = {"format": "vrdemo-activity-model", "version": 1, "algorithm": "c45"}


def test_bad_model_files(tmp_path):
    """Each bad model file: one line naming the file, what is wrong and how to get a model, in the user's words."""
    good = json.loads(json.dumps(train_model(RULES).to_dict()))
    no_params = json.loads(json.dumps(good))
    del no_params["trees"]["hand"]["params"]
    cases = {                                      # file content -> the message after "x.json: "
        "{not json": f"line 1, column 2: not JSON; {_HINT}",
        "": f"empty file, not a model file; {_HINT}",
        "[1, 2]": f"not a vrdemo activity model (the file is not a JSON object); {_HINT}",
        json.dumps({"format": "something else"}):
            f'not a vrdemo activity model (its \'format\' is "something else", not "vrdemo-activity-model"); {_HINT}',
        json.dumps({"format": "vrdemo.c45/1"}): f"a lone C4.5 tree, not a vrdemo activity model; {_HINT}",
        json.dumps(dict(_MODEL, version=7)):
            "model version 7 not supported, this vrdemo reads version 1; "
            "train one with vrdemo train RECORDINGS -o MODEL.json",
        json.dumps(dict(_MODEL, version=True)):
            "model version true not supported, this vrdemo reads version 1; "
            "train one with vrdemo train RECORDINGS -o MODEL.json",
        json.dumps({"format": "vrdemo-activity-model", "algorithm": "c45"}):
            "no 'version' entry, this vrdemo reads version 1; "
            "train one with vrdemo train RECORDINGS -o MODEL.json",
        json.dumps(_MODEL): f"not a vrdemo model: no 'trees' entry; {_HINT}",
        json.dumps(dict(_MODEL, algorithm="id3", trees={})):
            f'unknown algorithm "id3" (this vrdemo reads c45, cart); {_HINT}',
        json.dumps(dict(_MODEL, trees={"hand": {"format": "x"}})):
            f'broken model: the one-hand tree is not a C4.5 tree (its \'format\' is "x", not "vrdemo.c45/1"); {_HINT}',
        json.dumps(no_params): f"broken model: the one-hand tree: no 'params' entry; {_HINT}",
        json.dumps(dict(good, features={"hand": ["Moving"], "both": good["features"]["both"]})):
            "the one-hand tree was learnt from other attributes than this vrdemo's (ObjectInHand, ObjectActedOn, "
            f"HandState not in its 'features'); {_HINT}",
    }
    p = tmp_path / "x.json"
    for text, said in cases.items():
        p.write_text(text)
        with pytest.raises(ModelError) as ei:
            load_model(p, RULES)
        assert str(ei.value) == f"{p}: {said}", text
    with pytest.raises(ModelError) as ei:
        load_model(tmp_path / "missing.json", RULES)
    assert str(ei.value) == f"{tmp_path / 'missing.json'}: no such model file; {_HINT}"
    (tmp_path / "folder.json").mkdir()
    with pytest.raises(ModelError) as ei:
        load_model(tmp_path / "folder.json", RULES)
    assert str(ei.value) == f"{tmp_path / 'folder.json'}: a folder, not a model file; {_HINT}"
    p.write_bytes(b"\x80\x81{}")
    with pytest.raises(ModelError) as ei:
        load_model(p, RULES)
    assert str(ei.value) == f"{p}: not UTF-8 text, so not a model file; {_HINT}"
    p.write_text(json.dumps(good))
    assert load_model(p, RULES).tables == train_model(RULES).tables


def test_dot_export_has_both_steps():
    dot = train_model(RULES).to_dot()
    assert dot.startswith("digraph") and "cluster_hand" in dot and "cluster_both" in dot
    assert dot.count("{") == dot.count("}")


def test_no_activity_frames_can_be_learnt():
    # both hands hold parts, one carries (Move, far, no contact): the truth names no two-hand activity
    n = 40
    both = {"valid": np.ones(n, bool), "moving": np.ones(n, bool), "close": np.zeros(n, bool),
            "collide": np.zeros(n, bool), "connect": np.zeros(n, bool)}
    a = attrs([1] * n, [0] * n, [-1] * n, [1] * n, both)
    truth = [{"left": "PutSomethingSomewhere", "both": None}] * n
    far_move = {"Moving": "Move", "ObjectDistance": "far", "CollideFlag": "False", "ConnectFlag": "False"}
    plain = SampleSet()
    plain.add_frames(a, truth, ("left",), RULES.canonical, no_activity=False)
    assert plain.total("both") == 0
    learnt = SampleSet()
    learnt.add_frames(a, truth, ("left",), RULES.canonical)        # the default
    assert learnt.total("both") == n
    m = train_model(RULES, learnt)
    assert m.classify("both", far_move) is None
    # no definition covers it: without those samples too the model says no activity there
    assert train_model(RULES, plain).classify("both", far_move) is None
    assert "NoActivity" not in m.classes
    # the rules' own two-hand activities are still there
    assert m.classify("both", dict(far_move, ObjectDistance="close")) == "Approach"


def test_packaged_model_is_what_the_shipped_examples_teach():
    from pathlib import Path
    from vrdemo.reasoner.attributes import compute_attributes
    from vrdemo.reasoner.recording import open_recording
    ex = Path(__file__).parent.parent / "sim" / "examples"
    ss = SampleSet()
    for p in sorted(ex.glob("truss_p[1-8].jsonl.gz")) + [ex / "screw_p1.jsonl.gz"]:
        rec = open_recording(p)
        truths = []

        def chunks():
            for c in rec.chunks():
                truths.append(c.truth)
                yield c

        for a in compute_attributes(rec.header, chunks(), RULES.thresholds):
            ss.add_frames(a, truths.pop(0), rec.header.hands, RULES.canonical)
    assert train_model(RULES, ss).tables == load_model(None, RULES).tables


def test_the_three_codings_of_an_attribute_combination_agree():
    # the batch codes (frame_codes), the streaming codes (Recogniser._codes)
    # and the rules' values (code_of / values_of, all through codes.BIT) put each feature
    # on the same bit, for all 16 combinations of each scope
    from vrdemo.reasoner.attributes import FrameAttributes
    from vrdemo.reasoner.tree import code_of, values_of
    from vrdemo.reasoner.online import Recogniser
    bits = [[(c >> k) & 1 for k in (3, 2, 1, 0)] for c in range(16)]
    m = load_model(None, RULES)
    on = Recogniser.__new__(Recogniser)
    on.hand_table, on.both_table = list(range(16)), list(range(16))
    a = attrs([b[0] for b in bits], [0 if b[1] else -1 for b in bits], [0 if b[2] else -1 for b in bits],
              [b[3] for b in bits], both={"valid": [True] * 16, "moving": [b[0] == 1 for b in bits],
                                          "close": [b[1] == 1 for b in bits],
                                          "collide": [b[2] == 1 for b in bits],
                                          "connect": [b[3] == 1 for b in bits]})
    hand, both = frame_codes(a)
    assert hand[:, 0].tolist() == list(range(16)) and both.tolist() == list(range(16))
    for c, (mv, ih, ao, cl) in enumerate(bits):
        fa = FrameAttributes(c, 0.0, (bool(mv),), (0 if ih else -1,), (0 if ao else -1,), (cl,), (0.0,), (0.0,),
                             True, bool(mv), bool(ih), bool(ao), bool(cl))
        hc, bc, *_ = on._codes(fa)
        assert hc == [c] and bc == c
        for scope in ("hand", "both"):
            values = values_of(scope, c, m.rules)
            assert code_of(scope, values) == c
            k = m.code_tables[scope][c]
            assert m.classify(scope, values) == (m.classes[k] if k >= 0 else None)
