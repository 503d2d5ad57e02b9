"""Many recordings at once (vrdemo.batch): the same outputs as one after another, whatever the workers.

The recordings are the shipped examples. The Dask runs use one local
cluster of two worker processes for the module (``--scheduler``), and one
run starts its own (``--workers 2``), as the command does by default. The
last test kills one of the module cluster's workers in the middle of a batch.
"""
import gzip
import json
import logging
import os
import random
import shutil
import signal
import threading
import time
from pathlib import Path

import pytest

from vrdemo.cli import main
from builders import run_cli as run
from vrdemo.options import UsageError, expand_recordings

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).parent.parent
EXAMPLES = ROOT / "sim" / "examples"
SMALL = ["truss_p1", "screw_p1", "truss_p2"]          # three short recordings, one of another scene


def files(folder) -> dict:
    """name -> bytes of every file in ``folder`` (hidden ones too)."""
    return {p.name: p.read_bytes() for p in sorted(Path(folder).iterdir())}


@pytest.fixture(scope="module")
def cluster():
    """A local Dask cluster of two worker processes, one thread each; its scheduler's address."""
    from vrdemo.batch import QUIET_SCHEDULER
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, silence_logs=logging.CRITICAL,
                                  **QUIET_SCHEDULER) as c:
        yield c.scheduler_address


@pytest.fixture(scope="module")
def recs(tmp_path_factory):
    """A folder of the three small recordings."""
    d = tmp_path_factory.mktemp("recs")
    for name in SMALL:
        shutil.copy(EXAMPLES / f"{name}.jsonl.gz", d / f"{name}.jsonl.gz")
    return d


def _bad_copy(folder: Path) -> Path:
    """truss_p1 with line 41's left hand position a string."""
    with gzip.open(EXAMPLES / "truss_p1.jsonl.gz", "rt", encoding="utf-8") as f:
        lines = f.read().splitlines()
    d = json.loads(lines[40])
    d["hands"]["left"]["pos"] = "x"
    lines[40] = json.dumps(d)
    bad = folder / "bad.jsonl"
    bad.write_text("\n".join(lines) + "\n")
    return bad


# --------------------------------------------------------------------------- what is read

def test_folders_and_patterns_expand_in_order(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "sub").mkdir()
    for name in ("z.jsonl", "b.jsonl.gz", "notes.txt", "sub/c.jsonl"):
        (tmp_path / "a" / name).write_text("")
    one = str(tmp_path / "one.jsonl")
    got = expand_recordings([one, str(tmp_path / "a")])
    assert got == [one, str(tmp_path / "a" / "b.jsonl.gz"), str(tmp_path / "a" / "z.jsonl")]
    assert expand_recordings([str(tmp_path / "a" / "*.jsonl")]) == [str(tmp_path / "a" / "z.jsonl")]
    assert expand_recordings([str(tmp_path / "a" / "**" / "*.jsonl")]) == [
        str(tmp_path / "a" / "sub" / "c.jsonl"), str(tmp_path / "a" / "z.jsonl")]
    assert expand_recordings([str(tmp_path / "a" / "s*")]) == [str(tmp_path / "a" / "sub" / "c.jsonl")]
    with pytest.raises(UsageError, match="no recording .* matches"):
        expand_recordings([str(tmp_path / "a" / "*.csv")])


def test_a_pattern_on_the_command_line_is_expanded(tmp_path, capsys, recs):
    code, out, err = run(capsys, "reason", str(recs / "truss_p*.jsonl.gz"), "--workers", "1")
    assert code == 0, err
    assert [line.split(":")[0] for line in out.splitlines()] == [str(recs / "truss_p1.jsonl.gz"),
                                                                 str(recs / "truss_p2.jsonl.gz")]


# --------------------------------------------------------------------------- the same, whatever the workers

def test_results_come_in_input_order_whatever_order_workers_finish(cluster):
    from vrdemo.batch import run
    paths = [f"r{i}" for i in range(8)]
    seen = []
    outcomes = run(SlowFirst(len(paths)), paths, scheduler=cluster, each=lambda o: seen.append(o.path))
    assert [o.path for o in outcomes] == paths == seen
    assert [o.value for o in outcomes] == [f"done r{i}" for i in range(8)]


