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
    # a still hand at its target still reaches: Moving is left out
    assert reach.pattern == {"ObjectInHand": "Null", "ObjectActedOn": "Something", "HandState": "Open"}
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
        "    when: {Moving: NotMove, ObjectInHand: 'Null', ObjectActedOn: Something, HandState: Close}\n")
    r = load_rules([tmp_path])
    assert r.thresholds.alpha == 0.2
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


def test_the_rules_name_roles_colours_and_report_order():
    r = load_rules()
    assert r.with_role("idle") == {"Idle"} and r.with_role("join") == {"PinInHole"}
    assert r.report_order[:7] == ("Reach", "Take", "Release", "Idle", "Approach", "Revolve", "PinInHole")
    assert set(r.report_order) == set(r.activity_names())
    assert r.colour("Reach") == "#1f77b4" and r.colour("NoSuchActivity") == ""
    assert r.activity("Grasp").name == "Take" and r.activity("Idle", "both").scope == "both"


def test_a_users_activity_joins_the_report_order_and_may_name_its_place(tmp_path):
    (tmp_path / "mine.yaml").write_text(
        "report_order: [Hover]\n"
        "activities:\n"
        "  - {name: Hover, scope: hand, colour: '#123456',\n"
        "     when: {Moving: NotMove, ObjectInHand: 'Null', ObjectActedOn: Something, HandState: Close}}\n")
    r = load_rules([tmp_path])
    assert r.report_order[-1] == "PutSomethingSomewhere" and "Hover" in r.report_order[:8]
    assert r.colour("Hover") == "#123456"


@pytest.mark.parametrize("entry, message", [
    ("role: dancing", "role must be one of action, idle, join, got 'dancing'"),
    ("colour: red", "colour must be written #rrggbb, got 'red'"),
    ("min_duration: -0.1", "min_duration must be a non-negative number of seconds, got -0.1"),
    ("min_duration: soon", "min_duration must be a non-negative number of seconds, got 'soon'"),
    ("min_duration: .inf", "min_duration must be a non-negative number of seconds, got inf"),
    ("min_duration: true", "min_duration must be a non-negative number of seconds, got True"),
    ("settle_floor: -0.01", "settle_floor must be a non-negative speed in m/s, got -0.01"),
    ("settle_floor: slow", "settle_floor must be a non-negative speed in m/s, got 'slow'"),
])
def test_a_bad_role_or_colour_is_refused_naming_the_activity(tmp_path, entry, message):
    (tmp_path / "mine.yaml").write_text(
        "activities:\n"
        f"  - {{name: Hover, scope: hand, {entry},\n"
        "     when: {Moving: NotMove, ObjectInHand: 'Null', ObjectActedOn: Something, HandState: Close}}\n")
    with pytest.raises(RulesError, match="activity 'Hover': " + message):
        load_rules([tmp_path])


def test_report_order_names_only_activities(tmp_path):
    (tmp_path / "mine.yaml").write_text("report_order: [Juggle]\n")
    with pytest.raises(RulesError, match="report_order: 'Juggle' is not an activity"):
        load_rules([tmp_path])


def test_every_activity_that_does_something_has_a_plan_of_known_primitives():
    r = load_rules()
    doing = {a.name for a in r.activities if a.role != "idle"}
    assert set(r.plans) == doing
    for plan in r.plans.values():
        assert all(p in r.primitives for p, _ in plan.steps)
    assert r.plan_for("PinInHole").steps[3] == ("release", "joined")     # the plan's own postcondition
    assert r.plan_for("Release").steps[0] == ("release", "released")     # the primitive's
    assert all(0 < p.time_limit <= 60 for p in r.primitives.values())


def test_a_users_plan_replaces_the_packaged_one_and_adds_primitives(tmp_path):
    (tmp_path / "mine.yaml").write_text(
        "primitives:\n  wiggle: {postcondition: holding, time_limit: 2}\n"
        "plans:\n  - {activity: Take, do: [find, approach, grasp, wiggle]}\n")
    r = load_rules([tmp_path])
    assert [p for p, _ in r.plan_for("Take").steps] == ["find", "approach", "grasp", "wiggle"]


@pytest.mark.parametrize("text, message", [
    ("plans:\n  - {activity: Juggle, do: [find]}\n", "plan of 'Juggle': 'Juggle' is not an activity"),
    ("plans:\n  - {activity: Take, do: [teleport]}\n", "plan of 'Take': unknown primitive 'teleport'"),
    ("plans:\n  - {activity: Take, do: []}\n", "plan of 'Take': 'do' must list primitives"),
    ("primitives:\n  zap: {postcondition: held, time_limit: -1}\n", "primitive 'zap': time_limit must be"),
    ("primitives:\n  zap: {time_limit: 1}\n", "primitive 'zap': needs a postcondition"),
])
def test_a_broken_plan_library_is_refused_naming_the_entry(tmp_path, text, message):
    (tmp_path / "mine.yaml").write_text(text)
    with pytest.raises(RulesError, match=message):
        load_rules([tmp_path])


def test_an_activity_without_a_plan_says_what_to_add(tmp_path):
    (tmp_path / "mine.yaml").write_text(
        "activities:\n  - {name: Hover, scope: hand,\n"
        "     when: {Moving: NotMove, ObjectInHand: 'Null', ObjectActedOn: Something, HandState: Close}}\n")
    with pytest.raises(RulesError, match="activity 'Hover' has no plan in the plan library"):
        load_rules([tmp_path]).plan_for("Hover")


def test_min_duration_is_read_per_activity_and_scope(tmp_path):
    r = load_rules()
    assert all(a.min_duration >= 0 for a in r.activities)
    assert r.activity("Take", "hand").min_duration > 0      # the packaged rules give every activity one
    (tmp_path / "mine.yaml").write_text(
        "activities:\n"
        "  - {name: Hover, scope: hand, min_duration: 0.25,\n"
        "     when: {Moving: NotMove, ObjectInHand: 'Null', ObjectActedOn: Something, HandState: Close}}\n"
        "  - {name: Wiggle, scope: hand,\n"
        "     when: {Moving: NotMove, ObjectInHand: Something, ObjectActedOn: Something, HandState: Open}}\n")
    r = load_rules([tmp_path])
    assert r.activity("Hover").min_duration == 0.25 and isinstance(r.activity("Hover").min_duration, float)
    assert r.activity("Wiggle").min_duration == 0.0          # not given: every run counts


def test_settle_floor_is_a_hand_movements_own_or_the_thresholds(tmp_path):
    r = load_rules()
    assert r.activity("PutSomethingSomewhere", "hand").settle_floor is None     # the threshold's
    assert r.activity("Release", "hand").settle_floor is None
    (tmp_path / "own.yaml").write_text(
        "activities:\n"
        "  - {name: Wave, scope: hand, settle_floor: 0.01,\n"
        "     when: {Moving: Move, ObjectInHand: 'Null', ObjectActedOn: Something, HandState: Close}}\n")
    assert load_rules([tmp_path]).activity("Wave", "hand").settle_floor == pytest.approx(0.01)
    (tmp_path / "mine.yaml").write_text(
        "activities:\n"
        "  - {name: Nudge, scope: both, settle_floor: 0.01,\n"
        "     when: {Moving: Move, ObjectDistance: far, CollideFlag: 'True', ConnectFlag: 'False'}}\n")
    with pytest.raises(RulesError, match="activity 'Nudge': settle_floor is for hand movements"):
        load_rules([tmp_path])
