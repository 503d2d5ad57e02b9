"""The command line's contract, option by option: checked values, one-line errors, nothing written.

Every numeric option of every command is found by walking the parser, so an
option added later is checked here without editing this file; docs/cli.md is
the same parser written out, and must match it.
"""
import ast
import gzip
import io
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from vrdemo.cli import build_parser
from builders import run_cli as run
from vrdemo.options import (Integer, Number, Progress, ProgressLine, allowed_values, option_name, options_of,
                            reference)

ROOT = Path(__file__).parent.parent
EXAMPLES = ROOT / "sim" / "examples"
EX = str(EXAMPLES / "truss_p1.jsonl.gz")
SCREW = str(EXAMPLES / "screw_p1.jsonl.gz")
DOCS = ROOT / "docs" / "cli.md"
HUGE = str(10 ** 30)


def frames_of(path) -> int:
    """How many frames a shipped example has (its lines after the header)."""
    import gzip
    with gzip.open(path, "rt", encoding="utf-8") as f:
        return sum(1 for line in f if line.strip()) - 1


def assert_one_error(code, err, *words):
    assert "Traceback" not in err, err
    assert code == 2, (code, err)
    assert err.startswith("vrdemo: error: ") and err.count("\n") == 1 and err.endswith("\n"), err
    for w in words:
        assert w in err, (w, err)


def files_in(folder):
    return sorted(p.name for p in Path(folder).rglob("*"))


def lines_of(path):
    with gzip.open(path, "rt", encoding="utf-8") as f:
        return f.read().splitlines()


# --------------------------------------------------------------------------- 1. bad values

@pytest.mark.parametrize("value", ["0", "-5"])
def test_min_frames_below_one_is_refused_and_nothing_is_written(tmp_path, capsys, value):
    frames = tmp_path / "labels.csv"
    code, out, err = run(capsys, "reason", EX, "--min-frames", value, "--frames", frames)
    assert_one_error(code, err, "--min-frames", f"got {value}", "integer 1 or more")
    assert out == "" and files_in(tmp_path) == []


@pytest.mark.sim
@pytest.mark.parametrize("at", ["99", "-1"])
def test_replay_at_outside_the_recording_is_refused(tmp_path, capsys, at):
    code, out, err = run(capsys, "replay", SCREW, "--snapshot", tmp_path / "a.png", "--at", at)
    assert_one_error(code, err, f"--at {at}", "from 0 to 14.9", "screw_p1")
    assert out == "" and files_in(tmp_path) == []


@pytest.mark.sim
def test_replay_at_a_time_of_the_recording_writes_the_snapshot(tmp_path, capsys):
    png = tmp_path / "a.png"
    code, out, err = run(capsys, "replay", SCREW, "--snapshot", png, "--at", "3.5")
    assert code == 0 and out == f"{png}\n" and err == ""
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and files_in(tmp_path) == ["a.png"]


@pytest.mark.sim
@pytest.mark.parametrize("argv, words", [
    ([], ["nothing to do", "--snapshot", "--video", "--gui"]),
    (["--at", "2"], ["--at 2", "--snapshot"]),
    (["--video", "{tmp}/v.png"], ["--video", ".gif"]),
    (["--snapshot", "{tmp}/a.jpg"], ["--snapshot", ".png"]),
])
def test_replay_refuses_to_do_nothing_or_write_the_wrong_kind(tmp_path, capsys, argv, words):
    code, out, err = run(capsys, "replay", SCREW, *[a.format(tmp=tmp_path) for a in argv])
    assert_one_error(code, err, *words)
    assert out == "" and files_in(tmp_path) == []


@pytest.mark.sim
def test_replay_refuses_gif_frames_longer_than_a_gif_allows(tmp_path, capsys):
    code, out, err = run(capsys, "replay", SCREW, "--video", tmp_path / "v.gif", "--every", HUGE)
    assert_one_error(code, err, f"--every {HUGE}", "655.35 s", "give --every")
    assert re.search(r"give --every \d+ or less", err)
    assert files_in(tmp_path) == []


