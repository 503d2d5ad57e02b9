"""The demo's pictures: the person's and the robot's assembly through one camera, and the
demonstration's confusion counted and drawn as `vrdemo evaluate` counts and draws it."""
import numpy as np
import pytest

pytest.importorskip("pybullet")


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """One demo run, with every camera image PyBullet renders, the robot's end state and the
    confusion pictures drawn recorded."""
    from vrdemo.sim.physics.engine import BulletClient, pybullet
    from vrdemo.sim.robot.world import RobotWorld
    import vrdemo.reasoner.plots as plots
    from vrdemo.demo import run_demo

    renders, ends, drawn = [], [], []
    end_state, real_confusion = RobotWorld.end_state, plots.plot_confusion

    def get_camera_image(self, width, height, view, proj, **kw):
        renders.append({"client": self._client, "size": (width, height), "view": list(view),
                        "proj": list(proj), **{k: v for k, v in kw.items() if k != "flags"}})
        return pybullet.getCameraImage(width, height, view, proj, physicsClientId=self._client, **kw)

    def spy_end_state(self):
        ends.append(end_state(self))
        return ends[-1]

    def spy_confusion(evaluation, path, **kw):
        drawn.append((evaluation, kw))
        return real_confusion(evaluation, path, **kw)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(BulletClient, "getCameraImage", get_camera_image, raising=False)
        mp.setattr(RobotWorld, "end_state", spy_end_state)
        mp.setattr(plots, "plot_confusion", spy_confusion)
        out = tmp_path_factory.mktemp("demo")
        report = run_demo(out, say=lambda line: None)
    return {"out": out, "report": report, "renders": renders, "ends": ends, "drawn": drawn}


def _pictures(renders):
    """(person's, robot's) picture renders. The demo pictures the robot's assembly once the arm
    is done (the world's last render, after its cameras' views), then replays the recording for
    the person's (one render, the snapshot): they are the run's last two renders."""
    robot, person = renders[-2:]
    return person, robot


def _box_corners(pos, quat, size):
    from vrdemo.sim.robot.perception import quat_to_matrix
    half = np.asarray(size, float) / 2
    signs = np.array([(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    return np.asarray(pos, float) + (signs * half) @ quat_to_matrix(quat).T


def test_the_person_and_the_robot_are_pictured_with_one_camera(demo):
    from PIL import Image
    from vrdemo.demo import DEMO_SCENE
    from vrdemo.sim.physics.engine import pybullet
    from vrdemo.sim.physics.replay import picture_camera
    from vrdemo.sim.scene import load_scene

    person, robot = _pictures(demo["renders"])
    # the same eye, target, field of view, image size, light and renderer
    same = {k: v for k, v in person.items() if k != "client"}
    assert same == {k: v for k, v in robot.items() if k != "client"}
    assert same["renderer"] == pybullet.ER_TINY_RENDERER
    cam = picture_camera(load_scene(DEMO_SCENE).table)
    assert person["size"] == (cam.width, cam.height) == (640, 480)
    assert person["view"] == pytest.approx(cam.view_matrix().T.ravel().tolist())
    assert person["proj"] == pytest.approx(cam.projection_matrix().T.ravel().tolist())
    # the robot's own cameras are other cameras: the picture is not one of them
    assert all(r["view"] != robot["view"] for r in demo["renders"] if r is not robot and r is not person)
    for name in ("person.png", "robot.png"):
        assert Image.open(demo["out"] / name).size == (640, 480)


def test_both_assemblies_are_in_the_picture(demo):
    from vrdemo.demo import DEMO_SCENE
    from vrdemo.sim.physics.replay import picture_camera, read_frames
    from vrdemo.sim.scene import load_scene

    scene = load_scene(DEMO_SCENE)
    sizes = {p.id: p.size for p in scene.parts}
    cam = picture_camera(scene.table)
    _, frames = read_frames(demo["report"].recording)
    person = {}                 # where the replay shows each part last (a frame lists the parts that moved)
    for f in frames:
        person.update({o: (v["pos"], v["quat"]) for o, v in f.get("objects", {}).items()})
    robot = demo["ends"][-1].poses                  # the judge's look at the finished assembly
    assert set(person) == set(robot) == set(sizes)
    for poses in (person, robot):
        for o, (pos, quat) in poses.items():
            rc = cam.project(_box_corners(pos, quat, sizes[o]))
            assert (rc >= 0).all() and (rc[:, 0] < cam.height).all() and (rc[:, 1] < cam.width).all(), o
    # and the robot's picture shows its assembly: no frame of the table alone
    assert demo["report"].robot_succeeded


def test_the_demonstrations_confusion_is_counted_and_drawn_as_evaluate_does(demo):
    from vrdemo.reasoner.evaluate import evaluate_recordings
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.reasoner.tree import load_model

    ((evaluation, kw),) = demo["drawn"]
    assert kw == {"what": "This demonstration"} and evaluation.recordings == 1
    rules = load_rules()
    model = load_model(None, rules)
    again = evaluate_recordings([demo["report"].recording], lambda p: reason(p, model), rules)
    assert evaluation.report.to_dict() == again.report.to_dict()
    assert demo["report"].recognition == again.report.to_text()
    # the (none) row holds the frames left out of the text report's matrix
    full = evaluation.report.every_frame()
    assert full.support[full.labels.index(None)] == evaluation.report.no_activity().frames
    assert full.total == sum(evaluation.report.frames.values())
