"""What every ``vrdemo`` command shares: its parser, common options, checked numbers, outputs, progress.

The commands themselves are in :mod:`vrdemo.cli` (and the simulator's in
``vrdemo.sim.commands`` and ``vrdemo.sim.robot.commands``); this module
holds nothing that does a command's work. :func:`reference` writes the
table of every option (``docs/cli.md``): ``python3 -m vrdemo.options``.
"""
from __future__ import annotations

import argparse
import contextlib
import gc
import glob
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from vrdemo.reasoner.errors import VrdemoError

__all__ = ["UsageError", "HelpFormatter", "Parser", "SubParser", "add_command", "add_common", "add_option",
           "Integer", "Number", "SchedulerAddress", "SEED", "MAX_SEED", "STDOUT", "Progress", "ProgressLine",
           "want_progress", "add_batch",
           "quiet", "verbose", "say", "detail", "check_output", "one_to_stdout", "output_file",
           "expand_recordings", "expand_inputs", "fewer_collections", "is_pattern", "RECORDING_ENDINGS", "read_text",
           "allowed_values", "reference"]

#: The file name that means standard output, for outputs that are text.
STDOUT = "-"
#: The largest seed (numpy's and Python's generators take 32-bit seeds the same everywhere).
MAX_SEED = 2 ** 32 - 1


class UsageError(VrdemoError, ValueError):
    """A command-line problem that argparse cannot see."""


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Help that shows each option's default where it has a real one (not None or False)."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if ("%(default)" not in text and "default:" not in text and default is not None and default is not False
                and default != argparse.SUPPRESS and action.option_strings and not isinstance(default, list)):
            text += " (default: %(default)s)"
        return text


class Parser(argparse.ArgumentParser):
    """A parser whose errors are one line, ``vrdemo: error: ...``, exit status 2, as every other error."""

    def __init__(self, *a, **kw):
        kw.setdefault("formatter_class", HelpFormatter)
        super().__init__(*a, **kw)

    def parse_args(self, args=None, namespace=None):
        ns, extras = self.parse_known_args(args, namespace)
        if extras:                                 # said by the command they were given to
            sub = _commands(self).get(getattr(ns, "command", None), self)
            sub.error(f"unrecognized arguments: {' '.join(extras)}")
        return ns

    def error(self, message):
        text = " ".join(str(message).split())
        if text.startswith("argument "):           # "argument --seed: must be ..." -> "--seed: must be ..."
            text = text[len("argument "):]
        if "must be" not in text:                  # argparse's own words: say where the rest is told
            text += f" (see {self.prog} --help)"
        self.exit(2, f"vrdemo: error: {text}\n")


#: Subcommand parsers are the same kind of parser.
SubParser = Parser


# --------------------------------------------------------------------------- numbers

def _shown(text) -> str:
    """A value as the user typed it, on one line and short."""
    s = str(text)
    if not s.isprintable():
        s = s.encode("unicode_escape").decode("ascii")
    return s if len(s) <= 40 else s[:37] + "..."


class Integer:
    """argparse ``type=``: an integer from ``lo`` to ``hi`` (``None``: no bound), or a one-line refusal.

    >>> Integer(1)("3"), Integer(1).allowed, Integer(0, 9).allowed
    (3, 'integer 1 or more', 'integer 0..9')
    """

    def __init__(self, lo: int | None = None, hi: int | None = None):
        self.lo, self.hi = lo, hi

    @property
    def allowed(self) -> str:
        if self.lo is not None and self.hi is not None:
            return f"integer {self.lo}..{self.hi}"
        if self.lo is not None:
            return f"integer {self.lo} or more"
        if self.hi is not None:
            return f"integer {self.hi} or less"
        return "integer"

    def __call__(self, text) -> int:
        try:
            value = int(str(text).strip())
        except ValueError:            # a word, a fraction, or more digits than Python converts
            value = None
        if value is None or (self.lo is not None and value < self.lo) or (self.hi is not None and value > self.hi):
            raise argparse.ArgumentTypeError(f"must be an {self.allowed}, got {_shown(text)}")
        return value

    def __repr__(self):
        return self.allowed


