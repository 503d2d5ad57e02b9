"""``vrdemo learn REC``: the segments no known activity explains, as a user sees them."""
import json
from pathlib import Path

from builders import run_cli
from test_unknown import ON_BLOCK_1, blocks_recording

ROOT = Path(__file__).parent.parent
EX = ROOT / "sim" / "examples" / "truss_p1.jsonl.gz"


def test_a_block_set_down_on_another_is_listed_with_its_effect(tmp_path, capsys):
    rec = tmp_path / "stacked.jsonl"
    blocks_recording(rec, ON_BLOCK_1)
    code, out, err = run_cli(capsys, "learn", rec)
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == "stacked.jsonl: 1 segment no known activity explains (docs/unknown.md)"
    assert "on_top_of(block_2, block_1)" in lines[1] and "right" in lines[1]
    code, out, err = run_cli(capsys, "learn", rec, "--json", "-q")
    doc = json.loads(out)
    assert [u["effect"]["objects"] for u in doc["unknown"]] == [["block_2", "block_1"]]
    assert err == ""


def test_a_recording_of_known_activities_has_nothing_to_learn(tmp_path, capsys):
    code, out, err = run_cli(capsys, "learn", EX, "-q")
    assert (code, out) == (0, "truss_p1.jsonl.gz: every segment is explained by a known activity\n")
