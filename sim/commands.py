"""``vrdemo record`` and ``vrdemo replay`` (the main CLI calls ``register``).

Registering the commands imports nothing heavy (no numpy, no PyBullet), so
``vrdemo --help`` stays quick; each command imports what it needs when it runs.
"""
from __future__ import annotations

import contextlib
import os
import sys
import time
from pathlib import Path

from ..options import (SEED, Integer, Number, Parser, ProgressLine, UsageError, add_common, add_option,
                       check_output, detail, want_progress)

__all__ = ["register", "cmd_record", "cmd_replay", "shipped_scenes", "check_scene", "ReplayProgress",
           "PERSON_COUNT", "STYLE_NAMES"]

#: The longest a GIF frame can last, s (its delay is 16 bits of hundredths of a second).
GIF_LONGEST = 655.35
#: How many simulated people there are (``len(vrdemo.sim.humans.PERSONS)``, not imported to parse).
PERSON_COUNT = 8
#: The styles the simulated people can work in (``vrdemo.sim.humans.styles.STYLES``, not imported to parse).
STYLE_NAMES = ("reference", "gap", "profiles", "flowing", "continuous", "tremor", "layout", "bare")


def _fail(msg: str) -> int:
    print(f"vrdemo: error: {msg}", file=sys.stderr)
    return 2


def shipped_scenes() -> list[str]:
    """Names of the scenes shipped in ``sim/scenes`` (read without loading them)."""
    return sorted(p.stem for p in (Path(__file__).parent / "scenes").glob("*.yaml"))


def check_scene(name: str) -> None:
    """Refuse a ``--scene`` that is neither a shipped scene's name nor a file, before any work."""
    is_file_name = os.sep in name or name.endswith((".yaml", ".yml"))
    if is_file_name:
        if Path(name).is_dir():
            raise UsageError(f"--scene {name}: is a folder; give a scene YAML file")
        if not Path(name).is_file():
            raise UsageError(f"--scene {name}: no such file")
    elif name not in shipped_scenes():
        raise UsageError(f"--scene {name}: no shipped scene of that name (shipped: {', '.join(shipped_scenes())}; "
                         f"or give a scene YAML file)")


class ReplayProgress(ProgressLine):
    """Frames shown of a replay, on ``stream`` (stderr), and the last frame when it is reached.

    On a terminal one line, rewritten at most every ``every`` seconds (default
    0.5); elsewhere (a log) one line at most every 5 s. ``done`` ends the line.
    """

    def __init__(self, label: str, stream=None, every: float | None = None):
        super().__init__(stream, every)
        self.label = label

    def __call__(self, done: int, total: int) -> None:
        self.show(f"{self.label}: frame {done:,}/{total:,} ({100.0 * done / max(total, 1):.0f}%)",
                  final=done >= total)


def cmd_record(args) -> int:
    """``vrdemo record``: simulate a demonstration and write its recording; prints the path."""
    try:
        check_scene(args.scene)
        if not args.output.endswith((".jsonl", ".jsonl.gz")):
            raise UsageError(f"{args.output}: -o must end in .jsonl or .jsonl.gz")
        check_output(args.output, [".jsonl", ".gz"], "-o")
    except UsageError as e:
        return _fail(str(e))
    from .humans import PERSONS
    from .record import record
    from .scene import SceneError, load_scene
    if not 1 <= args.person <= len(PERSONS):
        return _fail(f"--person must be 1..{len(PERSONS)}, got {args.person}")
    try:
        scene = load_scene(args.scene)
    except SceneError as e:
        return _fail(str(e))
    if not scene.steps:
        return _fail(f"--scene {args.scene}: scene {scene.name} has no task steps to demonstrate")
    started = time.perf_counter()
    try:
        out = record(scene, args.person, args.seed, args.output, physics=not args.kinematic,
                     axes=args.axes, style=args.style)
    except OSError as e:
        return _fail(f"{args.output}: {e.strerror or e}")
    detail(args, f"recorded scene {scene.name}, person {args.person}, style {args.style}, seed {args.seed} in "
                 f"{time.perf_counter() - started:.1f} s")
    print(out)
    return 0