class Number:
    """argparse ``type=``: a finite number (``unit`` says of what), or a one-line refusal.

    >>> Number("seconds")("1.5"), Number("seconds").allowed
    (1.5, 'number (seconds)')
    """

    def __init__(self, unit: str = ""):
        self.unit = unit

    @property
    def allowed(self) -> str:
        return f"number ({self.unit})" if self.unit else "number"

    def __call__(self, text) -> float:
        try:
            value = float(str(text).strip())
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a {self.allowed}, got {_shown(text)}")
        return value

    def __repr__(self):
        return self.allowed


#: A seed option's type (every seed of every command).
SEED = Integer(0, MAX_SEED)


class Speed(Number):
    """argparse ``type=``: how many times faster than real time, a number 0 or more (0: as fast as possible).

    >>> Speed()("10"), Speed()("0"), Speed().allowed
    (10.0, 0.0, 'number 0 or more (times real time; 0: as fast as it goes)')
    """

    allowed = "number 0 or more (times real time; 0: as fast as it goes)"

    def __call__(self, text) -> float:
        value = super().__call__(text) if str(text).strip() else math.nan
        if value < 0:
            raise argparse.ArgumentTypeError(f"must be a {self.allowed}, got {_shown(text)}")
        return value


class HostPort:
    """argparse ``type=``: ``HOST:PORT`` (``port_only``: ``PORT`` alone too, on loopback), as ``(host, port)``.

    >>> HostPort()("127.0.0.1:5555"), HostPort(port_only=True)("8080"), HostPort()("[::1]:0")
    (('127.0.0.1', 5555), ('127.0.0.1', 8080), ('::1', 0))
    """

    def __init__(self, port_only: bool = False):
        self.port_only = port_only

    @property
    def allowed(self) -> str:
        return ("PORT (on loopback) or HOST:PORT, the port 0..65535 (0: a free one)" if self.port_only
                else "HOST:PORT, the port 0..65535 (0: a free one)")

    def __call__(self, text) -> tuple[str, int]:
        s = str(text).strip()
        host, sep, port = s.rpartition(":")
        if not sep and self.port_only:
            host = "127.0.0.1"
        host = host[1:-1] if host.startswith("[") and host.endswith("]") else host      # [IPv6]
        if (not host or not port.isdigit() or not 0 <= int(port) <= 65535
                or not all(c.isalnum() or c in ".-_:" for c in host)):
            raise argparse.ArgumentTypeError(f"must be {self.allowed}, got {_shown(text)}")
        return host, int(port)

    def __repr__(self):
        return self.allowed


class SchedulerAddress:
    """argparse ``type=``: a Dask scheduler's address, ``tcp://HOST:PORT`` (or ``tls://``), or a one-line refusal.

    >>> SchedulerAddress()("tcp://10.0.0.5:8786")
    'tcp://10.0.0.5:8786'
    """

    allowed = "a Dask scheduler's address, tcp://HOST:PORT"

    def __call__(self, text) -> str:
        s = str(text).strip()
        scheme, _, rest = s.partition("://")
        host, _, port = rest.rpartition(":")
        host = host[1:-1] if host.startswith("[") and host.endswith("]") else host      # [IPv6]
        if (scheme not in ("tcp", "tls") or not host or not port.isdigit() or not 0 < int(port) < 65536
                or not all(c.isalnum() or c in ".-_:" for c in host)):
            raise argparse.ArgumentTypeError(f"must be a Dask scheduler's address, tcp://HOST:PORT, "
                                             f"got {_shown(text)}")
        return s

    def __repr__(self):
        return self.allowed


# --------------------------------------------------------------------------- options

