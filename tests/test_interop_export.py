"""``vrdemo export``: a recording, its labels, segments and plan as a Rerun recording and an MCAP file.

Both files are read back with their own libraries (Rerun's ``rerun.chunk.RrdReader``; ``mcap``'s
reader with ``mcap-protobuf-support``'s decoder): every frame's poses and every segment are there, with
the values the recording and its reasoning have.
"""
import contextlib
import io
import json
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from vrdemo.cli import main
from builders import run_cli as run

ROOT = Path(__file__).parent.parent
EXAMPLE = ROOT / "sim" / "examples" / "truss_p1.jsonl.gz"


def files_in(folder):
    return sorted(p.name for p in Path(folder).iterdir())


@pytest.fixture(scope="module")
def reference():
    """The example read, reasoned over and planned as the command does it."""
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.recording import read_recording
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.reasoner.segments import segments_to_dicts
    from vrdemo.reasoner.taskgraph import plan_to_dict, task_graph_from_results
    from vrdemo.reasoner.tree import extend_model, load_model
    model, _ = extend_model(load_model(None, load_rules()))
    res = reason(EXAMPLE, model)
    header, c, _ = read_recording(EXAMPLE)
    plan = plan_to_dict(task_graph_from_results([res], model.rules))
    return {"res": res, "header": header, "frames": c, "segments": segments_to_dicts(res.segments), "plan": plan}


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """The example exported once by the command, both files; what it printed (stdout, stderr)."""
    folder = tmp_path_factory.mktemp("export")
    rrd, mcap = folder / "demo.rrd", folder / "demo.mcap"
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["export", str(EXAMPLE), "--rerun", str(rrd), "--mcap", str(mcap)])
    assert code == 0, err.getvalue()
    return rrd, mcap, out.getvalue(), err.getvalue()


def test_export_writes_both_files_and_names_them(exported):
    rrd, mcap, out, err = exported
    assert out == f"{rrd}\n{mcap}\n", (out, err)
    assert "frames labelled" in err and "Traceback" not in err
    assert files_in(rrd.parent) == ["demo.mcap", "demo.rrd"]


# --------------------------------------------------------------------------- Rerun

def _rrd_columns(path):
    """entity -> component -> (times in s or None for static, values per row), from Rerun's own reader."""
    import pyarrow as pa
    from rerun.chunk import RrdReader
    out = defaultdict(lambda: defaultdict(lambda: ([], [])))
    for chunk in RrdReader(path).stream().to_chunks():
        b = chunk.to_record_batch()
        times = (b.column("time").cast(pa.int64()).to_numpy() / 1e9).tolist() if "time" in b.schema.names \
            else [None] * b.num_rows
        for name in b.schema.names:
            if name in ("time", "rerun.controls.RowId"):
                continue
            ts, vs = out[chunk.entity_path][name]
            ts.extend(times)
            vs.extend(b.column(name).to_pylist())
    result = {}
    for entity, comps in out.items():
        result[entity] = {}
        for name, (ts, vs) in comps.items():
            order = sorted(range(len(ts)), key=lambda i: (ts[i] is not None, ts[i] or 0.0))
            result[entity][name] = ([ts[i] for i in order], [vs[i] for i in order])
    return result


def test_the_rrd_holds_every_frames_poses(exported, reference):
    cols = _rrd_columns(exported[0])
    c, header = reference["frames"], reference["header"]
    bodies = [(f"/world/hand/{h}", c.hand_pos[:, k], c.hand_quat[:, k]) for k, h in enumerate(header.hands)]
    bodies += [(f"/world/part/{o.id}", c.obj_pos[:, k], c.obj_quat[:, k]) for k, o in enumerate(header.objects)]
    for entity, pos, quat in bodies:
        ts, tr = cols[entity]["Transform3D:translation"]
        _, rot = cols[entity]["Transform3D:quaternion"]
        assert len(ts) == len(c.t) and np.allclose(ts, c.t, atol=1e-9), entity
        assert np.allclose(np.array([v[0] for v in tr]), pos, atol=1e-6), entity        # float32 in Rerun
        assert np.allclose(np.array([v[0] for v in rot]), quat, atol=1e-6), entity
        assert cols[entity]["Boxes3D:half_sizes"][1][0], entity                          # its box, static
    _, half = cols["/world/part/rod_1"]["Boxes3D:half_sizes"]
    assert np.allclose(half[0][0], [0.01, 0.01, 0.15])
    ts, grip = cols["/grip/left"]["Scalars:scalars"]
    assert [v[0] for v in grip] == c.grip[:, 0].astype(float).tolist()