class SlowFirst:
    """A job whose first recordings take longest (so they finish last)."""

    def __init__(self, n):
        self.n = n

    def __call__(self, path):
        time.sleep(0.05 * (self.n - int(path[1:])))
        return f"done {path}", 1, ()

    def warm(self):
        pass


@pytest.fixture(scope="module")
def serial_outputs(recs, tmp_path_factory):
    """reason --out with one worker (this process): the reference."""
    out = tmp_path_factory.mktemp("serial")
    assert main(["reason", str(recs), "--out", str(out), "--frames", "--segments", "--facts", "--taskgraph",
                 "--workers", "1", "-q"]) == 0
    return files(out)


def test_reason_on_a_cluster_writes_what_one_worker_writes(tmp_path, capsys, recs, cluster, serial_outputs):
    code, out, err = run(capsys, "reason", recs, "--out", tmp_path, "--frames", "--segments", "--facts",
                         "--taskgraph", "--scheduler", cluster, "--progress")
    assert code == 0, err
    assert files(tmp_path) == serial_outputs
    assert sorted(serial_outputs) == sorted(f"{n}.{o}" for n in SMALL for o in
                                            ("frames.csv", "segments.json", "facts.nt", "taskgraph.json"))
    assert [line.split(":")[0] for line in out.splitlines()] == [str(recs / f"{n}.jsonl.gz") for n in sorted(SMALL)]
    assert "reason: 3/3 recordings" in err and "frames/s" in err


def test_reason_on_workers_of_its_own_writes_what_one_worker_writes(tmp_path, capsys, recs, serial_outputs):
    two = [recs / "screw_p1.jsonl.gz", recs / "truss_p1.jsonl.gz"]
    code, out, err = run(capsys, "reason", *two, "--out", tmp_path, "--frames", "--segments", "--workers", "2")
    assert code == 0, err
    assert files(tmp_path) == {k: v for k, v in serial_outputs.items()
                               if k.startswith(("screw_p1", "truss_p1")) and k.endswith(("csv", "segments.json"))}


def test_each_output_is_what_one_recording_alone_writes(tmp_path, capsys, recs, serial_outputs):
    rec = str(recs / "truss_p1.jsonl.gz")
    code, _, err = run(capsys, "reason", rec, "--frames", tmp_path / "f.csv", "--segments", tmp_path / "s.json",
                       "--facts", tmp_path / "x.nt", "--taskgraph", tmp_path / "t.json")
    assert code == 0, err
    alone = files(tmp_path)
    assert alone["f.csv"] == serial_outputs["truss_p1.frames.csv"]
    assert alone["s.json"] == serial_outputs["truss_p1.segments.json"]
    assert alone["x.nt"] == serial_outputs["truss_p1.facts.nt"]
    assert alone["t.json"] == serial_outputs["truss_p1.taskgraph.json"]


def test_evaluate_in_parallel_scores_as_one_after_another(capsys, recs, cluster):
    from vrdemo.reasoner.evaluate import evaluate_recordings
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.reasoner.tree import extend_model, load_model
    paths = [str(recs / f"{n}.jsonl.gz") for n in ("truss_p2", "truss_p1", "screw_p1")]   # the order given
    code, one, err = run(capsys, "evaluate", *paths, "--json", "--workers", "1")
    assert code == 0, err
    code, many, err = run(capsys, "evaluate", *paths, "--json", "--scheduler", cluster)
    assert code == 0, err
    assert many == one
    model, _ = extend_model(load_model(None, load_rules()))
    serial = evaluate_recordings(paths, lambda p: reason(p, model), model.rules)
    assert json.loads(many) == json.loads(json.dumps(serial.report.to_dict()))