def add_option(p, *flags, allowed: str | None = None, **kw):
    """``p.add_argument(*flags, **kw)``; ``allowed`` is what the option takes, in words, for docs/cli.md."""
    action = p.add_argument(*flags, **kw)
    if allowed is not None:
        action.allowed = allowed
    return action


def add_batch(p) -> None:
    """``--workers`` and ``--scheduler``: the commands that run over many recordings at once (:mod:`vrdemo.batch`)."""
    where = p.add_mutually_exclusive_group()
    add_option(where, "--workers", type=Integer(1), metavar="N",
               help="recordings done at once, each in a worker process of this machine (default: its "
                    "cores; 1: one after another in this process)")
    add_option(where, "--scheduler", type=SchedulerAddress(), metavar="ADDRESS",
               help="run on the Dask cluster whose scheduler is at ADDRESS (default: DASK_SCHEDULER_ADDRESS "
                    "when it is set and --workers is not given)")


def add_common(p, model: bool = True, reading: bool = True, rules: bool = True,
               progress: bool = False, batch: bool = False) -> None:
    """The options commands share: ``--rules``; ``--model`` (``model``); the recording reader's
    (``reading``); ``--workers`` and ``--scheduler`` (``batch``, :func:`add_batch`); ``--progress``
    (``reading`` or ``progress``); ``--quiet`` and ``--verbose`` (every command)."""
    if rules:
        add_option(p, "--rules", action="append", metavar="DIR", allowed="a rules folder (YAML files); repeatable",
                   help="extra rules folder (YAML); may be repeated")
    if model:
        add_option(p, "--model", metavar="MODEL.json", allowed="a model file (what vrdemo train writes)",
                   help="activity model (default: the packaged one)")
    if reading:
        p.add_argument("--allow-truncated", action="store_true",
                       help="use the frames before a cut-off last line (reported)")
        p.add_argument("--skip-bad-frames", action="store_true",
                       help="skip frames that break the format (each counted in the report)")
        p.add_argument("--min-frames", type=Integer(1), default=1, metavar="N",
                       help="smoothing: merge segments shorter than N frames (1: none)")
    if batch:
        add_batch(p)
    if reading or progress:
        p.add_argument("--progress", action="store_true",
                       help="show progress even when not on a terminal (a line every few seconds)")
    loud = p.add_mutually_exclusive_group()
    loud.add_argument("-q", "--quiet", action="store_true",
                      help="print only errors and the command's main output (no progress, notes or report)")
    loud.add_argument("-v", "--verbose", action="store_true",
                      help="print more on stderr: what was read and written, and timings")


def add_command(sub, name: str, func, help: str, arguments=(), *, model: bool = True,
                reading: bool = True, batch: bool = False, rules: bool = True, progress: bool = False):
    """A subcommand from a table: ``arguments`` are ``(flags, keyword arguments)`` pairs
    (``allowed``: what the option takes, in words, for docs/cli.md); ``batch``: it runs over many
    recordings at once (``--workers``, ``--scheduler``); ``rules``, ``progress``: it takes
    ``--rules``, ``--progress`` (:func:`add_common`)."""
    p = sub.add_parser(name, help=help, description=help[:1].upper() + help[1:] + ".")
    for flags, kw in arguments:
        add_option(p, *((flags,) if isinstance(flags, str) else flags), **kw)
    add_common(p, model=model, reading=reading, rules=rules, progress=progress, batch=batch)
    p.set_defaults(func=func)
    return p


def quiet(args) -> bool:
    return bool(getattr(args, "quiet", False))


def verbose(args) -> bool:
    return bool(getattr(args, "verbose", False))


def say(args, *lines) -> None:
    """Lines on stderr that are not the command's output (notes, what was read), unless ``--quiet``."""
    if not quiet(args):
        for line in lines:
            print(line, file=sys.stderr, flush=True)


def detail(args, *lines) -> None:
    """Lines on stderr only with ``--verbose``."""
    if verbose(args):
        for line in lines:
            print(line, file=sys.stderr, flush=True)