@pytest.mark.parametrize("version", [7, 0, "1", 1.0, True, None])
def test_execute_reads_only_the_plan_version_that_is_written(tmp_path, capsys, version):
    plan = tmp_path / "plan.json"
    doc = {"format": "vrdemo-plan", "version": version, "objects": {}, "steps": [], "snaps": []}
    if version is None:
        del doc["version"]
    plan.write_text(json.dumps(doc))
    code, out, err = run(capsys, "execute", plan, "--snapshot", tmp_path / "end.png")
    shown = "missing" if version is None else json.dumps(version)
    assert_one_error(code, err, "plan.json", f'"version": {shown}', "version 1 only",
                     "vrdemo reason REC --taskgraph plan.json")
    assert out == "" and files_in(tmp_path) == ["plan.json"]


def test_the_plan_version_read_is_the_version_written(tmp_path):
    pytest.importorskip("pybullet")
    from vrdemo.reasoner.records import Segment
    from vrdemo.reasoner.taskgraph import build_plan, write_task_graph
    from vrdemo.sim.robot.commands import PLAN_VERSION, read_plan
    G = build_plan([Segment("left", "Reach", 0, 9, 0.0, 0.9, object_acted_on="rod")])
    write_task_graph(G, tmp_path / "plan.json")
    doc = read_plan(tmp_path / "plan.json")
    assert doc["version"] == PLAN_VERSION == 1 and doc["format"] == "vrdemo-plan"


def _with_truth(tmp_path, line, label):
    """truss_p1 with the left hand's truth of one line set to ``label``."""
    L = lines_of(EX)
    d = json.loads(L[line - 1])
    d["truth"]["left"] = label
    L[line - 1] = json.dumps(d)
    rec = tmp_path / "labelled.jsonl"
    rec.write_text("\n".join(L) + "\n")
    return rec


def test_evaluate_refuses_a_truth_label_the_rules_do_not_know(tmp_path, capsys):
    rec = _with_truth(tmp_path, 10, "Juggling")
    code, out, err = run(capsys, "evaluate", rec, "--png", tmp_path / "eval")
    assert_one_error(code, err, "labelled.jsonl", "line 10", '"Juggling"', "Reach", "Take", "Grasp", "--rules")
    assert out == "" and files_in(tmp_path) == ["labelled.jsonl"]


def test_evaluate_counts_an_alias_the_rules_know(tmp_path, capsys):
    rec = _with_truth(tmp_path, 10, "Grasp")             # an alias of Take
    code, out, err = run(capsys, "evaluate", rec, "--json")
    assert code == 0 and "Traceback" not in err
    assert json.loads(out)["confusion"]


# --------------------------------------------------------------------------- 2. every number, checked

def numeric_options(parser=None):
    """(command, action) of every option that takes a number, found in the parser."""
    return [(cmd, a) for cmd, a in options_of(parser or build_parser())
            if isinstance(a.type, (Integer, Number)) or a.type in (int, float)]


#: After the command: arguments that make it refuse right after parsing (no work done), and a word of
#: that refusal. ``{tmp}`` is a folder of the test's, ``{file}`` a file in it, ``{nodir}`` a folder that
#: does not exist.
STOP_EARLY = {
    "demo": (["--out", "{file}"], "must be a folder"),
    "reason": ([EX, "--frames", "{nodir}/x.csv"], "does not exist"),
    "evaluate": ([EX, "--png", "{nodir}/p"], "does not exist"),
    "train": ([EX, "-o", "{nodir}/m.json"], "does not exist"),
    "taskgraph": ([EX, "-o", "{nodir}/t.json"], "does not exist"),
    "query": (["{nodir}/g.ttl", "SELECT * {}"], "no such file"),
    "store": ([EX, "--store", "{file}"], "is a file"),
    "check": (["--model", "{nodir}/m.json"], "no such model file"),
    "record": (["-o", "{nodir}/r.jsonl"], "does not exist"),
    "replay": (["{nodir}/r.jsonl", "--snapshot", "{nodir}/a.png"], "does not exist"),
    "execute": (["{nodir}/p.json", "--snapshot", "{nodir}/a.png"], "existing folder"),
    "export": ([EX, "--rerun", "{nodir}/x.rrd"], "does not exist"),
    "online": ([EX, "--out", "{file}"], "is a file"),
    "learn": (["{nodir}/r.jsonl"], "no such file"),
}
VALUES = ["0", "-1", HUGE, "word", "nan", "1e400"]


