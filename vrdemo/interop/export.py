"""A recording and what vrdemo recognised in it, for Rerun's viewer (.rrd) and Foxglove (.mcap).

:func:`timeline_of` gathers, from a recording and its reasoning
(:func:`vrdemo.reasoner.pipeline.reason`) and plan
(:func:`vrdemo.reasoner.taskgraph.plan_to_dict`), everything a viewer shows:
the hands' and parts' poses per frame, the grips, each channel's label per
frame, the segments and the plan's steps (a :class:`Timeline`). Then
:func:`write_rerun` writes it with the Rerun SDK (https://rerun.io/docs) and
:func:`write_mcap` as an MCAP file with Foxglove's schemas
(https://docs.foxglove.dev/docs/visualization/message-schemas/introduction).
Scrubbing through the time shows, beside the scene, what was recognised
where. docs/interop.md lists what each entity or topic holds.

Times: seconds since the recording's start, the frames' own ``t``: Rerun's
``time`` timeline (a duration), and MCAP log times in nanoseconds from 0.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vrdemo.reasoner.errors import VrdemoError

__all__ = ["Timeline", "ExportError", "timeline_of", "write_rerun", "write_mcap", "TIMELINE", "CHANNELS",
           "HAND_BOX", "TABLE_FRAME", "TOPICS", "hand_frame", "part_frame", "step_lane"]

#: Rerun's timeline of the frames' times (seconds since the start, as a duration).
TIMELINE = "time"
#: The label channels: each hand's, and the two hands' together.
CHANNELS = ("left", "right", "both")
#: The box drawn for a hand (m): a hand is no part, so it has no size in the recording.
HAND_BOX = (0.08, 0.05, 0.10)
#: The frame every pose is given in (the recording's world: z up, its table).
TABLE_FRAME = "table"
#: The MCAP file's topics.
TOPICS = {"tf": "/tf", "scene": "/scene", "labels": "/vrdemo/labels", "segments": "/vrdemo/segments",
          "steps": "/vrdemo/plan/steps", "log": "/vrdemo/log"}
_COLOURS = {"hand": (0.95, 0.75, 0.55, 0.6), "part": (0.6, 0.65, 0.75, 0.85)}


class ExportError(VrdemoError, ValueError):
    """A recording whose frames and reasoning do not go together; one line."""


def hand_frame(hand: str) -> str:
    """A hand's frame (MCAP) and the last part of its entity path (Rerun): ``hand/left``."""
    return f"hand/{hand}"


def part_frame(part: str) -> str:
    """A part's frame: ``part/rod_1``."""
    return f"part/{part}"


def step_lane(step: dict) -> str:
    """Where a plan step is drawn: its hand's lane, or ``both`` for a step of two hands.

    >>> step_lane({"hands": ["left"]}), step_lane({"hands": ["left", "right"]})
    ('left', 'both')
    """
    hands = list(step.get("hands") or [])
    return hands[0] if len(hands) == 1 else "both"


@dataclass
class Timeline:
    """What a viewer shows of one recording: poses per frame, labels, segments and steps.

    ``labels`` maps a channel to each frame's activity (None: none); ``codes``
    the same as indices into ``classes`` (-1: none); ``segments`` and
    ``steps`` are the segments' and the plan's dicts (``vrdemo reason
    --segments`` and ``--taskgraph plan.json`` write the same).
    """
    name: str
    hands: tuple[str, ...]
    parts: tuple[str, ...]
    part_sizes: dict
    t: np.ndarray
    hand_pos: np.ndarray
    hand_quat: np.ndarray
    grip: np.ndarray
    obj_pos: np.ndarray
    obj_quat: np.ndarray
    classes: list
    labels: dict
    codes: dict
    segments: list
    steps: list
    plan: dict = field(default_factory=dict)
    task: str = ""

    @property
    def frames(self) -> int:
        return len(self.t)


def timeline_of(path, result, plan: dict, *, allow_truncated: bool = False,
                skip_bad_frames: bool = False) -> Timeline:
    """The :class:`Timeline` of recording ``path``: its frames read again as ``result`` (its reasoning)
    read them (the same options), with ``result``'s labels and segments and ``plan``'s steps."""
    from vrdemo.reasoner.pipeline import recording_id
    from vrdemo.reasoner.recording import read_recording
    from vrdemo.reasoner.segments import segments_to_dicts
    header, c, _ = read_recording(path, allow_truncated=allow_truncated, skip_bad_frames=skip_bad_frames)
    if len(c.t) != result.frames or not np.array_equal(c.t, result.t):
        raise ExportError(f"{path}: its frames are not the ones reasoned over ({len(c.t):,} read, "
                          f"{result.frames:,} reasoned); the file changed while it was read")
    classes = list(result.classes)
    index = {name: k for k, name in enumerate(classes)}
    labels, codes = {}, {}
    for ch in CHANNELS:
        names = result.labels(ch)
        labels[ch] = names
        codes[ch] = np.array([index.get(x, -1) if x is not None else -1 for x in names], dtype=np.int32)
    return Timeline(recording_id(path), tuple(header.hands), tuple(o.id for o in header.objects),
                    {o.id: tuple(o.size) for o in header.objects if o.size is not None},
                    c.t, c.hand_pos, c.hand_quat, c.grip.astype(np.int8), c.obj_pos, c.obj_quat, classes,
                    labels, codes, segments_to_dicts(result.segments), list(plan.get("steps", [])), plan,
                    header.task)


