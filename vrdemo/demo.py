"""The main job, end to end: a person demonstrates, vrdemo understands, the robot performs.

:func:`run_demo` has a simulated person assemble a truss in the PyBullet
world (a recording with truth, as a VR application would write it), reasons
over the recording (attributes, the C4.5 model, segments), scores the
recognition against the recording's truth, turns the segments into a plan,
has the simulated UR5 perform the plan on a table whose parts lie a little
off where the person found them, and compares the robot's assembly with the
person's. Everything it makes is written to one folder, pictures included;
:class:`DemoReport` says what happened.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

__all__ = ["DemoReport", "run_demo", "DEMO_SCENE", "DEMO_PERSON", "DEMO_SEED", "ROBOT_SEED"]

#: The demonstration the demo makes: scene, simulated person and seed.
DEMO_SCENE, DEMO_PERSON, DEMO_SEED = "truss_small", 3, 7
#: The robot's table: every part moved up to 3 cm and 15 degrees from the person's (seed 0: not moved).
ROBOT_SEED = 1


@dataclass
class DemoReport:
    """What the demo did: the recognition's scores, the plan, the robot's run, the files written."""
    recording: Path
    frames: int
    recognition: str
    plan_steps: int
    joins: int
    execution: object
    written: list = field(default_factory=list)
    seconds: float = 0.0

    @property
    def robot_succeeded(self) -> bool:
        return bool(self.execution is not None and self.execution.ok)


def _side_by_side(person_png: Path, robot_png: Path, path: Path, verdict: str) -> None:
    """The person's finished assembly beside the robot's, titled, in one picture.

    The two were taken with one camera (``picture_camera`` of the scene's
    table), so an assembly at the same place on the table is at the same
    place in both.
    """
    from matplotlib.image import imread

    from vrdemo.reasoner.plots import new_figure, save_figure
    fig = new_figure(13, 5.4)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.07, top=0.88, wspace=0.03)   # the pictures at full size
    for k, (png, title) in enumerate(((person_png, "the person's assembly (demonstration)"),
                                      (robot_png, "the robot's assembly (UR5)"))):
        ax = fig.add_subplot(1, 2, k + 1)
        ax.imshow(imread(str(png)))
        ax.set_title(title, fontsize=13)
        ax.set_axis_off()
    fig.suptitle(verdict, fontsize=13)
    fig.text(0.5, 0.03, "Both from the same camera, the whole table in view: the person stood at its "
                        "left end, the robot stands beyond its right end.", ha="center", fontsize=11)
    save_figure(fig, path)


def run_demo(out, *, scene: str = DEMO_SCENE, person: int = DEMO_PERSON, seed: int = DEMO_SEED,
             robot_seed: int = ROBOT_SEED, rules=None, model=None,
             say: Callable[[str], None] = print) -> DemoReport:
    """Run the whole road on a fresh simulated demonstration and write everything to ``out``.

    ``say`` receives one line at each stage and each robot primitive, as it happens.
    Everything is made in a temporary folder beside ``out`` and moved into
    ``out`` at the end.
    """
    t0 = time.perf_counter()
    final = Path(out)
    final.mkdir(parents=True, exist_ok=True)
    # everything is made in a folder beside the output and moved in at the end: a run that
    # fails leaves no partial files, and no file of an earlier run beside new ones
    out = Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=final.parent))
    try:
        report = _run(out, final, scene, person, seed, robot_seed, rules, model, say, t0)
        for name in report.written:
            os.replace(out / name, final / name)
        return report
    finally:
        shutil.rmtree(out, ignore_errors=True)


def _run(out, final, scene, person, seed, robot_seed, rules, model, say, t0) -> DemoReport:
    """:func:`run_demo`'s stages, writing into ``out``; the report names ``final``'s files."""
    from PIL import Image

    from vrdemo.reasoner.atomic import atomic_path
    from vrdemo.reasoner.evaluate import evaluate_recordings
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.plots import plot_confusion, plot_result_timeline
    from vrdemo.reasoner.report import segments_document, timeline_table, write_json
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.reasoner.taskgraph import plan_to_dict, plan_warnings, task_graph_from_results, write_task_graph
    from vrdemo.reasoner.tree import load_model
    from vrdemo.sim.physics.replay import replay
    from vrdemo.sim.record import record
    from vrdemo.sim.robot.executor import execute
    from vrdemo.sim.robot.world import RobotWorld
    from vrdemo.sim.scene import load_scene

    rules = rules or load_rules()
    model = model or load_model(None, rules)
    written = []

    def wrote(*names):
        written.extend(names)

    say(f"1/5 a simulated person (no. {person}, seed {seed}) assembles the {scene} scene in PyBullet ...")
    rec = record(scene, person, seed, out / "demonstration.jsonl.gz", physics=True)
    wrote("demonstration.jsonl.gz")

    say("2/5 recognising the activities (attributes, C4.5 model, segments) ...")
    res = reason(rec, model, frames_csv=out / "labels.csv", facts=out / "facts.nt")
    write_json(out / "segments.json", segments_document(res, final / "demonstration.jsonl.gz"))
    plot_result_timeline(res, out / "timeline.png", rules)
    wrote("labels.csv", "facts.nt", "segments.json", "timeline.png")
    say(timeline_table(res))

    say("3/5 scoring the recognition against the recording's truth ...")
    # scored as `vrdemo evaluate` scores recordings, this one alone, and drawn by the same function
    evaluation = evaluate_recordings([rec], lambda _: res, rules)
    scores = evaluation.report
    plot_confusion(evaluation, out / "confusion.png", what="This demonstration")
    wrote("confusion.png")
    say(scores.to_text())

    say("4/5 turning the segments into a plan ...")
    G = task_graph_from_results([res], rules)
    for warning in plan_warnings(G):
        say(warning)
    for name in ("plan.json", "plan.ttl", "plan.png"):
        write_task_graph(G, out / name, rules)
    wrote("plan.json", "plan.ttl", "plan.png")
    doc = plan_to_dict(G)
    joins = sum(1 for s in doc["steps"] if s.get("role") == "join")
    say(f"    {len(doc['steps'])} steps, {joins} joins")

    say(f"5/5 the UR5 performs the plan (parts moved up to 3 cm and 15 degrees, seed {robot_seed}) ...")
    layout = load_scene(scene)
    world = RobotWorld(layout, seed=robot_seed)
    try:
        run = execute(doc, world, rules, recording=rec, out=lambda line: say("    " + line))
        with atomic_path(out / "robot.png") as tmp:
            Image.fromarray(world.image()).save(tmp, format="PNG")
    finally:
        world.close()
    with atomic_path(out / "person.png") as tmp:      # the robot picture's camera (picture_camera)
        replay(rec, snapshot=tmp, table=layout.table)
    verdict = ("the robot built the person's assembly" if run.ok else
               "the robot did not build the person's assembly")
    _side_by_side(out / "person.png", out / "robot.png", out / "result.png", verdict)
    wrote("person.png", "robot.png", "result.png")
    return DemoReport(final / Path(rec).name, res.frames, scores.to_text(), len(doc["steps"]), joins, run, written,
                      time.perf_counter() - t0)
