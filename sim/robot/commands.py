"""``vrdemo execute``: the simulated UR5 performs a demonstrated plan (the main CLI calls ``register``).

``--behaviour-tree`` performs it as a py_trees behaviour tree (:mod:`.trees`), judged the same way.
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from ...options import SEED, add_common, add_option, detail
from ...reasoner.errors import VrdemoError
from ...reasoner.text_files import read_json_file

__all__ = ["register", "cmd_execute", "load_plan", "scene_for_plan", "seed_argument", "PLAN_VERSION"]

VIDEO_EVERY = 24      # control steps (1/120 s) between video frames: 5 a simulated second
#: The plan version read: the one ``reasoner.taskgraph.plan_json`` writes (tests check they agree).
PLAN_VERSION = 1
#: Where a plan comes from, for messages.
PLAN_HINT = "a plan is the JSON that vrdemo reason REC --taskgraph plan.json writes"


class ExecuteError(VrdemoError, ValueError):
    """Bad input to ``execute``: one line naming the file and the problem."""


def _fail(msg: str) -> int:
    print(f"vrdemo: error: {msg}", file=sys.stderr)
    return 2


def _scene_of_recording(path) -> str | None:
    import gzip
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rt", encoding="utf-8") as f:
        header = json.loads(f.readline())
    m = re.search(r"scene (\w+)", str(header.get("source", "")))
    return m.group(1) if m else None


def load_plan(path, rules):
    """(plan dict, recording path or None, the scene name the input names or None).

    A ``.json`` file is a plan (``reasoner.taskgraph.plan_json``); anything
    else is a recording, reasoned here into its plan
    (``reasoner.taskgraph.task_graph_from_results``).
    """
    path = Path(path)
    if path.is_dir():
        raise ExecuteError(f"{path}: is a folder; give a plan (.json) or a recording")
    if not path.is_file():
        raise ExecuteError(f"{path}: no such file")
    if path.suffix == ".json":
        return read_plan(path), None, None
    from ...reasoner.tree import load_model
    from ...reasoner.pipeline import reason
    from ...reasoner.taskgraph import plan_to_dict, task_graph_from_results
    try:
        res = reason(str(path), load_model(None, rules))     # the reader's own one-line errors first
        scene = _scene_of_recording(path)
        return plan_to_dict(task_graph_from_results([res], rules)), str(path), scene
    except VrdemoError:
        raise
    except OSError as e:
        raise ExecuteError(f"{path}: cannot read ({e.strerror or 'read error'})") from None
    except (ValueError, KeyError, TypeError):
        raise ExecuteError(f"{path}: not a plan (.json) nor a recording of format v1 "
                           f"(docs/recording-format.md)") from None


def read_plan(path) -> dict:
    """A plan document (``reasoner.taskgraph.plan_json``) from a file, checked as far as its format and
    version; a one-line :class:`ExecuteError` naming the file and the place otherwise."""
    path = Path(path)
    doc = read_json_file(path, ExecuteError, what="plan", hint=PLAN_HINT)
    if not isinstance(doc, dict) or doc.get("format") != "vrdemo-plan":
        raise ExecuteError(f"{path}: not a plan (no \"format\": \"vrdemo-plan\"); {PLAN_HINT}")
    version = doc.get("version")
    if type(version) is not int or version != PLAN_VERSION:
        shown = "missing" if "version" not in doc else json.dumps(version)
        raise ExecuteError(f"{path}: \"version\": {shown}: this vrdemo reads plans of version {PLAN_VERSION} "
                           f"only (what vrdemo reason REC --taskgraph plan.json writes)")
    return doc


def scene_for_plan(doc) -> str | None:
    """The packaged scene whose parts are exactly the plan's (name and type), if one is."""
    from ..scene import load_scene, scene_names
    want = dict(doc.get("objects", {}))
    for name in scene_names():
        s = load_scene(name)
        if {p.id: p.type for p in s.parts} == want:
            return name
    return None


