"""One live demonstration: its lines as they arrive, its labels, segments and plan steps as they become final.

A :class:`LiveSession` is fed a recording's lines one at a time (from a
socket, or a file played at its rate) and publishes events
(docs/live.md): ``session`` when the header is read, ``label`` when a
channel's label changes, ``segment`` when a segment ends, ``step`` when a
plan step is final, ``progress`` once a second of demonstration, and ``end``.
It runs the online recogniser (:class:`~vrdemo.reasoner.online.OnlineRecogniser`):
a frame's labels are final ``lookahead_s`` seconds after the frame (the
rules' windows say how long), and so are the events.

A plan step is final when every channel's segments have closed at least
``plan_lookahead_s`` past its end: the longest ``min_duration`` of the
rules' activities (a shorter run after a step may still join it when the
plan is made, :mod:`vrdemo.reasoner.taskgraph.consolidate`). Steps are
numbered as they become final (``L0``, ``L1``, ...); the plan written at the
end numbers them by start time, as ``vrdemo reason`` does. A step published
that the final plan does not have is said at the end, in a ``revised`` event.

What the session keeps: the lines as received (written, byte for byte, to
its folder as ``NAME.jsonl``), the segments and joins so far, and the poses
of the frames a plan's goals read (the frames where a segment ends or
begins, and the joins' frames, taken from the last seconds of frames as they
pass). At :meth:`LiveSession.close` the received recording is reasoned by
the batch pipeline into the files ``vrdemo reason --out DIR --frames
--segments --facts --taskgraph --png`` writes, so a live session leaves what
an offline run leaves, and each file appears whole or not at all; then the
segments no known activity explains (:mod:`vrdemo.reasoner.unknown`) are
said, one ``unknown`` event each.
"""
from __future__ import annotations

import json
import os
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from vrdemo.reasoner.errors import VrdemoError
from vrdemo.reasoner.online import OnlineRecogniser
from vrdemo.reasoner.recording import LineReader, RecordingError, parse_header
from vrdemo.reasoner.attributes import frame_inputs
from vrdemo.reasoner.records import Header, Segment
from vrdemo.reasoner.segments import sort_segments

__all__ = ["SessionOptions", "SessionSummary", "LiveSession", "OUTPUTS", "step_key", "warm_up"]

#: What a session writes at its end, besides the recording as received: ``(output, ending)`` as
#: ``vrdemo reason --out`` names them (NAME.frames.csv, NAME.segments.json, ...).
OUTPUTS = (("frames", ".csv"), ("segments", ".json"), ("facts", ".nt"), ("taskgraph", ".json"), ("png", ".png"))

_BOM = b"\xef\xbb\xbf"


@dataclass(frozen=True)
class SessionOptions:
    """How one session runs: its name (the server's, never a client's), its folder, the smoothing."""
    name: str
    out_dir: Path | None = None     # the session's own folder (made); None: nothing written
    min_frames: int = 1             # as ``vrdemo reason --min-frames``
    source: str = ""                # where the lines come from, for the events and the log
    png: bool = True                # the timeline picture among the outputs (the slowest to make)


@dataclass
class SessionSummary:
    """What a session did: its frames and segments, the plan's steps published, the files it wrote."""
    name: str
    frames: int
    segments: list[Segment]
    steps: list[dict]
    files: list[Path] = field(default_factory=list)
    reason: str | None = None       # why it ended early (an error), or None
    revised: list[str] = field(default_factory=list)   # live steps the final plan does not have
    plan: dict | None = None        # the final plan (the written NAME.taskgraph.json), when written
    live_plan: dict | None = None   # the plan of the steps said live, with their live ids


def step_key(step: dict) -> tuple:
    """What makes two plan steps the same step: activity, hands, objects and times."""
    return (step["activity"], tuple(step.get("hands") or ()), tuple(step.get("objects") or ()),
            round(float(step["t_start"]), 5), round(float(step["t_end"]), 5))