def _outside(kind, value) -> bool:
    """Whether an integer option's bounds exclude ``value`` (a number)."""
    if not isinstance(kind, Integer):
        return False
    v = int(value) if re.fullmatch(r"-?\d+", value) else None
    return v is not None and ((kind.lo is not None and v < kind.lo) or (kind.hi is not None and v > kind.hi))


def test_every_number_is_checked_by_the_parser_never_a_bare_int():
    bare = [f"{cmd} {option_name(a)}" for cmd, a in options_of(build_parser()) if a.type in (int, float)]
    assert bare == []
    found = {cmd for cmd, _ in numeric_options()}
    assert found <= set(STOP_EARLY), f"add a STOP_EARLY entry for {sorted(found - set(STOP_EARLY))}"
    assert {("record", "--seed"), ("replay", "--at"), ("replay", "--every"), ("check", "--tolerate"),
            ("reason", "--min-frames"), ("query", "--min-frames"), ("execute", "--seed"),
            ("demo", "--robot-seed")} <= {(c, option_name(a)) for c, a in numeric_options()}


def _fill(arg: str, **names) -> str:
    for k, v in names.items():
        arg = arg.replace("{" + k + "}", str(v))
    return arg


def test_every_numeric_option_of_every_command_refuses_or_takes_a_value_in_one_line(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    fill = {"tmp": tmp_path, "file": tmp_path / "file", "nodir": tmp_path / "nodir"}
    seen = 0
    for cmd, action in numeric_options():
        flag = action.option_strings[-1]
        rest, stop_words = STOP_EARLY[cmd]
        for value in VALUES:
            argv = [cmd, *[_fill(a, **fill) for a in rest], flag, value]
            code, out, err = run(capsys, *argv)
            where = " ".join(argv)
            assert "Traceback" not in err, where
            assert code in (0, 2), (where, code, err)
            assert code == 0 or (err.startswith("vrdemo: error: ") and err.count("\n") == 1), (where, err)
            refused = f"vrdemo: error: {flag}: must be " in err
            if refused:                                 # the value and what is allowed
                assert f"got {value[:30]}" in err and allowed_values(action).split(",")[0] in err, (where, err)
            else:                                       # taken: the command stopped where asked, no work done
                assert stop_words in err, (where, err)
            if value in ("word", "nan", "1e400") or _outside(action.type, value):
                assert refused, (where, err)
            seen += 1
        assert files_in(tmp_path) == ["file"], cmd
    assert seen == len(numeric_options()) * len(VALUES) >= 14 * len(VALUES)


def test_a_negative_seed_is_refused_before_the_simulator_starts(tmp_path, capsys):
    code, out, err = run(capsys, "record", "--seed", "-1", "-o", tmp_path / "r.jsonl")
    assert_one_error(code, err)
    assert err == "vrdemo: error: --seed: must be an integer 0..4294967295, got -1\n"
    assert files_in(tmp_path) == []


def _docs_rows():
    """(command, option, allowed, default) of every row of docs/cli.md."""
    rows, command = [], None
    for line in DOCS.read_text(encoding="utf-8").splitlines():
        m = re.match(r"## vrdemo (\S+)$", line)
        if m:
            command = m.group(1)
        elif line.startswith("| `") and command:
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            rows.append((command, cells[0].strip("`"), cells[1], cells[2]))
    return rows


def test_docs_name_every_numeric_option_and_the_test_covers_every_numeric_row():
    rows = _docs_rows()
    numeric_rows = {(c, o) for c, o, allowed, _ in rows if allowed.startswith(("integer", "number"))}
    walked = {(c, option_name(a)) for c, a in numeric_options()}
    assert numeric_rows == walked
    assert len(rows) == sum(1 for _ in options_of(build_parser()))


# --------------------------------------------------------------------------- 3. messages in the user's words

def _bad_inputs(tmp):
    (tmp / "empty.json").write_text("")
    (tmp / "notjson.json").write_text("{oops")
    (tmp / "v7.json").write_text('{"format": "vrdemo-plan", "version": 7}')
    (tmp / "list.json").write_text("[1, 2]")
    (tmp / "folder.json").mkdir()
    (tmp / "empty.jsonl").write_text("")
    (tmp / "notjson.jsonl").write_text("hello\n")
    (tmp / "folder.jsonl").mkdir()
    (tmp / "bad.ttl").write_text("garbage <<\n")
    (tmp / "folder.ttl").mkdir()
    (tmp / "file").write_text("x")
    (tmp / "table.csv").write_text("Moving,ObjectInHand,ObjectActedOn,HandState,activity\n"
                                   "Move,Null,Something,Open,Reach\n")


#: Commands on bad inputs; ``{t}`` is the folder of bad inputs, ``{ex}`` an example recording.
BAD_RUNS = [
    "execute {t}/empty.json", "execute {t}/notjson.json", "execute {t}/v7.json", "execute {t}/list.json",
    "execute {t}/folder.json", "execute {t}/missing.json", "execute {t}/empty.jsonl", "execute {t}/folder.jsonl",
    "execute {ex} --scene nope", "execute {ex} --snapshot {t}/end.gif",
    "reason {t}/empty.jsonl", "reason {t}/folder.jsonl", "reason {t}/missing.jsonl", "reason",
    "reason {ex} --model {t}/v7.json", "reason {ex} --rules {t}/nothere",
    "reason {ex} --frames {t}/x.txt", "reason {ex} --png -", "reason {ex} --frames - --segments -",
    "reason --example nope", "reason {ex} --frames {t}/folder.json",
    "evaluate {t}/folder.ttl", "train {t}/table.csv --class nope -o {t}/m.json", "train {ex} -o {t}/x.txt",
    "tree {t}/v7.json", "tree {t}/missing.json", "tree {t}/a.json {t}/b.json", "tree --dot - --swrl",
    "query {t}/missing.ttl tasks", "query {t}/missing.ttl steps_depending_on",
    "query {t}/missing.ttl steps_depending_on --bind step", "query {t}/bad.ttl connectors_joined",
    "query {t}/missing.ttl connectors_joined", "query {t}/folder.ttl connectors_joined",
    "query {t}/missing.ttl", "query {t}/missing.ttl --query-file {t}/folder.ttl",
    "record --scene nope -o {t}/r.jsonl", "record --scene {t}/folder.yaml -o {t}/r.jsonl",
    "record -o {t}/r.txt", "record --person 9 -o {t}/r.jsonl",
    "replay {t}/empty.jsonl --snapshot {t}/a.png", "replay {t}/folder.jsonl --snapshot {t}/a.png",
    "replay {t}/missing.jsonl --snapshot {t}/a.png", "replay {ex}", "replay {ex} --video {t}/v.gif --every " + HUGE,
    "evaluate {ex} --png -",
    "demo --out {t}/file", "demo --out {t}/d --scene nope",
    "nosuchcommand", "train {ex}", "reason {ex} --quiet --verbose", "reason {ex} --nosuchoption",
    "reason {t}/notjson.jsonl", "tree {t}/empty.json", "tree {t}/broken.json", "reason {ex} --model {t}/folder.json",
    "reason {t}/truncated.jsonl",
    "export {ex}", "export {ex} --rerun {t}/x.mcap", "import {t}/missing.bag -o {t}/r.jsonl --map {t}/missing.yaml",
    "import {t}/file -o {t}/r.txt --map {t}/missing.yaml", "import {t}/file -o {t}/r.jsonl --map {t}/table.csv",
    "store {t}/bad.ttl --store {t}/s", "store {t}/missing.ttl --store {t}/s", "store {t}/folder.ttl --store {t}/s",
    "store {t}/v7.json --store {t}/s", "store {t}/table.csv --store {t}/s", "store {t}/empty.jsonl --store {t}/s",
    "store {ex} --store {t}/file", "store {ex} --store {t}/nodir/s", "store {ex}",
    "store {ex} --store {t}/s --endpoint http://127.0.0.1:9", "store {ex} --endpoint http://me:pw@127.0.0.1:9",
    "store {ex} --endpoint ftp://127.0.0.1:9", "store {ex} --store {t}/s --query-path q",
    "query --store {t}/s connectors_joined", "query --store {t}/file connectors_joined",
    "query --store {t}/s {t}/bad.ttl connectors_joined", "query {t}/missing.ttl tasks --graph x",
    "query --endpoint ftp://127.0.0.1:9 connectors_joined", "query",
    "online", "online {ex} --listen 127.0.0.1:0", "online {t}/missing.jsonl", "online {t}/notjson.jsonl --speed 0",
    "online {t}/empty.jsonl --speed 0", "online {ex} --out {t}/file", "online {ex} --out {t}/nodir/x",
    "online --send {t}/missing.jsonl 127.0.0.1:9", "online --send {ex} 127.0.0.1:9",
    "online --send {ex} nohost", "online --listen 8.8.8.8:0", "online --listen nohost",
    "online {ex} --view 0.0.0.0:0", "online {ex} --view 70000",
    "learn {t}/missing.jsonl", "learn {t}/notjson.jsonl", "learn {t}/empty.jsonl", "learn",
]

#: Messages written by files outside the command line that still speak the code's words (each is a
#: strict expected failure: when the message is mended, the case passes and its mark must go).
PENDING: dict = {}

SNAKE = re.compile(r"\b[a-z][a-z0-9]*(?:_[a-z0-9]+)+\b")
REPR = re.compile(r"\{'|\['|<class|\b[A-Z]\w*(?:Error|Exception)\b|Errno|Traceback|\(char \d+\)")


def _user_words():
    """Names a user types that have underscores: shipped queries, scenes and examples."""
    from vrdemo.reasoner.knowledge.sparql import shipped_queries
    from vrdemo.sim.commands import shipped_scenes
    from vrdemo.sim.examples import list_examples
    return set(shipped_queries()) | set(shipped_scenes()) | set(list_examples())


def _code_words(err: str) -> list:
    """What in a message is the code's, not the user's: identifiers, reprs, exception names, lines."""
    text = re.sub(r"\S*/\S*", " ", err)            # paths (file names are the user's)
    for w in _user_words():
        text = text.replace(w, " ")
    found = SNAKE.findall(text) + REPR.findall(err)
    if err.count("\n") != 1:
        found.append("more than one line")
    return found


def _run_bad(tmp_path, capsys, case):
    _bad_inputs(tmp_path)
    (tmp_path / "broken.json").write_text('{"format": "vrdemo-activity-model", "version": 1, "algorithm": "c45"}')
    (tmp_path / "truncated.jsonl").write_text("\n".join(lines_of(EX)[:30]) + '\n{"t": 99, "ha')
    argv = _fill(case, t=tmp_path, ex=EX).split()
    before = files_in(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2 and err.startswith("vrdemo: error: "), (case, code, err)
    assert files_in(tmp_path) == before, case                   # nothing written
    return err


SIMULATOR = ("record", "replay", "execute", "demo")


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.sim) if c.startswith(SIMULATOR) else c
                                  for c in BAD_RUNS])