def _frames_of(path):
    """The header and frames ``replay`` renders, or a one-line refusal naming the file."""
    from .physics.replay import read_frames
    p = Path(path)
    if p.is_dir():
        raise UsageError(f"{path}: is a folder; give a recording")
    if not p.is_file():
        raise UsageError(f"{path}: no such file")
    try:
        header, frames = read_frames(path)
    except OSError as e:
        raise UsageError(f"{path}: cannot read ({e.strerror or 'read error'})") from None
    except UnicodeDecodeError:
        raise UsageError(f"{path}: not a recording (not UTF-8 text, nor gzipped)") from None
    except IndexError:                       # no line at all
        raise UsageError(f"{path}: empty file; a recording is JSON lines, a header first "
                         f"(docs/recording-format.md)") from None
    except ValueError as e:                  # the header is not JSON
        raise UsageError(f"{path}: line 1: the header is not JSON ({getattr(e, 'msg', 'bad JSON')}); "
                         f"a recording is JSON lines (docs/recording-format.md)") from None
    except (KeyError, TypeError, AttributeError):
        raise UsageError(f"{path}: not a recording of format v1 (docs/recording-format.md)") from None
    if not isinstance(header, dict) or "objects" not in header or "hands" not in header:
        raise UsageError(f"{path}: line 1: the header has no objects or hands (docs/recording-format.md)")
    if not frames:
        raise UsageError(f"{path}: no frames after the header")
    for f in (frames[0], frames[-1]):
        if not isinstance(f, dict) or isinstance(f.get("t"), bool) or not isinstance(f.get("t"), (int, float)):
            raise UsageError(f"{path}: a frame has no time t in seconds (docs/recording-format.md; "
                             f"vrdemo reason names the line)")
    return header, frames


def cmd_replay(args) -> int:
    """``vrdemo replay``: render a recording; prints the files written."""
    try:
        if args.at is not None and not args.snapshot:
            raise UsageError(f"--at {args.at:g}: the time of a snapshot; give --snapshot PNG too")
        if not (args.snapshot or args.video or args.gui):
            raise UsageError("replay: nothing to do; give --snapshot PNG, --video GIF or --gui")
        check_output(args.snapshot, [".png"], "--snapshot")
        check_output(args.video, [".gif"], "--video")
        if args.snapshot and args.video and Path(args.snapshot).resolve() == Path(args.video).resolve():
            raise UsageError(f"{args.snapshot}: --snapshot and --video name the same file")
        _, frames = _frames_of(args.recording)
        t0, t1 = frames[0]["t"], frames[-1]["t"]
        if args.at is not None and not t0 <= args.at <= t1:
            raise UsageError(f"{args.recording}: --at {args.at:g}: outside the recording, which runs "
                             f"from {t0:g} to {t1:g} s")
        step = (t1 - t0) / max(1, len(frames) - 1)         # s between frames: a GIF frame lasts every * step
        if args.video and step > 0 and args.every * step > GIF_LONGEST:
            raise UsageError(f"--every {args.every}: GIF frames that far apart in this recording would last "
                             f"longer than a GIF frame can ({GIF_LONGEST:g} s): give --every "
                             f"{max(1, int(GIF_LONGEST / step))} or less")
    except UsageError as e:
        return _fail(str(e))
    from ..reasoner.atomic import atomic_path
    from .physics.replay import replay
    progress = ReplayProgress(f"replay {Path(args.recording).name}") if want_progress(args) else None
    started = time.perf_counter()
    try:
        with contextlib.ExitStack() as outputs:            # both files appear at the end, or neither
            tmp = {k: outputs.enter_context(atomic_path(v)) if v else None
                   for k, v in (("snapshot", args.snapshot), ("video", args.video))}
            info = replay(args.recording, snapshot=tmp["snapshot"], video=tmp["video"], gui=args.gui,
                          every=args.every, at=args.at, progress=progress)
            if tmp["video"] and "video" not in info:
                raise UsageError(f"{args.video}: no frame to put in the GIF")
    except UsageError as e:
        return _fail(str(e))
    except KeyError as e:                    # a frame without a field the renderer reads
        return _fail(f"{args.recording}: cannot replay: a frame has no {e.args[0]} field "
                     f"(docs/recording-format.md; vrdemo reason names the line)")
    except (TypeError, AttributeError, IndexError):
        return _fail(f"{args.recording}: cannot replay: a frame is not of format v1 "
                     f"(docs/recording-format.md; vrdemo reason names the line)")
    except (OSError, ValueError) as e:
        first = getattr(e, "strerror", None) or (str(e).splitlines()[0] if str(e) else "read error")
        return _fail(f"{args.recording}: cannot replay: {first}")
    finally:
        if progress is not None:
            progress.done()
    detail(args, f"rendered {info.get('frames', 0):,} frames in {time.perf_counter() - started:.1f} s")
    for k in ("snapshot", "video"):
        if getattr(args, k):
            print(getattr(args, k))
    return 0