def _span_text(what: str, d: dict) -> str:
    t0, t1 = d.get("t_start"), d.get("t_end")
    when = f"{t0:.2f}-{t1:.2f} s" if t0 is not None and t1 is not None else "time not known"
    return f"{what} ({when})"


def _segment_text(s: dict) -> str:
    objs = [o for o in (s.get("object_in_hand"), s.get("object_acted_on")) if o] or list(s.get("objects") or [])
    return _span_text(f"{s['channel']}: {s['activity']}" + (f" {' '.join(objs)}" if objs else ""), s)


def _step_text(st: dict) -> str:
    hands = "+".join(st.get("hands") or []) or "-"
    objs = " ".join(st.get("objects") or [])
    after = ", ".join(st.get("depends_on") or [])
    return _span_text(f"{st['id']} {st['activity']} [{hands}]" + (f" {objs}" if objs else "")
                      + (f" after {after}" if after else ""), st)


def _lane_steps(tl: Timeline) -> dict:
    """Per lane (left, right, both): each frame's step index into ``tl.steps`` (-1: none)."""
    lanes = {}
    for k, st in enumerate(tl.steps):
        if st.get("t_start") is None or st.get("t_end") is None:
            continue
        lane = lanes.setdefault(step_lane(st), np.full(tl.frames, -1, dtype=np.int32))
        lane[(tl.t >= st["t_start"] - 1e-9) & (tl.t <= st["t_end"] + 1e-9)] = k
    return lanes


def _codes_text(classes) -> str:
    """What the numbers of the ``labels/CHANNEL`` plots mean, as a markdown table.

    >>> print(_codes_text(["Idle", "Reach"]))
    | value | activity |
    | --- | --- |
    | 0 | Idle |
    | 1 | Reach |
    <BLANKLINE>
    no value: no activity
    """
    rows = "".join(f"| {k} | {name} |\n" for k, name in enumerate(classes))
    return f"| value | activity |\n| --- | --- |\n{rows}\nno value: no activity"


def _text(v) -> str:
    return "" if v is None else str(v)


# --------------------------------------------------------------------------- Rerun