def test_error_messages_are_one_line_in_the_users_words(tmp_path, capsys, case):
    err = _run_bad(tmp_path, capsys, case)
    assert _code_words(err) == [], err


@pytest.mark.parametrize("case", sorted(PENDING))
def test_messages_of_other_modules_still_in_the_codes_words(tmp_path, capsys, case):
    err = _run_bad(tmp_path, capsys, case)
    if _code_words(err):
        pytest.xfail(PENDING[case])
    pytest.fail(f"mended: move {case!r} from PENDING to BAD_RUNS")


def test_plan_messages_name_the_file_and_what_to_do(tmp_path, capsys):
    _bad_inputs(tmp_path)
    code, _, err = run(capsys, "execute", tmp_path / "empty.json")
    assert_one_error(code, err, "empty.json: empty file, not a plan; a plan is the JSON that vrdemo reason REC "
                                "--taskgraph plan.json writes")
    code, _, err = run(capsys, "execute", tmp_path / "notjson.json")
    assert_one_error(code, err, "notjson.json: line 1, column 2: not JSON")


#: Option names as Python spells them: a message should say the command line's (``--allow-truncated``).
def _python_option_names():
    return {a.dest for _, a in options_of(build_parser()) if a.option_strings and "_" in a.dest} | {"bindings"}