def test_the_rrd_holds_every_frames_labels_and_every_segment_and_step(exported, reference):
    cols = _rrd_columns(exported[0])
    res = reference["res"]
    for ch in ("left", "right", "both"):
        ts, names = cols[f"/labels/{ch}"]["activity"]
        assert [v[0] or None for v in names] == res.labels(ch), ch
        want = [s for s in reference["segments"] if s["channel"] == ch]
        seg = cols[f"/segments/{ch}"]
        ts, acts = seg["activity"]
        assert [v[0] for v in acts] == [s["activity"] for s in want], ch
        assert ts == pytest.approx([s["t_start"] for s in want], abs=1e-9)
        assert [v[0] for v in seg["t_end"][1]] == pytest.approx([s["t_end"] for s in want])
        assert [v[0] for v in seg["start_frame"][1]] == [s["start_frame"] for s in want]
        assert [v[0] for v in seg["end_frame"][1]] == [s["end_frame"] for s in want]
        assert len(seg["TextLog:text"][1]) == len(want)
    assert sum(len(cols[f"/segments/{ch}"]["activity"][1]) for ch in ("left", "right", "both")) == len(res.segments)
    for ch in ("left", "right", "both"):                    # the plotted values: each label's index in the classes
        _, codes = cols[f"/labels/{ch}"]["Scalars:scalars"]
        want = [float(res.classes.index(x)) if x is not None else None for x in res.labels(ch)]
        assert [None if np.isnan(v[0]) else v[0] for v in codes] == want, ch
    (doc,), = [v for v in cols["/labels"]["TextDocument:text"][1]]
    assert all(f"| {k} | {name} |" in doc for k, name in enumerate(res.classes))
    steps = [st for st in reference["plan"]["steps"] if st["t_start"] is not None]
    got = cols["/plan/steps"]
    assert steps and [v[0] for v in got["id"][1]] == [st["id"] for st in steps]
    assert got["id"][0] == pytest.approx([st["t_start"] for st in steps], abs=1e-9)       # each at its start
    assert [v[0] for v in got["activity"][1]] == [st["activity"] for st in steps]
    assert [v[0] for v in got["t_start"][1]] == pytest.approx([st["t_start"] for st in steps])
    assert [v[0] for v in got["t_end"][1]] == pytest.approx([st["t_end"] for st in steps])
    assert [v[0] for v in got["hands"][1]] == [" ".join(st["hands"]) for st in steps]
    assert got["TextLog:text"][1][0][0].startswith(steps[0]["id"] + " " + steps[0]["activity"])
    # the steps as spans: per lane (a step's hand, or both), every frame inside a step holds its index
    t = reference["frames"].t
    lanes = {}
    for k, st in enumerate(reference["plan"]["steps"]):
        if st["t_start"] is None:
            continue
        lane = st["hands"][0] if len(st["hands"]) == 1 else "both"
        lanes.setdefault(lane, np.full(len(t), np.nan))[(t >= st["t_start"] - 1e-9) & (t <= st["t_end"] + 1e-9)] = k
    assert lanes
    for lane, want in lanes.items():
        ts, vals = cols[f"/plan/{lane}"]["Scalars:scalars"]
        assert np.allclose(ts, t, atol=1e-9)
        assert np.array_equal(np.array([v[0] for v in vals]), want, equal_nan=True), lane


# --------------------------------------------------------------------------- MCAP