def test_train_in_parallel_learns_the_serial_model(tmp_path, capsys, recs, cluster):
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.reasoner.tree import save_model, train_from_recordings
    paths = [str(recs / f"{n}.jsonl.gz") for n in SMALL]
    serial = tmp_path / "serial.json"
    save_model(train_from_recordings(paths, load_rules(), info={"recordings": paths}).model, serial)
    code, _, err = run(capsys, "train", *paths, "-o", tmp_path / "many.json", "--scheduler", cluster)
    assert code == 0, err
    assert (tmp_path / "many.json").read_bytes() == serial.read_bytes()
    shuffled = paths[:]
    random.Random(3).shuffle(shuffled)
    assert shuffled != paths
    code, _, err = run(capsys, "train", *shuffled, "-o", tmp_path / "shuffled.json", "--workers", "1")
    assert code == 0, err

    def learnt(p):                      # the model but the list of recordings it names, as given
        d = json.loads(Path(p).read_text())
        d["info"].pop("recordings")
        return d
    assert learnt(tmp_path / "shuffled.json") == learnt(serial)


def test_taskgraph_in_parallel_merges_as_one_after_another(tmp_path, capsys, recs, cluster):
    paths = [str(recs / f"{n}.jsonl.gz") for n in ("truss_p1", "truss_p2")]
    for name, how in (("one.json", ["--workers", "1"]), ("many.json", ["--scheduler", cluster])):
        code, _, err = run(capsys, "taskgraph", *paths, "-o", tmp_path / name, *how)
        assert code == 0, err
    assert (tmp_path / "one.json").read_bytes() == (tmp_path / "many.json").read_bytes()


def test_the_scheduler_is_taken_from_the_environment(tmp_path, capsys, recs, cluster, monkeypatch):
    def runs(dask_scheduler):
        prefix = dask_scheduler.task_prefixes.get("run_group")
        return 0 if prefix is None else sum(prefix.state_counts.values())
    client = distributed.Client(cluster)
    try:
        before = client.run_on_scheduler(runs)
        monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", cluster)
        code, _, err = run(capsys, "taskgraph", recs, "-o", tmp_path / "plan.json")
        assert code == 0, err
        assert client.run_on_scheduler(runs) > before                  # the recordings were its tasks
    finally:
        client.close()


# --------------------------------------------------------------------------- bad recordings

def test_a_bad_recording_is_said_and_the_others_are_written(tmp_path, capsys, recs, cluster):
    folder = tmp_path / "in"
    shutil.copytree(recs, folder)
    good = tmp_path / "good"
    assert run(capsys, "reason", *sorted(folder.iterdir()), "--out", good, "--frames", "--segments", "--facts",
               "--taskgraph", "--workers", "1")[0] == 0
    bad = _bad_copy(folder)
    out = tmp_path / "out"
    code, stdout, err = run(capsys, "reason", folder, "--out", out, "--frames", "--segments", "--facts",
                            "--taskgraph", "--scheduler", cluster)
    assert code == 3
    said = [line for line in err.splitlines() if line.startswith("vrdemo: error: ")]
    assert said == [f"vrdemo: error: {bad}: line 41: hands.left.pos: expected an array of 3 numbers, "
                    f"got a string"]
    assert err.splitlines()[-1] == f"vrdemo: 1 of 4 recordings failed (each said above); the other 3 were " \
                                   f"reasoned into {out}"
    assert files(out) == files(good)                      # the good ones whole, nothing of the bad one
    assert len(stdout.splitlines()) == 3


def test_evaluate_scores_the_good_recordings_when_one_is_bad(tmp_path, capsys, recs, cluster):
    folder = tmp_path / "in"
    shutil.copytree(recs, folder)
    code, good, err = run(capsys, "evaluate", folder, "--json", "--scheduler", cluster)
    assert code == 0, err
    (folder / "zz_no_truth.jsonl").write_text(_no_truth(EXAMPLES / "screw_p1.jsonl.gz"))
    code, out, err = run(capsys, "evaluate", folder, "--json", "--scheduler", cluster)
    assert code == 3
    assert f"vrdemo: error: {folder / 'zz_no_truth.jsonl'}: has no `truth` labels to evaluate against" in err
    assert out == good