#: Messages outside this change's files that still name a Python option (file -> names).
PENDING_SOURCE: dict = {}


def _message_strings(node):
    for n in ast.walk(node):
        if isinstance(n, ast.Constant) and isinstance(n.value, str):
            yield n.value


def test_no_raised_or_printed_message_names_a_python_option():
    names = _python_option_names()
    assert {"allow_truncated", "skip_bad_frames", "min_frames"} <= names
    found = {}
    for folder in ("reasoner", "sim", "vrdemo"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            for node in ast.walk(tree):
                said = isinstance(node, ast.Raise) or (
                    isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", ""))
                    in ("print", "say", "detail", "_fail", "warn"))
                if said:
                    for text in _message_strings(node):
                        for name in names:
                            if re.search(rf"\b{name}\b", text):
                                found.setdefault(str(path.relative_to(ROOT)), set()).add(name)
    assert found == PENDING_SOURCE


# --------------------------------------------------------------------------- 4. failures that are not hidden

def _python(code, tmp_path):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=tmp_path)


def test_without_pybullet_the_simulator_commands_are_listed_and_say_what_is_missing(tmp_path):
    code = ("import sys\n"
            "for m in ('pybullet', 'pybullet_data', 'pybullet_utils'): sys.modules[m] = None\n"
            "from vrdemo.cli import main\n"
            "sys.exit(main(sys.argv[1:]))\n")
    helped = subprocess.run([sys.executable, "-c", code, "--help"], capture_output=True, text=True,
                            timeout=120, cwd=tmp_path)
    assert helped.returncode == 0
    for command in ("record", "replay", "execute", "demo", "reason"):
        assert f"    {command} " in helped.stdout, command
    for argv in (["record", "-o", "r.jsonl"], ["replay", SCREW, "--snapshot", "a.png"],
                 ["execute", EX], ["demo", "--out", "d"]):
        r = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True,
                           timeout=120, cwd=tmp_path)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, (argv, r.stderr)
        assert r.stderr.startswith(f"vrdemo: error: vrdemo {argv[0]} needs PyBullet"), r.stderr
        assert "python3 -m pip install pybullet" in r.stderr
    assert files_in(tmp_path) == []