# --------------------------------------------------------------------------- progress

def _is_tty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):      # no isatty, or a closed stream
        return False


class ProgressLine:
    """One progress line on ``stream`` (stderr): rewritten in place (``\\r``) on a terminal, at
    most every ``every`` seconds (0.5); elsewhere (a log, a pipe) a line of its own at most every
    5 s, never a carriage return. No colour is ever written (``NO_COLOR`` is honoured trivially)."""

    def __init__(self, stream=None, every: float | None = None):
        self.stream = stream if stream is not None else sys.stderr
        self.tty = _is_tty(self.stream)
        self.every = every if every is not None else (0.5 if self.tty else 5.0)
        self.shown = False
        self.last = -math.inf
        self.width = 0

    def show(self, text: str, final: bool = False) -> None:
        now = time.monotonic()
        if now - self.last < self.every and not final:
            return
        self.last = now
        if self.tty:
            print("\r" + text.ljust(self.width), end="", file=self.stream, flush=True)
            self.width = len(text)
        else:
            print(text, file=self.stream, flush=True)
        self.shown = True

    def clear(self) -> None:
        """Blank the line (on a terminal), so that other lines can be printed; the next :meth:`show` redraws it."""
        if self.shown and self.tty and self.width:
            print("\r" + " " * self.width + "\r", end="", file=self.stream, flush=True)
            self.width = 0
            self.last = -math.inf

    def done(self) -> None:
        """End the line (on a terminal)."""
        if self.shown and self.tty:
            print(file=self.stream, flush=True)


class Progress(ProgressLine):
    """Frames read of a recording (``progress(frames)``), when ``enabled``."""

    def __init__(self, label: str, enabled: bool, stream=None, every: float | None = None):
        super().__init__(stream, every)
        self.label, self.enabled = label, enabled
        self.t0 = time.monotonic()

    def __call__(self, frames: int):
        if self.enabled:
            rate = frames / max(time.monotonic() - self.t0, 1e-9)
            self.show(f"{self.label}: {frames:,} frames ({rate:,.0f}/s)")


def want_progress(args) -> bool:
    """Progress on stderr: asked for (``--progress``), or stderr is a terminal; never with ``--quiet``."""
    if quiet(args):
        return False
    return bool(getattr(args, "progress", False)) or _is_tty(sys.stderr)


# --------------------------------------------------------------------------- outputs

def check_output(path, exts, what, stdout: bool = False) -> None:
    """Refuse an output name with the wrong ending, or in a folder that does not exist, before any work.

    ``stdout``: the output is text, and ``-`` writes it on standard output.
    """
    if path is None:
        return
    if path == STDOUT:
        if stdout:
            return
        raise UsageError(f"{what} -: this output is not text, so it cannot go to standard output; "
                         f"give a file name ending in {' or '.join(exts)}")
    ext = "".join(Path(path).suffixes[-1:]).lower()
    if ext not in exts:
        raise UsageError(f"{path}: {what} must end in {' or '.join(exts)}" + (" (or be -: standard output)"
                                                                              if stdout else ""))
    if Path(path).is_dir():
        raise UsageError(f"{path}: {what} is a folder; give a file name")
    parent = Path(path).resolve().parent
    if not parent.is_dir():
        raise UsageError(f"{path}: folder {parent} does not exist")


def one_to_stdout(**outputs) -> str | None:
    """The option whose output is ``-`` (standard output), refusing two; ``outputs``: option -> path."""
    named = [opt for opt, path in outputs.items() if path == STDOUT]
    if len(named) > 1:
        raise UsageError(f"only one output can go to standard output (- given to {' and '.join(named)})")
    return named[0] if named else None


