import pytest

from vrdemo.reasoner.rules import FEATURES, RulesError, load_rules, parse_rules, packaged_rules_dir

import yaml


def packaged_docs():
    d = packaged_rules_dir()
    return [(str(p), yaml.safe_load(p.read_text())) for p in sorted(d.glob("*.yaml"))]


def test_packaged_rules_hold_the_papers_tables():
    r = load_rules()
    assert [a.name for a in r.activities_for("hand")] == [
        "Idle", "Reach", "Take", "Release", "PutSomethingSomewhere"]
    assert [a.name for a in r.activities_for("both")] == ["Idle", "Approach", "Revolve", "PinInHole"]
    assert r.canonical("Grasp") == "Take" and r.canonical("Pin-in-hole") == "PinInHole"
    reach = next(a for a in r.activities if a.name == "Reach")
    assert reach.pattern == {"Moving": "Move", "ObjectInHand": "Null",
                             "ObjectActedOn": "Something", "HandState": "Open"}
    # the finite attribute space: 2**4 combinations per scope
    assert len(r.space("hand")) == 16 and len(r.space("both")) == 16
    assert r.samples("both")[0][1] in {"Idle", "Approach", "Revolve", "PinInHole"}
    for scope, feats in FEATURES.items():
        assert [f.name for f in r.features(scope)] == list(feats)


def test_user_folder_adds_an_activity_and_overrides_a_threshold(tmp_path):
    (tmp_path / "mine.yaml").write_text(
        "thresholds: {alpha: 0.2}\n"
        "activities:\n"
        "  - name: Hover\n"
        "    scope: hand\n"
        "    when: {Moving: NotMove, ObjectInHand: 'Null', ObjectActedOn: Something, HandState: Open}\n")
    r = load_rules([tmp_path])
    assert r.thresholds["alpha"] == 0.2
    assert "Hover" in r.activity_names("hand")


def bad(tmp_path, text):
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(RulesError) as e:
        load_rules([tmp_path])
    msg = str(e.value)
    assert "\n" not in msg and "bad.yaml" in msg
    return msg


def test_unknown_attribute_is_named(tmp_path):
    msg = bad(tmp_path, "activities:\n  - {name: X, scope: hand, when: {Speed: Move}}\n")
    assert "X" in msg and "Speed" in msg


def test_unknown_value_is_named(tmp_path):
    msg = bad(tmp_path, "activities:\n  - {name: X, scope: hand, when: {Moving: Fast}}\n")
    assert "Fast" in msg and "Moving" in msg


def test_same_pattern_twice_is_refused(tmp_path):
    msg = bad(tmp_path, "activities:\n  - name: Grab\n    scope: hand\n    when: {Moving: NotMove, "
                        "ObjectInHand: Something, ObjectActedOn: 'Null', HandState: Close}\n")
    assert "Grab" in msg and "Take" in msg


def test_overlapping_pattern_is_refused(tmp_path):
    msg = bad(tmp_path, "activities:\n  - {name: AnyMove, scope: hand, when: {Moving: Move}}\n")
    assert "AnyMove" in msg and "overlaps" in msg


def test_missing_threshold_is_named():
    docs = packaged_docs()
    for _, d in docs:
        if d and "thresholds" in d:
            del d["thresholds"]["alpha"]
    with pytest.raises(RulesError, match="alpha"):
        parse_rules(docs)


def test_not_yaml_and_unsafe_yaml(tmp_path):
    msg = bad(tmp_path, "activities: [\n")
    assert "line" in msg
    # a python object tag must not be constructed by the safe loader
    msg = bad(tmp_path, "activities: !!python/object/apply:os.system ['true']\n")
    assert "bad.yaml" in msg


def test_alias_clash(tmp_path):
    msg = bad(tmp_path, "activities:\n  - name: Grab\n    aliases: [Grasp]\n    scope: hand\n"
                        "    when: {Moving: NotMove, ObjectInHand: 'Null', ObjectActedOn: Something, "
                        "HandState: Close}\n")
    assert "Grasp" in msg
