"""The simulated world reads its thresholds from the rules, as the recogniser does."""
import numpy as np
import pytest

from vrdemo.reasoner.geometry import box_distance
from vrdemo.reasoner.rules import load_rules
from vrdemo.sim.thresholds import WORLD_THRESHOLDS, load_thresholds

pytestmark = pytest.mark.sim


def test_the_rules_values():
    rules = load_rules()
    assert load_thresholds() == {k: getattr(rules.thresholds, k) for k in WORLD_THRESHOLDS}
    assert load_thresholds()["grasp_radius"] == rules.thresholds.grasp_radius


def test_a_users_rules_folder_changes_them(tmp_path):
    (tmp_path / "t.yaml").write_text("thresholds: {grasp_radius: 0.07, epsilon_d: 0.03}\n")
    thr = load_thresholds(load_rules([tmp_path]))
    assert thr["grasp_radius"] == 0.07 and thr["epsilon_d"] == 0.03
    assert load_thresholds()["grasp_radius"] == load_rules().thresholds.grasp_radius   # not cached over


def test_a_copy_each_time():
    a = load_thresholds()
    a["grasp_radius"] = 5.0
    assert load_thresholds()["grasp_radius"] != 5.0


def test_demonstrations_default_to_the_rules_and_the_scenes_cubes(tmp_path):
    from vrdemo.sim.humans import demonstrate
    from vrdemo.sim.scene import load_scene
    demo = demonstrate(load_scene("screw"), 1, 0)
    assert demo.thresholds["grasp_radius"] == load_rules().thresholds.grasp_radius
    src = (load_scene("screw").path)
    text = open(src).read().replace("ccc_size: 0.02", "ccc_size: 0.05")
    assert "ccc_size: 0.05" in text
    (tmp_path / "big.yaml").write_text(text)
    demo = demonstrate(load_scene(tmp_path / "big.yaml"), 1, 0)
    assert demo.thresholds["ccc_size"] == 0.05          # the scene's collision cubes, not a fixed default
    given = demonstrate(load_scene(tmp_path / "big.yaml"), 1, 0, thresholds={"ccc_size": 0.03})
    assert given.thresholds["ccc_size"] == 0.03


@pytest.mark.parametrize("scene,person,seed", [("truss_small", 3, 0), ("truss", 5, 1), ("screw", 7, 2)])
def test_the_scripted_hand_closes_well_inside_the_grasp_radius(scene, person, seed):
    # the script's grip closes near the part it means to take, so the world's grasp
    # radius (the rules') takes that part; a radius half as large would too
    from vrdemo.sim.humans import GRASP_HEIGHT, demonstrate
    from vrdemo.sim.physics.kinematic import play_kinematic
    from vrdemo.sim.scene import load_scene
    sc = load_scene(scene)
    demo = demonstrate(sc, person, seed)
    frames = play_kinematic(demo)
    half = {p.id: p.half for p in sc.parts}
    pose = {}
    closes = 0
    for k, f in enumerate(frames):
        for o, v in f["objects"].items():
            pose[o] = (np.asarray(v["pos"]), np.asarray(v["quat"]))
        for i, h in enumerate(demo.hands):
            if k and demo.grip[k - 1, i] == 0 and demo.grip[k, i] == 1:
                closes += 1
                taken = f["held"][h]
                assert taken is not None, (h, f["t"])
                d = float(box_distance(demo.hand_pos[k, i], *pose[taken], half[taken]))
                assert d <= GRASP_HEIGHT[1] + 0.01 < demo.thresholds["grasp_radius"] / 2
    planned = sum(1 for h in demo.hands for _, v in demo.plan.grips[h] if v == 1)
    assert closes == planned >= sum(1 for s in sc.steps if s.kind == "join") + 1   # every scripted grasp
