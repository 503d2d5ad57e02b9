"""Every recording the simulator writes passes the reader's validation."""
from pathlib import Path

import pytest

from vrdemo.reasoner.recording import read_recording

EXAMPLES = sorted((Path(__file__).parents[2] / "sim" / "examples").glob("*.jsonl.gz"))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_shipped_examples_are_valid_with_truth(path):
    header, chunk, report = read_recording(path)
    assert report.complete and not report.skipped and not report.truncated
    assert len(chunk) > 1000 and len(header.hands) == 2
    assert sum(1 for x in chunk.truth if x) == len(chunk)


@pytest.mark.sim
@pytest.mark.parametrize("physics,axes,omit", [(True, "z-up", ()), (False, "unity", ()),
                                               (False, "z-up", ("held", "contacts", "connectable"))])
def test_recorded_files_read_back(tmp_path, physics, axes, omit):
    from vrdemo.sim.record import record
    out = record("screw", 2, 5, tmp_path / "r.jsonl.gz", physics=physics, axes=axes, omit=omit)
    header, chunk, report = read_recording(out)
    assert report.complete and not report.skipped and len(chunk) > 100
    assert header.axes == axes
    assert (chunk.held[0] is None) == ("held" in omit)
    assert any(ev.get("type") == "snap" for evs in chunk.events for ev in evs)


@pytest.mark.sim
def test_record_reason_replay_through_the_command_line(tmp_path, capsys):
    from vrdemo.cli import main
    rec = tmp_path / "demo.jsonl.gz"
    assert main(["record", "--scene", "screw", "--person", "3", "--seed", "7", "-o", str(rec),
                 "--kinematic"]) == 0
    assert main(["reason", str(rec)]) == 0
    out = capsys.readouterr().out
    assert "PinInHole" in out and "Reach" in out
    png = tmp_path / "last.png"
    assert main(["replay", str(rec), "--snapshot", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"
    bad = tmp_path / "bad.yaml"
    bad.write_text("objects: 3\n")
    capsys.readouterr()
    assert main(["record", "--scene", str(bad), "-o", str(tmp_path / "x.jsonl")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.yaml" in err and not (tmp_path / "x.jsonl").exists()