def write_rerun(tl: Timeline, path) -> Path:
    """Write ``tl`` as a Rerun recording (.rrd), entity by entity (docs/interop.md has the layout)."""
    import rerun as rr
    from rerun.chunk import Chunk, ChunkStore
    times = rr.TimeColumn(TIMELINE, duration=tl.t)
    chunks = [Chunk.from_columns("world", [], rr.ViewCoordinates.columns(xyz=rr.ViewCoordinates.RIGHT_HAND_Z_UP))]

    def body(entity, pos, quat, size, label, colour):
        chunks.append(Chunk.from_columns(entity, [times], rr.Transform3D.columns(translation=pos, quaternion=quat)))
        chunks.append(Chunk.from_columns(entity, [], rr.Boxes3D.columns(
            half_sizes=[[s / 2 for s in size]], labels=[label], colors=[[int(255 * x) for x in colour]])))
        chunks.append(Chunk.from_columns(entity, [], rr.TransformAxes3D.columns(axis_length=[0.05])))

    for h, hand in enumerate(tl.hands):
        body(f"world/{hand_frame(hand)}", tl.hand_pos[:, h], tl.hand_quat[:, h], HAND_BOX, hand, _COLOURS["hand"])
        chunks.append(Chunk.from_columns(f"grip/{hand}", [times],
                                         rr.Scalars.columns(scalars=tl.grip[:, h].astype(float))))
    for o, part in enumerate(tl.parts):
        body(f"world/{part_frame(part)}", tl.obj_pos[:, o], tl.obj_quat[:, o], tl.part_sizes.get(part, (0.01,) * 3),
             part, _COLOURS["part"])
    chunks.append(Chunk.from_columns("labels", [], rr.TextDocument.columns(
        text=[_codes_text(tl.classes)], media_type=["text/markdown"])))
    for ch in CHANNELS:
        codes = tl.codes[ch].astype(float)
        codes[tl.codes[ch] < 0] = math.nan
        chunks.append(Chunk.from_columns(f"labels/{ch}", [times], rr.Scalars.columns(scalars=codes)))
        chunks.append(Chunk.from_columns(f"labels/{ch}", [times], rr.AnyValues.columns(
            activity=[_text(x) for x in tl.labels[ch]])))
        segs = [s for s in tl.segments if s["channel"] == ch]
        if segs:
            at = rr.TimeColumn(TIMELINE, duration=[s["t_start"] for s in segs])
            chunks.append(Chunk.from_columns(f"segments/{ch}", [at], rr.TextLog.columns(
                text=[_segment_text(s) for s in segs], level=["INFO"] * len(segs))))
            chunks.append(Chunk.from_columns(f"segments/{ch}", [at], rr.AnyValues.columns(
                activity=[s["activity"] for s in segs], t_start=[float(s["t_start"]) for s in segs],
                t_end=[float(s["t_end"]) for s in segs], start_frame=[int(s["start_frame"]) for s in segs],
                end_frame=[int(s["end_frame"]) for s in segs],
                object_in_hand=[_text(s["object_in_hand"]) for s in segs],
                object_acted_on=[_text(s["object_acted_on"]) for s in segs],
                objects=[" ".join(s["objects"]) for s in segs])))
    steps = [st for st in tl.steps if st.get("t_start") is not None]
    if steps:
        at = rr.TimeColumn(TIMELINE, duration=[float(st["t_start"]) for st in steps])
        chunks.append(Chunk.from_columns("plan/steps", [at], rr.TextLog.columns(
            text=[_step_text(st) for st in steps], level=["INFO"] * len(steps))))
        chunks.append(Chunk.from_columns("plan/steps", [at], rr.AnyValues.columns(
            id=[st["id"] for st in steps], activity=[st["activity"] for st in steps],
            hands=[" ".join(st.get("hands") or []) for st in steps],
            t_start=[float(st["t_start"]) for st in steps],
            t_end=[float(st["t_end"]) if st.get("t_end") is not None else math.nan for st in steps],
            depends_on=[" ".join(st.get("depends_on") or []) for st in steps])))
    for lane, index in _lane_steps(tl).items():
        values = index.astype(float)
        values[index < 0] = math.nan
        chunks.append(Chunk.from_columns(f"plan/{lane}", [times], rr.Scalars.columns(scalars=values)))
    ChunkStore.from_chunks(chunks).write_rrd(str(path), application_id="vrdemo", recording_id=tl.name)
    return Path(path)


# --------------------------------------------------------------------------- MCAP (Foxglove)

_LABELS_SCHEMA = {"type": "object", "title": "vrdemo frame labels", "properties": {
    "t": {"type": "number"}, "frame": {"type": "integer"},
    "left": {"type": ["string", "null"]}, "right": {"type": ["string", "null"]}, "both": {"type": ["string", "null"]},
    "codes": {"type": "object"}, "grip": {"type": "object"}}}
_SEGMENT_SCHEMA = {"type": "object", "title": "vrdemo segment", "properties": {
    "channel": {"type": "string"}, "activity": {"type": "string"}, "start_frame": {"type": "integer"},
    "end_frame": {"type": "integer"}, "t_start": {"type": "number"}, "t_end": {"type": "number"}}}
_STEP_SCHEMA = {"type": "object", "title": "vrdemo plan step", "properties": {
    "id": {"type": "string"}, "activity": {"type": "string"}, "hands": {"type": "array"},
    "t_start": {"type": ["number", "null"]}, "t_end": {"type": ["number", "null"]}}}


def _ns(t: float) -> int:
    return int(round(float(t) * 1e9))


def _stamp(ts, t_ns: int):
    ts.seconds, ts.nanos = divmod(t_ns, 1_000_000_000)