def test_a_broken_install_is_not_hidden_by_a_shorter_help(tmp_path):
    r = _python("import sys; sys.modules['vrdemo.sim.commands'] = None\n"
                "from vrdemo.cli import main; sys.exit(main(['--help']))", tmp_path)
    assert r.returncode != 0 and "vrdemo.sim.commands" in r.stderr and "record" not in r.stdout


HOVER = """activities:
  - name: Hover
    scope: hand
    when: {Moving: NotMove, ObjectInHand: Something, ObjectActedOn: Something, HandState: Close}
plans:
  - {activity: Hover, do: [find, approach]}
"""


@pytest.fixture
def hover_dir(tmp_path):
    """A rules folder with an activity the packaged model does not know."""
    d = tmp_path / "user"
    d.mkdir()
    (d / "hover.yaml").write_text(HOVER, encoding="utf-8")
    from vrdemo.reasoner.rules import load_rules
    assert "Hover" in load_rules([d]).activity_names("hand")
    return d


@pytest.mark.java
@pytest.mark.skipif(subprocess.run(["sh", "-c", "command -v java"], capture_output=True).returncode != 0,
                    reason="needs Java")
def test_check_with_a_new_activity_says_to_train_with_those_rules_first(hover_dir, capsys):
    code, out, err = run(capsys, "check", "--rules", hover_dir)
    assert code == 1 and "FAILED" in out
    (note,) = [ln for ln in err.splitlines() if ln.startswith("note:")]
    assert "the packaged model does not label Hover" in note
    assert f"vrdemo train RECORDINGS --rules {hover_dir} -o MODEL.json" in note
    assert f"vrdemo check --rules {hover_dir} --model MODEL.json" in note