def register(subparsers) -> None:
    """Add ``record`` and ``replay`` to an argparse sub-command set."""
    p = subparsers.add_parser(
        "record", help="simulate a person demonstrating a scene's task",
        description="Simulate a person demonstrating a scene's task steps and write the recording "
                    "(format v1) with the truth of every frame. The same scene, person and seed "
                    "give the same bytes.")
    add_option(p, "--scene", default="truss", metavar="SCENE", allowed="a shipped scene's name, or a scene YAML file",
               help=f"shipped scene ({', '.join(shipped_scenes())}) or a scene YAML file "
                    "(default: %(default)s)")
    p.add_argument("--person", type=Integer(1, PERSON_COUNT), default=1, metavar="N",
                   help=f"simulated person 1..{PERSON_COUNT} (speed, handedness, tremor, hesitation differ; "
                        "default: %(default)s)")
    p.add_argument("--seed", type=SEED, default=0,
                   help="seed of the person's randomness: timings, grasp points, noise "
                        "(default: %(default)s)")
    add_option(p, "-o", "--output", required=True, metavar="PATH",
               allowed="a .jsonl or .jsonl.gz file in an existing folder",
               help="recording to write (.jsonl, or .jsonl.gz gzipped)")
    p.add_argument("--style", choices=STYLE_NAMES, default="reference",
                   help="how the person does the task: reference; gap (touching parts 1-4 mm apart); "
                        "profiles (movements that peak early or late, or cruise); flowing (the push flows "
                        "out of the turn); continuous (carry, approach, turn and push as one movement); "
                        "tremor (slower, larger); layout (parts up to 6 cm and 30 degrees from their places); "
                        "bare (poses and grips only: held, contacts, connectable and snaps left out) "
                        "(default: %(default)s)")
    p.add_argument("--kinematic", action="store_true",
                   help="kinematic world (no physics, as the shipped examples) instead of PyBullet")
    p.add_argument("--axes", choices=["z-up", "unity"], default="z-up",
                   help="axes of the written file: z-up (right-handed, x forward) or unity "
                        "(Unity's left-handed y-up, as a Unity recorder writes) (default: %(default)s)")
    add_common(p, model=False, reading=False, rules=False)
    p.set_defaults(func=cmd_record)
    r = subparsers.add_parser(
        "replay", help="render a recording with PyBullet",
        description="Render a recording with PyBullet's TinyRenderer (no display needed): a PNG "
                    "snapshot, an animated GIF, or play it in PyBullet's window.")
    add_option(r, "recording", allowed="a .jsonl or .jsonl.gz file",
               help="recording to render (.jsonl or .jsonl.gz, format v1)")
    r.add_argument("--gui", action="store_true", help="play it in PyBullet's window in real time (needs a display)")
    add_option(r, "--snapshot", metavar="PNG", allowed="a .png file",
               help="write a PNG of the last frame (or of the frame at --at)")
    add_option(r, "--at", type=Number("seconds"), metavar="S",
               allowed="number (seconds), within the recording's time span",
               help="time of the snapshot, s (default: the last frame)")
    add_option(r, "--video", metavar="GIF", allowed="a .gif file", help="write an animated GIF of the recording")
    r.add_argument("--every", type=Integer(1), default=9, metavar="N",
                   help="every N-th frame goes into the GIF (default: %(default)s, 10 a second at 90 Hz)")
    add_common(r, model=False, reading=False, rules=False, progress=True)
    r.set_defaults(func=cmd_replay)


def main(argv=None) -> int:   # stand-alone use: python -m vrdemo.sim.commands
    """Run ``record`` or ``replay`` without the rest of the CLI."""
    ap = Parser(prog="vrdemo")
    register(ap.add_subparsers(dest="command", required=True, parser_class=Parser))
    args = ap.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