def write_mcap(tl: Timeline, path) -> Path:
    """Write ``tl`` as an MCAP file: poses as foxglove.FrameTransforms, boxes as one foxglove.SceneUpdate
    locked to their frames, labels, segments and steps as JSON channels and foxglove.Log lines."""
    from foxglove_schemas_protobuf.Color_pb2 import Color
    from foxglove_schemas_protobuf.CubePrimitive_pb2 import CubePrimitive
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
    from foxglove_schemas_protobuf.Log_pb2 import Log
    from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
    from foxglove_schemas_protobuf.TextPrimitive_pb2 import TextPrimitive
    from mcap.writer import CompressionType, Writer
    from mcap_protobuf.schema import register_schema

    with open(path, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start(profile="", library="vrdemo")
        proto = {}

        def channel(topic, cls):
            proto[topic] = w.register_channel(topic=topic, message_encoding="protobuf",
                                              schema_id=register_schema(w, cls))

        def json_channel(topic, name, schema):
            sid = w.register_schema(name=name, encoding="jsonschema", data=json.dumps(schema).encode())
            proto[topic] = w.register_channel(topic=topic, message_encoding="json", schema_id=sid)

        channel(TOPICS["tf"], FrameTransforms)
        channel(TOPICS["scene"], SceneUpdate)
        channel(TOPICS["log"], Log)
        json_channel(TOPICS["labels"], "vrdemo.FrameLabels", _LABELS_SCHEMA)
        json_channel(TOPICS["segments"], "vrdemo.Segment", _SEGMENT_SCHEMA)
        json_channel(TOPICS["steps"], "vrdemo.PlanStep", _STEP_SCHEMA)

        def put(topic, t_ns, data: bytes):
            w.add_message(channel_id=proto[topic], log_time=t_ns, publish_time=t_ns, data=data)

        bodies = [(hand_frame(h), HAND_BOX, h, _COLOURS["hand"]) for h in tl.hands] + \
                 [(part_frame(p), tl.part_sizes.get(p, (0.01,) * 3), p, _COLOURS["part"]) for p in tl.parts]
        scene = SceneUpdate()
        for frame, size, label, colour in bodies:
            e = scene.entities.add(frame_id=frame, id=label, frame_locked=True)
            cube = CubePrimitive(color=Color(r=colour[0], g=colour[1], b=colour[2], a=colour[3]))
            cube.pose.orientation.w = 1.0
            cube.size.x, cube.size.y, cube.size.z = size
            e.cubes.append(cube)
            text = TextPrimitive(text=label, billboard=True, font_size=12.0, scale_invariant=True,
                                 color=Color(r=1.0, g=1.0, b=1.0, a=1.0))
            text.pose.orientation.w = 1.0
            text.pose.position.z = size[2] / 2 + 0.02
            e.texts.append(text)
        ns = [_ns(t) for t in tl.t]
        put(TOPICS["scene"], ns[0] if ns else 0, scene.SerializeToString())
        children = [hand_frame(h) for h in tl.hands] + [part_frame(p) for p in tl.parts]
        pos = np.concatenate([tl.hand_pos, tl.obj_pos], axis=1).tolist()
        quat = np.concatenate([tl.hand_quat, tl.obj_quat], axis=1).tolist()
        names = {ch: tl.labels[ch] for ch in CHANNELS}
        codes = {ch: tl.codes[ch].tolist() for ch in CHANNELS}
        grip = tl.grip.tolist()
        for k, t_ns in enumerate(ns):
            msg = FrameTransforms()
            for j, child in enumerate(children):
                tr = msg.transforms.add(parent_frame_id=TABLE_FRAME, child_frame_id=child)
                _stamp(tr.timestamp, t_ns)
                p, q = pos[k][j], quat[k][j]
                tr.translation.x, tr.translation.y, tr.translation.z = p
                tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w = q
            put(TOPICS["tf"], t_ns, msg.SerializeToString())
            doc = {"t": float(tl.t[k]), "frame": k, **{ch: names[ch][k] for ch in CHANNELS},
                   "codes": {ch: codes[ch][k] for ch in CHANNELS},
                   "grip": {h: grip[k][i] for i, h in enumerate(tl.hands)}}
            put(TOPICS["labels"], t_ns, json.dumps(doc, separators=(",", ":")).encode())
        events = [(s["t_start"], 0, "segments/" + s["channel"], _segment_text(s), TOPICS["segments"], s)
                  for s in tl.segments]
        events += [(st["t_start"], 1, "plan", _step_text(st), TOPICS["steps"], st)
                   for st in tl.steps if st.get("t_start") is not None]
        for t0, _, name, text, topic, doc in sorted(events, key=lambda e: (e[0], e[1])):
            t_ns = _ns(t0)
            put(topic, t_ns, json.dumps(doc, separators=(",", ":")).encode())
            log = Log(level=Log.INFO, message=text, name=name)
            _stamp(log.timestamp, t_ns)
            put(TOPICS["log"], t_ns, log.SerializeToString())
        w.add_metadata("vrdemo", {"recording": tl.name, "task": tl.task, "hands": " ".join(tl.hands),
                                  "parts": " ".join(tl.parts), "classes": json.dumps(tl.classes),
                                  "frames": str(tl.frames)})
        if tl.plan:
            w.add_attachment(create_time=0, log_time=0, name="plan.json", media_type="application/json",
                             data=json.dumps(tl.plan, indent=1).encode())
        w.finish()
    return Path(path)