# --------------------------------------------------------------------------- 5. conventions

def test_frames_on_standard_output_are_the_file_and_only_the_file(tmp_path, capsys):
    code, table, _ = run(capsys, "reason", EX, "--frames", tmp_path / "f.csv")
    assert code == 0 and "Reach" in table
    code, out, err = run(capsys, "reason", EX, "--frames", "-")
    assert code == 0 and out == (tmp_path / "f.csv").read_text() and out.startswith("t,left,right,both,")
    assert "frames labelled" in err and files_in(tmp_path) == ["f.csv"]


@pytest.mark.parametrize("option, check", [
    ("--segments", lambda out: json.loads(out)["segments"]),
    ("--facts", lambda out: all(ln.endswith(" .") for ln in out.splitlines() if ln)),
    ("--taskgraph", lambda out: json.loads(out)["format"] == "vrdemo-plan"),
])
def test_text_outputs_go_to_standard_output_with_a_dash(tmp_path, capsys, monkeypatch, option, check):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "reason", EX, option, "-")
    assert code == 0 and check(out) and "-------" not in out      # no timeline table among the document
    assert files_in(tmp_path) == []


def test_other_commands_write_their_document_on_standard_output(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "taskgraph", EX, "-o", "-")
    assert code == 0 and json.loads(out)["format"] == "vrdemo-plan" and "steps" in err
    code, out, _ = run(capsys, "tree", "--dot", "-")
    assert code == 0 and out.startswith("digraph")
    code, out, _ = run(capsys, "train", EX, "-o", "-")
    assert code == 0 and json.loads(out)["format"] == "vrdemo-activity-model"
    assert files_in(tmp_path) == []


def test_progress_rewrites_a_line_only_on_a_terminal_and_never_colours(monkeypatch):
    class Tty(io.StringIO):
        def isatty(self):
            return True
    monkeypatch.setenv("NO_COLOR", "1")
    log, tty = io.StringIO(), Tty()
    for stream in (log, tty):
        p = Progress("rec", True, stream=stream, every=0.0)
        p(10)
        p(20)
        p.done()
    assert "\r" not in log.getvalue() and log.getvalue().count("\n") == 2
    assert tty.getvalue().count("\r") == 2 and tty.getvalue().endswith("\n")
    assert "\x1b" not in log.getvalue() + tty.getvalue()
    line = ProgressLine(io.StringIO())                 # elsewhere than a terminal: a line every 5 s at most
    assert line.every == 5.0 and not line.tty


