"""What a recording gives is written as given: held, contacts, connectable and snap events, in the
frames CSV, the facts, the segments and the plan, each value saying it was given.

Every shipped example and test recording is reasoned over with every output; each given field of each
frame is then looked up in each output. A recording's ``contacts`` and ``connectable`` are sets of
pairs; the two-hand flags are whether one of them links the two held sub-assemblies (as the recording's
own snap events join parts), which is what the format says they mean.
"""
import csv
import gzip
import json
import re
from pathlib import Path

import pytest

from vrdemo.reasoner.pipeline import reason
from vrdemo.reasoner.report import segments_document
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.taskgraph import plan_to_dict, task_graph_from_results
from vrdemo.reasoner.tree import load_model

ROOT = Path(__file__).parent.parent
RECORDINGS = sorted((ROOT / "sim" / "examples").glob("*.jsonl.gz")) + sorted(
    (ROOT / "tests" / "data" / "recordings").glob("*.jsonl*"))
VR = "https://w3id.org/vrdemo/ontology#"


def _frames(path):
    """The recording's header and frames as written (JSON), in z-up or Unity axes alike."""
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt", encoding="utf-8") as f:
        lines = [json.loads(line) for line in f if line.strip()]
    return lines[0], lines[1:]


class _Assemblies:
    """The sub-assemblies the recording's snap events join (or, where it logs none, the reasoner's)."""

    def __init__(self, ids):
        self.root = {i: i for i in ids}

    def find(self, o):
        while self.root[o] != o:
            o = self.root[o]
        return o

    def join(self, a, b):
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.root[max(ra, rb)] = min(ra, rb)


def _links(pairs, a, b, asm, connectors=False):
    sa, sb = asm.find(a), asm.find(b)
    for p, q in pairs:
        if connectors:
            p, q = p.split(".")[0], q.split(".")[0]
        if {asm.find(p), asm.find(q)} == {sa, sb}:
            return True
    return False


def _nt_values(path):
    """Per subject IRI, the objects of the vrdemo properties the test reads, from N-Triples lines."""
    want = {"holds", "objectInHand", "objectInHandSource", "collideFlag", "collideFlagSource",
            "connectFlag", "connectFlagSource"}
    out: dict = {}
    pattern = re.compile(r"^<([^>]+)> <" + re.escape(VR) + r"(\w+)> <([^>]+)> \.$")
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = pattern.match(line.strip())
            if m and m.group(2) in want:
                out.setdefault(m.group(1), {})[m.group(2)] = m.group(3)
    return out


@pytest.fixture(scope="module")
def model():
    return load_model(None, load_rules())


@pytest.mark.parametrize("path", RECORDINGS, ids=lambda p: p.name)
def test_every_given_value_is_in_every_output_as_given(path, model, tmp_path):
    csv_path, nt_path = tmp_path / "frames.csv", tmp_path / "facts.nt"
    res = reason(path, model, frames_csv=csv_path, facts=nt_path, rec_id="r")
    header, frames = _frames(path)
    hands = header["hands"]
    ids = [o["id"] for o in header["objects"]]
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    facts = _nt_values(nt_path)
    assert len(rows) == len(frames) == res.frames
    asm = _Assemblies(ids)
    given = {"held": 0, "contacts": 0, "connectable": 0}
    for k, (frame, row) in enumerate(zip(frames, rows)):
        frame_iri = f"https://w3id.org/vrdemo/data/r/frame/{k}"
        held = frame.get("held")
        if held is not None:
            given["held"] += 1
            for h in hands:
                hf = facts[f"{frame_iri}/{h}"]
                assert row[f"{h}_ObjectInHand"] == (held[h] or ""), (path.name, k, h)
                assert row[f"{h}_ObjectInHand_source"] == "given"
                assert hf["objectInHandSource"] == VR + "Given"
                assert hf["objectInHand"] == VR + ("ObjectInHand_Something" if held[h] else "ObjectInHand_Null")
                if held[h]:
                    assert hf["holds"].endswith(f"/r/object/{held[h]}")
        else:
            for h in hands:
                assert row[f"{h}_ObjectInHand_source"] == "derived"
        pair = [(held or {}).get(h) for h in hands] if held is not None else None
        both = row["CollideFlag"] != ""                     # the CSV's two-hand columns are filled
        if both and pair and None not in pair:
            a, b = pair
            fr = facts[frame_iri]
            for field, column, prop, connectors in (("contacts", "CollideFlag", "collideFlag", False),
                                                    ("connectable", "ConnectFlag", "connectFlag", True)):
                if field in frame:
                    given[field] += 1
                    value = _links(frame[field], a, b, asm, connectors)
                    assert row[column] == str(value), (path.name, k, column)
                    assert row[f"{column}_source"] == "given"
                    assert fr[prop] == VR + f"{column}_{value}"
                    assert fr[f"{prop}Source"] == VR + "Given"
        for ev in frame.get("events", []):
            if ev.get("type") == "snap":
                p, q = (c.split(".")[0] for c in ev["connectors"])
                asm.join(p, q)
    if any(f.get("held") is not None for f in frames):
        assert given["held"] > 0
    # the snaps: the recording's own events, in order, at their frames, said to be given
    events = [(k, ev["connectors"]) for k, f in enumerate(frames) for ev in f.get("events", [])
              if ev.get("type") == "snap"]
    if events:
        assert [(s["frame"], s["connectors"], s["derived"]) for s in res.snaps] == [(k, c, False) for k, c in events]
        doc = segments_document(res, path)
        assert [(s["frame"], s["connectors"]) for s in doc["snaps"]] == [(k, c) for k, c in events]
        plan = plan_to_dict(task_graph_from_results([res], model.rules))     # a step's effect, or unattached
        in_plan = sorted((s["frame"], s["connectors"], s["derived"]) for s in plan["snaps"] + plan["unattached"])
        assert in_plan == sorted((k, c, False) for k, c in events)