def _no_truth(path) -> str:
    with gzip.open(path, "rt", encoding="utf-8") as f:
        lines = f.read().splitlines()
    rows = [lines[0]]
    for line in lines[1:]:
        d = json.loads(line)
        d.pop("truth", None)
        rows.append(json.dumps(d))
    return "\n".join(rows) + "\n"


def test_all_bad_is_exit_status_2(tmp_path, capsys):
    _bad_copy(tmp_path)
    (tmp_path / "empty.jsonl").write_text("")
    code, out, err = run(capsys, "taskgraph", tmp_path, "-o", tmp_path / "plan.json", "--workers", "1")
    assert code == 2 and out == ""
    assert err.count("vrdemo: error: ") == 3 and "all 2 recordings failed" in err
    assert not (tmp_path / "plan.json").exists()


def test_the_batch_form_asks_for_a_folder_and_names_that_do_not_clash(tmp_path, capsys, recs):
    code, _, err = run(capsys, "reason", recs, "--frames", tmp_path / "x.csv")
    assert code == 2 and "give --out DIR and --frames alone" in err
    code, _, err = run(capsys, "reason", recs, "--out", tmp_path / "o", "--facts", ".csv")
    assert code == 2 and "--facts .csv: with --out, give --facts alone, or the ending" in err
    code, _, err = run(capsys, "reason", recs, "--out", tmp_path / "o")
    assert code == 2 and "say what to write there" in err
    (tmp_path / "b").mkdir()
    shutil.copy(recs / "truss_p1.jsonl.gz", tmp_path / "b" / "truss_p1.jsonl")
    code, _, err = run(capsys, "reason", recs, tmp_path / "b", "--out", tmp_path / "o", "--segments")
    assert code == 2 and "two recordings of the same name" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b"]


def test_a_scheduler_that_does_not_answer_is_one_line(capsys, recs, monkeypatch):
    import vrdemo.batch
    monkeypatch.setattr(vrdemo.batch, "CONNECT_TIMEOUT", "1s")
    code, _, err = run(capsys, "reason", recs, "--scheduler", "tcp://127.0.0.1:9")
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("vrdemo: error: tcp://127.0.0.1:9: no Dask scheduler answers there")
    code, _, err = run(capsys, "reason", recs, "--scheduler", "http://x")
    assert code == 2 and "--scheduler: must be a Dask scheduler's address, tcp://HOST:PORT, got http://x" in err


# --------------------------------------------------------------------------- a worker killed

def test_a_worker_killed_mid_batch_loses_nothing(tmp_path, capsys, cluster):
    """The last test of the module: it kills one of the cluster's workers (its nanny starts another)."""
    folder = tmp_path / "in"
    folder.mkdir()
    names = [f"{n}_{k}" for k in range(2) for n in SMALL]           # six recordings
    for name in names:
        shutil.copy(EXAMPLES / f"{name.rsplit('_', 1)[0]}.jsonl.gz", folder / f"{name}.jsonl.gz")
    serial = tmp_path / "serial"
    argv = [str(folder), "--frames", "--facts", "--png", "-q"]
    assert run(capsys, "reason", "--out", serial, *argv, "--workers", "1")[0] == 0
    out = tmp_path / "out"
    with distributed.Client(cluster) as client:
        pids = client.run(os.getpid)
        result = {}
        batch = threading.Thread(target=lambda: result.update(
            code=main(["reason", "--out", str(out), *argv, "--scheduler", cluster])))
        batch.start()
        deadline = time.monotonic() + 120
        while not any(p.suffix == ".png" for p in out.glob("*")) and time.monotonic() < deadline:
            time.sleep(0.02)                  # the first recording's outputs are in
        done_when_killed = sum(1 for p in out.glob("*.png"))
        victim = sorted(pids.values())[0]
        os.kill(victim, signal.SIGKILL)
        batch.join(600)
        assert not batch.is_alive()
        assert result["code"] == 0
        assert done_when_killed < len(names)
        assert victim not in client.run(os.getpid).values()      # it was killed (and the nanny made another)
    assert files(out) == files(serial)          # every file whole, as one worker writes it, no temporary one