def test_forced_progress_in_a_log_is_lines_without_carriage_returns(capsys):
    code, _, err = run(capsys, "reason", EX, "--progress")
    assert code == 0 and "\r" not in err and "\x1b" not in err
    assert any(re.fullmatch(r"truss_p1\.jsonl\.gz: [\d,]+ frames \([\d,]+/s\)", ln) for ln in err.splitlines())


def test_every_command_has_quiet_and_verbose():
    from vrdemo.options import _commands
    for name, sub in _commands(build_parser()).items():
        flags = {f for a in sub._actions for f in a.option_strings}
        assert {"-q", "--quiet", "-v", "--verbose"} <= flags, name


def test_quiet_prints_only_the_output_and_verbose_adds_detail(capsys):
    n = frames_of(EX)
    code, plain, err = run(capsys, "reason", EX)
    assert code == 0 and err == f"{EX}: {n:,} frames labelled\n"
    code, out, err = run(capsys, "reason", EX, "--quiet")
    assert code == 0 and out == plain and err == ""
    code, out, err = run(capsys, "reason", EX, "--verbose")
    assert code == 0 and out == plain
    assert f"{n:,} frames labelled" in err and re.search(r"reasoned in [\d.]+ s", err)
    code, out, err = run(capsys, "evaluate", EX, "-q")
    assert code == 0 and "F1@50" in out and err == ""
    code, _, err = run(capsys, "reason", EX, "-q", "-v")
    assert_one_error(code, err, "--verbose", "--quiet")


@pytest.mark.sim
def test_quiet_replay_shows_no_progress_and_verbose_a_timing(tmp_path, capsys):
    code, out, err = run(capsys, "replay", SCREW, "--snapshot", tmp_path / "a.png", "--progress", "--quiet")
    assert code == 0 and out == f"{tmp_path / 'a.png'}\n" and err == ""
    code, out, err = run(capsys, "replay", SCREW, "--snapshot", tmp_path / "b.png", "-v")
    assert code == 0 and re.fullmatch(rf"rendered {frames_of(SCREW):,} frames in [\d.]+ s\n", err)


def test_record_refuses_an_output_it_cannot_write_before_simulating(tmp_path, capsys):
    code, _, err = run(capsys, "record", "-o", tmp_path / "nodir" / "r.jsonl")
    assert_one_error(code, err, "nodir", "does not exist")
    code, _, err = run(capsys, "record", "-o", tmp_path / "r.json")
    assert_one_error(code, err, "r.json", ".jsonl or .jsonl.gz")
    assert files_in(tmp_path) == []


def test_person_count_and_style_names_are_the_simulators():
    from vrdemo.sim.commands import PERSON_COUNT, STYLE_NAMES
    from vrdemo.sim.humans import PERSONS
    from vrdemo.sim.humans.styles import STYLES
    assert PERSON_COUNT == len(PERSONS)
    assert list(STYLE_NAMES) == list(STYLES)


# --------------------------------------------------------------------------- 6. docs/cli.md

def test_docs_cli_md_is_the_parser_written_out():
    assert DOCS.read_text(encoding="utf-8") == reference(build_parser()), \
        "docs/cli.md is out of date: python3 -m vrdemo.options > docs/cli.md"


def test_docs_give_every_option_its_allowed_values_and_default():
    rows = {(c, o): (allowed, default) for c, o, allowed, default in _docs_rows()}
    assert rows[("reason", "--min-frames")] == ("integer 1 or more", "`1`")
    assert rows[("record", "--seed")] == ("integer 0..4294967295", "`0`")
    assert rows[("train", "-o/--output")][1] == "required"
    assert rows[("train", "--algorithm")][0] == "`c45`, `cart`"
    assert all(allowed and allowed != "text" for allowed, _ in rows.values()), \
        [k for k, (a, _) in rows.items() if a == "text"]
