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