@contextlib.contextmanager
def output_file(path, ext: str):
    """A file name to write an output under: renamed to ``path`` at the end (``reasoner.atomic``), or
    for ``-`` a temporary file whose text goes to standard output at the end. On failure nothing appears."""
    if path != STDOUT:
        from vrdemo.reasoner.atomic import atomic_path
        with atomic_path(path) as tmp:
            yield tmp
        return
    folder = tempfile.mkdtemp(prefix="vrdemo-stdout-")
    try:
        tmp = os.path.join(folder, "output" + ext)
        yield tmp
        sys.stdout.flush()
        with open(tmp, encoding="utf-8") as f:
            shutil.copyfileobj(f, sys.stdout, 1 << 20)
        sys.stdout.flush()
    finally:
        shutil.rmtree(folder, ignore_errors=True)


#: The endings of recording files (what a folder or a pattern is searched for).
RECORDING_ENDINGS = (".jsonl", ".jsonl.gz")


def is_pattern(path) -> bool:
    """Whether ``path`` is a glob pattern (``*``, ``?`` or ``[``) rather than a file that exists."""
    return any(c in str(path) for c in "*?[") and not Path(path).exists()


def expand_recordings(paths) -> list[str]:
    """Recordings named, the recordings inside folders named, and those a glob pattern matches
    (``*``, ``?``, ``[...]``; ``**`` spans folders), in the order given; a folder's and a pattern's in
    the order of their names.

    A pattern is expanded here, so that it works when the shell has not (quoted, or on a shell that
    does not expand): the files it matches that end in .jsonl or .jsonl.gz, and the recordings inside the
    folders it matches.
    """
    return expand_inputs(paths, RECORDING_ENDINGS, "recording (.jsonl or .jsonl.gz file)",
                         "recordings (.jsonl or .jsonl.gz files)")


def expand_inputs(paths, endings, one: str, many: str) -> list[str]:
    """:func:`expand_recordings` for files of other ``endings`` (``one`` and ``many`` name them in
    messages): the files named, those inside the folders named or matched, and those matched."""
    def inside(folder: Path) -> list[str]:
        return sorted(str(f) for f in folder.iterdir() if f.is_file() and f.name.lower().endswith(endings))

    out = []
    for p in paths:
        pp = Path(p)
        if pp.is_dir():
            found = inside(pp)
            if not found:
                raise UsageError(f"{p}: folder holds no {many}")
            out += found
        elif is_pattern(p):
            matched = []
            for m in sorted(glob.glob(str(p), recursive=True)):
                if Path(m).is_dir():
                    matched += inside(Path(m))
                elif m.lower().endswith(endings):
                    matched.append(m)
            if not matched:
                raise UsageError(f"{p}: no {one} matches this pattern")
            out += matched
        else:
            out.append(p)
    if not out:
        raise UsageError(f"no {many} given")
    return out


def read_text(path: str) -> str:
    """A text file's contents, or one line saying why it cannot be read."""
    from vrdemo.reasoner.text_files import read_text_file
    return read_text_file(path, UsageError)


# --------------------------------------------------------------------------- reference

def allowed_values(action) -> str:
    """What an option takes, in words (the ``allowed`` column of docs/cli.md)."""
    if getattr(action, "allowed", None):
        return action.allowed
    if isinstance(getattr(action.type, "allowed", None), str):      # Integer, Number
        return action.type.allowed
    if action.choices is not None:
        return ", ".join(f"`{c}`" for c in action.choices)
    if isinstance(action, argparse.BooleanOptionalAction):
        return f"flag (`--no-{action.option_strings[0][2:]}` turns it off)"
    if action.nargs == 0:
        return "flag"
    return "text"