class _Poses:
    """The poses of the frames a plan's goals read, kept from the last seconds of frames as they pass."""

    def __init__(self, header: Header, keep_frames: int):
        self.hands = list(header.hands)
        self.objects = [o.id for o in header.objects]
        self.recent: deque = deque(maxlen=max(keep_frames, 2))
        self.kept: dict = {}

    def add(self, index: int, frame) -> None:
        self.recent.append((index, frame))
        if index == 0:
            self.keep(0)

    def keep(self, *indices: int) -> None:
        from vrdemo.reasoner.taskgraph import FramePoses
        want = {i for i in indices if i >= 0 and i not in self.kept}
        if not want:
            return
        for i, f in self.recent:
            if i in want:
                self.kept[i] = FramePoses(
                    {h: (f.hand_pos[j].copy(), f.hand_quat[j].copy()) for j, h in enumerate(self.hands)},
                    {o: (f.obj_pos[j].copy(), f.obj_quat[j].copy()) for j, o in enumerate(self.objects)})


class LiveSession:
    """A demonstration fed line by line; events published as labels, segments and steps become final.

    ``publish(event)`` gets each event (a JSON-ready dict); ``on_steps(plan,
    new_ids, ended_wall, settled_until)`` gets the plan of the steps final so
    far each time new ones became final (the robot follower's :meth:`offer`),
    with the demonstration time before which every step to come starts. Neither may
    block for long: both run on the thread that feeds the lines.
    """

    def __init__(self, model, options: SessionOptions, publish: Callable[[dict], None] | None = None,
                 on_steps: Callable[[dict, list, dict, float | None], None] | None = None):
        self.model = model
        self.options = options
        self.name = options.name
        self._publish = publish
        self._on_steps = on_steps
        self.header: Header | None = None
        self.frames = 0
        self._line = 0
        self._reader: LineReader | None = None
        self._rec: OnlineRecogniser | None = None
        self._segments: list[Segment] = []
        self._last: dict = {}
        self._steps: list[dict] = []          # published, in the order they became final
        self._step_ids: dict = {}             # step_key -> live id
        self._ended_wall: dict = {}
        self._closed_t: dict = {}             # channel -> the end time of its last closed segment (-1: none)
        self._poses: _Poses | None = None
        self._snaps_seen = 0
        self._file = None
        self._kept_bytes = 0                  # the received file up to its last line read whole
        self._last_start = 0
        self._summary: SessionSummary | None = None
        self._live_plan: dict | None = None
        self._unknown: list = []              # the segments no known activity explains, found at the end
        self._header_lines: list[bytes] = []  # the lines up to the header (blank ones before it, kept too)
        self._part: Path | None = None        # the received recording, made once a header is read

    # --- what the session says -------------------------------------------------------------------

    @property
    def lookahead_s(self) -> float | None:
        """How long after a frame its labels are final (seconds; None before the header)."""
        if self._rec is None:
            return None
        return self._rec.lookahead_s

    @property
    def plan_lookahead_s(self) -> float:
        """How far every channel's segments must have closed past a plan step's end for it to be final."""
        return max((a.min_duration for a in self.model.rules.activities), default=0.0)

    def _emit(self, event: str, **fields) -> None:
        if self._publish is not None:
            self._publish({"event": event, "session": self.name, "wall": time.time(), **fields})

    # --- lines in --------------------------------------------------------------------------------

    def feed(self, raw: bytes | str) -> None:
        """One line of the recording (its newline optional): :meth:`feed_lines` of one."""
        self.feed_lines([raw])

    def feed_lines(self, raws: list) -> None:
        """Lines of the recording that arrived together (newlines optional), read together.

        Raises :class:`RecordingError` on a bad header or frame; the session
        then keeps what came before the bad line (:meth:`close` writes it).
        """
        if self._summary is not None:
            raise VrdemoError(f"{self.name}: the session has ended")
        raws = [r.encode("utf-8", "surrogateescape") if isinstance(r, str) else r for r in raws]
        while raws and self.header is None:
            raw = raws.pop(0)
            self._line += 1
            self._header_lines.append(raw)
            self._read_header(raw)
            if self.header is not None:
                self._open()
                for r in self._header_lines:
                    self._save(r)
                self._kept()
        if not raws:
            return
        first = self._line + 1
        last = first - 1                                 # the last line whose frame the session took
        try:
            for frame in self._reader.push_frames(raws):
                self._frame(frame)
                last = frame.line
        except RecordingError as e:                      # the lines of the frames taken are kept
            good = raws[:last - first + 1]
            for raw in good:
                self._save(raw)
            self._line += len(good)
            if e.line is None or e.line >= first:        # else the bad line came before: kept stays before it
                self._kept()
            raise
        for raw in raws:
            self._save(raw)
        self._line += len(raws)
        self._kept()

    def _kept(self) -> None:
        """The received file is whole up to here; up to the line held back, if one is (a line that is not
        JSON: the reader holds the last one with something in it, and says at the next whether it was bad)."""
        if self._file is not None:
            held = self._reader is not None and self._reader.holding
            self._kept_bytes = self._last_start if held else self._file.tell()

    def _open(self) -> None:
        """The session's folder and its received recording, once there is a header to write."""
        if self.options.out_dir is not None:
            Path(self.options.out_dir).mkdir(parents=True, exist_ok=True)
            self._part = Path(self.options.out_dir) / f".{self.name}.jsonl.part"
            self._file = open(self._part, "wb")

    def _save(self, raw: bytes) -> None:
        if self._file is not None:
            if raw.strip():
                self._last_start = self._file.tell()     # where the last line with something in it begins
            self._file.write(raw if raw.endswith(b"\n") else raw + b"\n")

    def _read_header(self, raw: bytes) -> None:
        text = raw[3:] if self._line == 1 and raw.startswith(_BOM) else raw
        if not text.strip():
            return
        try:
            obj = json.loads(text)
        except ValueError:
            raise RecordingError(self.name, self._line, None, "the header is not JSON (the first line is the "
                                 "recording's header, docs/recording-format.md)") from None
        header = parse_header(obj, self._line, path=self.name)
        self._reader = LineReader(header, start_line=self._line + 1, path=self.name)
        self._rec = OnlineRecogniser(header, self.model, self.options.min_frames)
        self.header = header
        keep = int(self._rec.lookahead_s * header.rate_hz) + self.options.min_frames + int(header.rate_hz) + 2
        self._poses = _Poses(header, keep)
        self._closed_t = {ch: -1.0 for ch in (*header.hands, "both")}
        from vrdemo.reasoner.taskgraph import idle_activities
        self._idle = idle_activities(self.model.rules)
        self._waiting: list[float] = []       # ends of the segments that may be steps, not yet past the look-ahead
        self._every = max(int(header.rate_hz), 1)          # a progress event a second of frames
        self._emit("session", hands=list(header.hands), objects=[o.id for o in header.objects],
                   rate_hz=header.rate_hz, lookahead_s=round(self.lookahead_s, 6),
                   plan_lookahead_s=self.plan_lookahead_s, source=self.options.source)

    def _frame(self, f) -> None:
        self._poses.add(self.frames, f)
        self.frames += 1
        labels, segs = self._rec.push(f)
        if labels or segs:
            self._take(labels, segs)
        if self.frames % self._every == 0:
            self._emit("progress", frames=self.frames, t=f.t)

    # --- labels, segments, steps out ---------------------------------------------------------------

    def _take(self, labels, segs) -> None:
        if labels:
            self._labels(labels)
        snaps = self._rec.attrs.engine.snaps
        if len(snaps) > self._snaps_seen:
            for s in snaps[self._snaps_seen:]:
                if s.get("frame") is not None:
                    self._poses.keep(int(s["frame"]))
            self._snaps_seen = len(snaps)
        if segs:
            for s in segs:
                self._poses.keep(s.start - 1, s.start, s.end, s.end + 1)
                self._closed_t[s.channel] = max(self._closed_t.get(s.channel, -1.0), s.t_end)
                self._emit("segment", channel=s.channel, activity=s.activity, start=s.start, end=s.end,
                           t_start=s.t_start, t_end=s.t_end, object_in_hand=s.object_in_hand,
                           object_acted_on=s.object_acted_on)
            self._segments += segs
            self._waiting += [g.t_end for g in segs if g.activity is not None and g.activity not in self._idle]
            self._steps_if_due()

    def _steps_if_due(self) -> None:
        """Make the plan again only when a segment that may be a step is past the plan look-ahead on
        every channel: the plan is made from every segment so far (tens of microseconds a segment)."""
        if not self._waiting:
            return
        margin, closed_t = self._frontier()
        if min(self._waiting) + margin > closed_t:
            return
        self._waiting = [t for t in self._waiting if t + margin > closed_t]
        self._steps_final()

    def _labels(self, labels) -> None:
        channels = (*self.header.hands, "both")
        last = self._last
        first = self._rec.labelled - len(labels)
        for k, lab in enumerate(labels):
            now = (*lab.hands, lab.both)
            for c, ch in enumerate(channels):
                if ch not in last or last[ch] != now[c]:
                    last[ch] = now[c]
                    self._poses.keep(first + k - 1, first + k)      # a run ends and one begins
                    self._emit("label", channel=ch, activity=now[c], t=lab.t, frame=first + k, line=lab.line,
                               refined_by=lab.refined[c])

    def _plan(self) -> dict:
        """The plan (its JSON document) of the segments and joins so far."""
        from vrdemo.reasoner.taskgraph import build_plan, plan_to_dict
        G = build_plan(sort_segments(self._segments, self.header.hands), self._rec.snaps, self.header,
                       poses=self._poses.kept, rec_id=self.name, rules=self.model.rules)
        return plan_to_dict(G)

    def _steps_final(self, everything: bool = False) -> None:
        """Publish the plan steps that became final; ``everything``: the recording has ended."""
        doc = self._plan()
        margin, closed_t = self._frontier()
        ids = {}                                  # the plan's id -> live id, of the steps final now
        new = []
        for s in doc["steps"]:
            key = step_key(s)
            if key in self._step_ids:
                ids[s["id"]] = self._step_ids[key]
            elif everything or (s["t_end"] + margin <= closed_t
                                and self._followed(s, [o for o in doc["steps"] if o["t_end"] + margin <= closed_t])):
                if all(d in ids for d in s["depends_on"]):      # needs before it: final before it
                    live = f"L{len(self._step_ids)}"
                    self._step_ids[key] = ids[s["id"]] = live
                    new.append((live, s))
        if not new:
            return
        # every step still to come starts after this: the channels' open runs begin later, and the
        # steps not final yet are in the plan already
        settled = min([closed_t] + [s["t_start"] for s in doc["steps"] if s["id"] not in ids])
        wall = time.time()
        for live, s in new:
            step = {**s, "id": live, "depends_on": [ids[d] for d in s["depends_on"]]}
            self._steps.append(step)
            self._ended_wall[live] = wall
            self._emit("step", id=live, activity=s["activity"], hands=s["hands"], objects=s["objects"],
                       t_start=s["t_start"], t_end=s["t_end"], needs=step["depends_on"], goal=s["goal"])
        self._live_plan = {**doc, "steps": list(self._steps),
                           "snaps": [{**j, "step": ids[j["step"]]} for j in doc["snaps"] if j.get("step") in ids]}
        if self._on_steps is not None:
            self._on_steps(self._live_plan, [live for live, _ in new], dict(self._ended_wall),
                           None if everything else settled)

    @staticmethod
    def _followed(step: dict, steps: list) -> bool:
        """Whether every hand of ``step`` has a step after it among ``steps`` (those past the look-ahead):
        a one-hand step's goal depends on the next one-hand step of its hand (a part let go is placed, one held on is
        moved: :func:`~vrdemo.reasoner.taskgraph.build_plan`)."""
        if step.get("hand") is None:              # a two-hand step: its goal is its join's
            return True
        return any(o.get("hand") == step["hand"] and o["t_start"] >= step["t_end"] and o is not step
                   for o in steps)

    def _frontier(self) -> tuple[float, float]:
        """The plan look-ahead (with a frame), and the time up to which every channel's segments are closed."""
        return self.plan_lookahead_s + 1.0 / self.header.rate_hz, min(self._closed_t.values(), default=-1.0)

    # --- the end -----------------------------------------------------------------------------------

    def close(self, reason: str | None = None, then: Callable[["SessionSummary"], None] | None = None
              ) -> SessionSummary:
        """End the session: the labels held back, the last steps, the files written whole, ``end``.

        ``reason``: why it ends early (a fault), said in the ``end`` event; the
        files are still written from the lines read whole before it. ``then``
        runs with the summary before the ``end`` event (the robot's last steps,
        whose events belong to the session). Closing twice gives the first
        summary.
        """
        if self._summary is not None:
            return self._summary
        files: list[Path] = []
        revised: list[str] = []
        plan = None
        try:
            if self._rec is not None:
                if reason is None:
                    try:                            # a held-back line that is not JSON: the recording was cut
                        for chunk in self._reader.end():
                            for f in frame_inputs(chunk):
                                self._frame(f)
                    except RecordingError as e:         # said for a live session, not a file's reader
                        reason = (f"{self.name}: line {e.line}: the last line is not JSON (cut off?); the "
                                  f"frames before it are kept")
                labels, segs = self._rec.flush()
                self._take(labels, segs)
                self._steps_final(everything=True)
            files, plan = self._write()
            revised = self._revised(plan)
        except VrdemoError as e:                    # the outputs could not be made: none is left
            reason = reason or str(e)
            self._discard()
        finally:
            if self._file is not None and not self._file.closed:
                self._file.close()
        segments = sort_segments(self._segments, self.header.hands) if self.header else []
        self._summary = SessionSummary(self.name, self.frames, segments, list(self._steps), files, reason, revised,
                                       plan, self._live_plan)
        if revised:
            self._emit("revised", steps=revised)
        for u in self._unknown:                     # what no known activity explains (docs/unknown.md)
            self._emit("unknown", **u.to_dict())
        if then is not None:
            then(self._summary)
        self._emit("end", frames=self.frames, reason=reason, files=[p.name for p in files])
        return self._summary

    def _discard(self) -> None:
        if self._file is not None:
            self._file.close()
            try:
                os.unlink(self._part)
            except OSError:
                pass

    def _write(self) -> tuple[list[Path], dict | None]:
        """The received recording, up to its last line read whole, and ``vrdemo reason``'s outputs of it;
        the final plan."""
        if self._file is None:
            return [], None
        self._file.truncate(self._kept_bytes)
        self._file.close()
        out = Path(self.options.out_dir)
        rec = out / f"{self.name}.jsonl"
        os.replace(self._part, rec)
        from vrdemo.batch import ReasonJob, output_name
        outputs = tuple(o for o in OUTPUTS if self.options.png or o[0] != "png")
        job = ReasonJob(self.model, allow_truncated=True, min_frames=self.options.min_frames,
                        keep=True, out=str(out), outputs=outputs)
        res, _, _ = job(str(rec))
        from vrdemo.reasoner.unknown import unknown_segments
        self._unknown = unknown_segments(res, self.model.rules, model=self.model)
        plan_path = out / output_name(rec, "taskgraph", ".json")
        final = json.loads(plan_path.read_text())
        return [rec] + [out / output_name(rec, what, ending) for what, ending in outputs], final

    def _revised(self, final: dict | None) -> list[str]:
        if final is None:
            return []
        goals = {step_key(s): s["goal"] for s in final["steps"]}
        return [s["id"] for s in self._steps if goals.get(step_key(s), False) != s["goal"]]


def warm_up(model) -> None:
    """Compile and load what a session uses (numba's kernels, the plan's modules) on a shipped example's
    first seconds, nothing written: a server does this before it listens, so that its first client
    does not wait for it."""
    import gzip
    from vrdemo.sim.examples import example_path
    with gzip.open(example_path("truss_p1"), "rb") as f:
        lines = [f.readline() for _ in range(400)]
    session = LiveSession(model, SessionOptions("warm-up"))
    for raw in lines:
        session.feed(raw)
    session.close()