def _mcap(path):
    """topic -> [(log time in s, decoded message)], the metadata and the attachments, from mcap's reader."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory
    decoder = DecoderFactory()
    out = defaultdict(list)
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[decoder])
        for schema, channel, message in reader.iter_messages():
            if channel.message_encoding == "json":
                value = json.loads(message.data)
            else:
                value = decoder.decoder_for(channel.message_encoding, schema)(message.data)
            out[channel.topic].append((message.log_time / 1e9, value))
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = {a.name: a.data for a in reader.iter_attachments()}
    return out, meta, attachments


def test_the_mcap_holds_every_frames_poses(exported, reference):
    topics, meta, _ = _mcap(exported[1])
    c, header = reference["frames"], reference["header"]
    tf = topics["/tf"]
    assert len(tf) == len(c.t) and np.allclose([t for t, _ in tf], c.t, atol=1e-9)
    children = [f"hand/{h}" for h in header.hands] + [f"part/{o.id}" for o in header.objects]
    pos = np.concatenate([c.hand_pos, c.obj_pos], axis=1)
    quat = np.concatenate([c.hand_quat, c.obj_quat], axis=1)
    for k, (_, msg) in enumerate(tf):
        assert [x.child_frame_id for x in msg.transforms] == children
        assert all(x.parent_frame_id == "table" for x in msg.transforms)
        got = np.array([[x.translation.x, x.translation.y, x.translation.z] for x in msg.transforms])
        rot = np.array([[x.rotation.x, x.rotation.y, x.rotation.z, x.rotation.w] for x in msg.transforms])
        assert np.allclose(got, pos[k], atol=1e-12) and np.allclose(rot, quat[k], atol=1e-12), k
        assert msg.transforms[0].timestamp.seconds + msg.transforms[0].timestamp.nanos / 1e9 == pytest.approx(c.t[k])
    (_, scene), = topics["/scene"]
    boxes = {e.id: (e.frame_id, e.frame_locked, [e.cubes[0].size.x, e.cubes[0].size.y, e.cubes[0].size.z])
             for e in scene.entities}
    assert boxes["rod_1"] == ("part/rod_1", True, pytest.approx([0.02, 0.02, 0.30]))
    assert set(boxes) == set(header.hands) | {o.id for o in header.objects}
    assert meta["vrdemo"]["recording"] == "truss_p1" and int(meta["vrdemo"]["frames"]) == len(c.t)


def test_the_mcap_holds_every_frames_labels_and_every_segment_and_step(exported, reference):
    topics, _, attachments = _mcap(exported[1])
    res = reference["res"]
    labels = [doc for _, doc in topics["/vrdemo/labels"]]
    assert [d["frame"] for d in labels] == list(range(res.frames))
    for ch in ("left", "right", "both"):
        assert [d[ch] for d in labels] == res.labels(ch), ch
    segs = sorted((doc for _, doc in topics["/vrdemo/segments"]), key=lambda s: (s["t_start"], s["channel"]))
    want = sorted(reference["segments"], key=lambda s: (s["t_start"], s["channel"]))
    assert segs == want
    assert [t for t, _ in topics["/vrdemo/segments"]] == sorted(t for t, _ in topics["/vrdemo/segments"])
    steps = [doc for _, doc in topics["/vrdemo/plan/steps"]]
    want_steps = [s for s in reference["plan"]["steps"] if s["t_start"] is not None]
    assert steps and sorted(steps, key=lambda s: s["id"]) == sorted(want_steps, key=lambda s: s["id"])
    assert [t for t, _ in topics["/vrdemo/plan/steps"]] == pytest.approx(sorted(s["t_start"] for s in want_steps))
    c = reference["frames"]
    assert [[d["grip"][h] for h in reference["header"].hands] for d in labels] == c.grip.astype(int).tolist()
    assert [t for t, _ in topics["/vrdemo/labels"]] == pytest.approx(c.t.tolist(), abs=1e-9)
    logs = [msg for _, msg in topics["/vrdemo/log"]]
    assert len(logs) == len(segs) + len(steps) and {m.name for m in logs} >= {"segments/left", "plan"}
    assert json.loads(attachments["plan.json"])["format"] == "vrdemo-plan"


# --------------------------------------------------------------------------- bad input

@pytest.mark.parametrize("argv, words", [
    ([str(EXAMPLE)], ["nothing to do", "--rerun", "--mcap"]),
    ([str(EXAMPLE), "--rerun", "{t}/out.mcap"], ["--rerun must end in .rrd"]),
    ([str(EXAMPLE), "--mcap", "{t}/out.rrd"], ["--mcap must end in .mcap"]),
    ([str(EXAMPLE), "--mcap", "{t}/no/out.mcap"], ["does not exist"]),
    (["{t}/missing.jsonl", "--rerun", "{t}/out.rrd"], ["missing.jsonl"]),
    (["{t}/empty.jsonl", "--rerun", "{t}/out.rrd", "--mcap", "{t}/out.mcap"], ["empty.jsonl"]),
])
def test_export_refuses_in_one_line_and_writes_nothing(tmp_path, capsys, argv, words):
    (tmp_path / "empty.jsonl").write_text("")
    code, out, err = run(capsys, "export", *[a.format(t=tmp_path) for a in argv])
    assert code == 2 and err.startswith("vrdemo: error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, (w, err)
    assert out == "" and files_in(tmp_path) == ["empty.jsonl"]