def _write_images(world, frames, snapshot, video):
    from PIL import Image

    from ...reasoner.atomic import atomic_path
    written = []
    if snapshot:
        with atomic_path(snapshot) as tmp:
            Image.fromarray(world.image()).save(tmp, format="PNG")
        written.append(str(snapshot))
    if video and frames:
        with atomic_path(video) as tmp:
            ims = [Image.fromarray(f) for f in frames]
            ims[0].save(tmp, format="GIF", save_all=True, append_images=ims[1:],
                        duration=int(1000 * VIDEO_EVERY / 120), loop=0)
        written.append(str(video))
    return written


def cmd_execute(args) -> int:
    from ...reasoner.rules import load_rules
    from ..scene import SceneError, load_scene
    from .executor import check_plan, execute
    from .planner import PlanError
    from .world import RobotWorld
    for opt, out, ext in (("--snapshot", args.snapshot, ".png"), ("--video", args.video, ".gif")):
        if out and (Path(out).suffix.lower() != ext or not Path(out).resolve().parent.is_dir()):
            return _fail(f"{out}: {opt} must be a {ext} file in an existing folder")
    try:
        if args.scene:
            from ..commands import check_scene
            check_scene(args.scene)
        rules = load_rules(args.rules or ())
        doc, recording, named = load_plan(args.plan, rules)
        name = args.scene or named or scene_for_plan(doc)
        if name is None:
            raise ExecuteError(f"{args.plan}: no packaged scene has the plan's parts; give --scene")
        scene = load_scene(name)
        check_plan(doc, scene, rules)
    except (ExecuteError, SceneError, PlanError, VrdemoError) as e:
        return _fail(f"{args.plan}: {e}" if not str(e).startswith(str(args.plan)) else str(e))
    perform = execute
    if args.behaviour_tree:
        from .trees import execute_tree as perform
    client = None
    if args.gui:
        import pybullet

        from ..world import bullet_client
        client = bullet_client(pybullet.GUI)
    import time
    started = time.perf_counter()
    world = RobotWorld(scene, seed=args.seed, client=client)
    frames = []
    if args.video:
        world.every(VIDEO_EVERY, lambda: frames.append(world.image(320, 240)))
    try:
        report = perform(doc, world, rules, recording=recording)
        print(report.to_text(), flush=True)
        for path in _write_images(world, frames, args.snapshot, args.video):
            print(path)
    finally:
        world.close()
    detail(args, f"scene {name}, seed {args.seed}: ran in {time.perf_counter() - started:.1f} s")
    return 0 if report.ok else 1


#: A seed option's type (argparse): an integer 0..2**32-1, the one of every command.
seed_argument = SEED


def register(subparsers) -> None:
    p = subparsers.add_parser("execute", help="the simulated UR5 performs a plan (plan JSON or recording)",
                              description="The simulated UR5 performs a plan: a plan's JSON (vrdemo reason "
                                          "REC --taskgraph plan.json) or a recording, reasoned into its plan.")
    add_option(p, "plan", metavar="TASKGRAPH.json|REC", allowed="a plan .json file, or a recording",
               help="a plan (reason --taskgraph x.json) or a recording")
    add_option(p, "--scene", allowed="a shipped scene's name, or a scene YAML file",
               help="scene name (sim/scenes) or YAML file (default: the recording's, "
                    "or the packaged scene with the plan's parts)")
    p.add_argument("--seed", type=SEED, default=0, help="start perturbation: parts moved up to 3 cm, 15 degrees (0: none)")
    p.add_argument("--gui", action="store_true", help="show PyBullet's window")
    p.add_argument("--behaviour-tree", action="store_true",
                   help="perform the plan as a py_trees behaviour tree (the tree --taskgraph plan.xml writes "
                        "for BehaviorTree.CPP), judged the same way")
    add_option(p, "--snapshot", metavar="PNG", allowed="a .png file in an existing folder", help="PNG of the end")
    add_option(p, "--video", metavar="GIF", allowed="a .gif file in an existing folder", help="animated GIF of the run")
    add_common(p, model=False, reading=False)
    p.set_defaults(func=cmd_execute)


if __name__ == "__main__":   # stand-alone use: python -m vrdemo.sim.robot.commands
    from ...options import Parser
    ap = Parser(prog="vrdemo")
    register(ap.add_subparsers(dest="command", required=True, parser_class=Parser))
    a = ap.parse_args()
    sys.exit(a.func(a))