def _default(action) -> str:
    if action.required:
        return "required"
    d = action.default
    if d is None or d is False or d == argparse.SUPPRESS:
        return ""
    if d is True:
        return "on"
    return f"`{d}`"


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _commands(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices
    return {}


def options_of(parser):
    """``(command, action)`` for every option and argument of every command (help left out)."""
    for name, sub in _commands(parser).items():
        for a in sub._actions:
            if not isinstance(a, argparse._HelpAction):
                yield name, a


def option_name(action) -> str:
    """How docs/cli.md names an option: its flags (``-o/--output``) or an argument's metavar."""
    if action.option_strings:
        return "/".join(action.option_strings)
    return str(action.metavar or action.dest)


def reference(parser) -> str:
    """docs/cli.md: every option of every command, its allowed values and default, from the parser."""
    lines = ["# The vrdemo command line", "",
             "<!-- Generated from the parser: python3 -m vrdemo.options > docs/cli.md "
             "(tests/test_cli_options.py checks that it matches). -->", "",
             "Every command takes `-h`/`--help`. What all of them share:", "",
             "- An error is one line on stderr, `vrdemo: error: ` and what is wrong (the file, the line or "
             "field, the value and what is allowed); the exit status is 2 and nothing is written: every "
             "output file appears whole at the end, or not at all.",
             "- A number is checked when the command line is read: a value outside what the table allows "
             "is refused before any work.",
             "- `-` as an output that is text (a table, a JSON or RDF document) writes it on standard "
             "output instead of a file; then the command's usual printout is left out, and only one "
             "output may be `-`.",
             "- `--quiet` prints only errors and the command's main output; `--verbose` adds what was "
             "read and written, and timings. Progress is shown on a terminal (one line, rewritten), or "
             "with `--progress` elsewhere (a line every few seconds, no carriage returns); no colour is "
             "ever written.",
             "- Exit status: 0 done, 1 the command ran and the answer is no (`check`: the classifiers "
             "disagree; `execute`, `demo`: the robot did not build the assembly), 2 bad input, 3 some "
             "recordings of several failed and the others were done.",
             "- `reason`, `evaluate`, `train` and `taskgraph` take recordings, folders of them and glob "
             "patterns, and work on several at once: on this machine's cores (`--workers`), or on a Dask "
             "cluster (`--scheduler`, or `DASK_SCHEDULER_ADDRESS`). What they write is the same whatever "
             "the number of workers. Of several recordings, a bad one is said on its own line (`vrdemo: "
             "error: ` and the file, line and field) and the others go on; a last line says how many "
             "failed, and the exit status is 3 (2 when all failed). One recording fails as any input "
             "does: one line, exit status 2, nothing written.",
             ""]
    for name, sub in _commands(parser).items():
        lines += [f"## vrdemo {name}", "", _cell(sub.description or ""), "",
                  "| option | allowed values | default | what it does |", "| --- | --- | --- | --- |"]
        for a in sub._actions:
            if isinstance(a, argparse._HelpAction):
                continue
            params = dict(vars(a), prog=sub.prog)
            try:
                text = (a.help or "") % params
            except (KeyError, TypeError, ValueError):
                text = a.help or ""
            lines.append(f"| `{_cell(option_name(a))}` | {_cell(allowed_values(a))} | {_cell(_default(a))} "
                         f"| {_cell(text)} |")
        lines.append("")
    return "\n".join(lines)


# --------------------------------------------------------------------------- running

@contextlib.contextmanager
def fewer_collections(gen0: int = 100_000):
    """CPython's cycle collector less often while a command runs (restored after).

    Reading a recording makes millions of short-lived tuples; with the default
    threshold (700 new containers) the collector ran about 1,300 times over a
    one-hour recording and took 15 to 20 % of ``vrdemo reason``. Garbage
    without cycles is freed by reference counting as before, and cycles are
    still collected, only less often.
    """
    old = gc.get_threshold()
    gc.set_threshold(max(gen0, old[0]), *old[1:])
    try:
        yield
    finally:
        gc.set_threshold(*old)


if __name__ == "__main__":          # python3 -m vrdemo.options > docs/cli.md
    from vrdemo.cli import build_parser
    from vrdemo.options import reference as _reference      # this module as the commands import it
    sys.stdout.write(_reference(build_parser()))
