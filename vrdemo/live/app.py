"""``vrdemo online``: live sessions from a file played at its rate or from TCP clients, and what watches them.

One orchestration for both ways in: each session is a
:class:`~vrdemo.live.session.LiveSession` whose events go to the same
sinks, whichever way its lines come:

- the caller's ``say`` (the command line prints each event as one line,
  :func:`event_line`);
- with ``out_dir``, the session's own folder: ``NAME.events.jsonl``, one
  JSON line an event, written as it happens (``tail -f`` it), and at the end
  the files ``vrdemo reason`` writes;
- with ``view``, the browser page (:mod:`.view`) through a :class:`~.hub.Hub`;
- with ``execute``, a simulated UR5 that performs each plan step once the
  person has finished it (:class:`~.follow.RobotFollower`), its report at the
  session's end.

:func:`play` feeds a recording file in this process, line by line at the
recording's rate (``speed`` times faster); :func:`listen` runs the TCP server
(:mod:`.server`, protocol in docs/live-protocol.md) until it is stopped.
"""
from __future__ import annotations

import contextlib
import json
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from vrdemo.reasoner.errors import VrdemoError
from vrdemo.reasoner.recording import RecordingError

from .hub import Hub
from .session import LiveSession, SessionOptions, SessionSummary

__all__ = ["LiveOptions", "LiveRun", "play", "listen", "event_line", "EventsFile"]


@dataclass(frozen=True)
class LiveOptions:
    """What a live run does besides recognising.

    ``out_dir``: a folder per session inside it (None: nothing written);
    ``speed``: how many times faster than the recording's rate a file is
    played (0: as fast as it is read); ``view``: ``(host, port)`` of the
    browser page (None: no page); ``token``: what a client or browser must
    give (required beyond loopback); ``execute``: the robot follows;
    ``robot_seed``: its table, as ``vrdemo execute --seed``.
    """
    out_dir: Path | None = None
    min_frames: int = 1
    speed: float = 1.0
    png: bool = True
    view: tuple[str, int] | None = None
    token: str | None = None
    execute: bool = False
    robot_seed: int = 1
    keep_view: bool = False         # a file played: the page stays up after its end, until stopped


@dataclass(frozen=True)
class LiveRun:
    """A session played: what it did, and the robot's report (with ``execute``; else None)."""
    summary: SessionSummary
    robot: object | None = None


def _t(x) -> str:
    return "" if x is None else f"{x:8.3f} s"


def event_line(event: dict) -> str | None:
    """An event as one line for a terminal (None: not worth a line, such as progress)."""
    e, s = event["event"], event.get("session", "")
    if e == "session":
        return (f"{s}: live, {len(event['hands'])} hands, {len(event['objects'])} objects at "
                f"{event['rate_hz']:g} Hz; labels final {event['lookahead_s']:.3f} s after their frame, "
                f"plan steps {event['plan_lookahead_s']:.2f} s after their end ({event.get('source', '')})")
    if e == "label":
        how = f" (by {event['refined_by']})" if event.get("refined_by") else ""
        return f"{s}: {_t(event['t'])}  {event['channel']:<5}  {event['activity'] or '-'}{how}"
    if e == "segment":
        objs = ", ".join(o for o in (event.get("object_in_hand"), event.get("object_acted_on")) if o)
        return (f"{s}: {_t(event['t_end'])}  segment {event['channel']} {event['activity'] or '-'} "
                f"{event['t_start']:.3f}-{event['t_end']:.3f} s{' ' + objs if objs else ''}")
    if e == "step":
        needs = f" after {', '.join(event['needs'])}" if event["needs"] else ""
        return (f"{s}: {_t(event['t_end'])}  step {event['id']} {event['activity']} "
                f"{', '.join(event['objects']) or '-'} ({', '.join(event['hands'])}){needs}")
    if e == "robot":
        if event.get("status") == "finished":
            return f"{s}: robot finished: {'ok' if event.get('ok') else 'FAILED'}"
        delay = (f", {event['delay_s']:.3f} s after the person" if event.get("delay_s") is not None
                 and event.get("status") == "started" else "")
        return f"{s}: robot {event['status']} {event.get('step')}{delay}"
    if e == "unknown":
        what = (f"{event['effect']['effect']}({', '.join(event['effect']['objects'])})" if event.get("effect")
                else ", ".join(f"{k} {v}" for k, v in (event.get("pattern") or {}).items()))
        return (f"{s}: {_t(event['t_end'])}  unknown {event['channel']} {event['t_start']:.3f}-{event['t_end']:.3f} s: "
                f"{what} (vrdemo learn {s}.jsonl)")
    if e == "revised":
        return f"{s}: the final plan differs from steps said live: {', '.join(event['steps'])}"
    if e == "end":
        why = f" ({event['reason']})" if event.get("reason") else ""
        return f"{s}: ended{why}: {event['frames']} frames"
    return None


class EventsFile:
    """Each session's events as JSON lines in its folder, ``NAME.events.jsonl``, flushed line by line."""

    def __init__(self, out_dir: Path):
        self.out_dir = Path(out_dir)
        self._files: dict = {}
        self._lock = threading.Lock()

    def __call__(self, event: dict) -> None:
        s = str(event.get("session", ""))
        with self._lock:
            f = self._files.get(s)
            if f is None:
                folder = self.out_dir / s
                folder.mkdir(parents=True, exist_ok=True)
                f = self._files[s] = open(folder / f"{s}.events.jsonl", "a", encoding="utf-8")
            f.write(json.dumps(event, separators=(",", ":")) + "\n")
            f.flush()
            if event["event"] == "end":
                f.close()
                del self._files[s]

    def close(self) -> None:
        with self._lock:
            for f in self._files.values():
                f.close()
            self._files.clear()


class _Followed:
    """A session whose plan steps a robot performs as they become final; its report at the end."""

    def __init__(self, model, options: SessionOptions, publish, hub: Hub | None, robot_seed: int, say):
        from .follow import FollowOptions, RobotFollower
        self._say = say
        self.follower = RobotFollower(model.rules, FollowOptions(robot_seed=robot_seed), publish=publish,
                                      session=options.name, snapshot=hub.put_image if hub else None)
        self.session = LiveSession(model, options, publish, on_steps=self.follower.offer)
        self.report = None

    def __getattr__(self, name):                 # header, frames, lookahead_s, feed, feed_lines
        return getattr(self.session, name)

    def close(self, reason: str | None = None) -> SessionSummary:
        return self.session.close(reason, then=self._finish)

    def _finish(self, summary: SessionSummary) -> None:
        """The demonstration has ended: the robot performs what is left and is judged."""
        if self.report is not None:
            return
        if summary.live_plan is None:
            self.follower.close()
            self._say(f"{summary.name}: the robot did nothing: no plan step ({summary.reason or 'no frames'})")
            return
        recording = str(summary.files[0]) if summary.files else None   # the steps as said live, their ids
        self.report = self.follower.finish(summary.live_plan, recording=recording)
        self._say(f"{summary.name}: the robot's run:\n{self.report.to_text()}")


def _sinks(options: LiveOptions, say: Callable[[str], None], stack: contextlib.ExitStack):
    """The publish callable every session's events go to, and the hub of the page (or None)."""
    targets = []
    hub = None
    if options.view is not None:
        from .view import LiveView, ViewOptions
        hub = Hub()
        host, port = options.view
        view = stack.enter_context(LiveView(hub, ViewOptions(host=host, port=port, token=options.token)))
        say(f"live view: {view.url} (the token, if one is needed, as ?token=...)" if options.token
            else f"live view: {view.url}")
        targets.append(hub.publish)
    if options.out_dir is not None:
        events = EventsFile(options.out_dir)
        stack.callback(events.close)
        targets.append(events)

    def shown(event: dict) -> None:
        line = event_line(event)
        if line is not None:
            say(line)
    targets.append(shown)

    def publish(event: dict) -> None:
        for f in targets:
            f(event)
    return publish, hub


def _factory(model, options: LiveOptions, hub, say):
    """``(SessionOptions, publish) -> session``: followed by the robot with ``execute``."""
    def make(session_options: SessionOptions, publish):
        if options.execute:
            return _Followed(model, session_options, publish, hub, options.robot_seed, say)
        return LiveSession(model, session_options, publish)
    return make


def play(model, path, name: str, options: LiveOptions, say: Callable[[str], None],
         stop: threading.Event | None = None) -> LiveRun:
    """A recording file played into one live session in this process, at its rate times ``speed``.

    Lines due at once are fed together. Raises the recording's
    :class:`~vrdemo.reasoner.recording.RecordingError` after the session has
    written what came before the bad line.
    """
    from .client import pace, recording_lines
    with contextlib.ExitStack() as stack:
        publish, hub = _sinks(options, say, stack)
        folder = Path(options.out_dir) / name if options.out_dir is not None else None
        session = _factory(model, options, hub, say)(
            SessionOptions(name, folder, options.min_frames, f"file {Path(str(path)).name}", options.png), publish)
        started = time.perf_counter()
        batch: list = []
        try:
            for due, line in pace(recording_lines(path), options.speed):
                if stop is not None and stop.is_set():
                    break
                wait = started + due - time.perf_counter()
                if wait > 0:
                    if batch:
                        session.feed_lines(batch)
                        batch = []
                    time.sleep(wait)
                batch.append(line)
                if len(batch) >= 256:
                    session.feed_lines(batch)
                    batch = []
            if batch:
                session.feed_lines(batch)
            if session.header is None and not (stop is not None and stop.is_set()):
                raise RecordingError(str(path), None, None, "empty file: no header line (a recording is JSON "
                                     "lines, a header first; docs/recording-format.md)")
        except VrdemoError as e:
            session.close(str(e))
            raise
        except BaseException:
            session.close("stopped")
            raise
        summary = session.close("stopped" if stop is not None and stop.is_set() else None)
        if options.view is not None and options.keep_view:
            say("the recording has ended; the page stays up until Ctrl-C")
            _wait(stop)
        return LiveRun(summary, getattr(session, "report", None))


def _wait(stop: threading.Event | None) -> None:
    """Until ``stop`` is set, or Ctrl-C (SIGINT) or SIGTERM."""
    import signal
    stop = stop or threading.Event()
    old = signal.getsignal(signal.SIGTERM) if threading.current_thread() is threading.main_thread() else None
    if old is not None:
        signal.signal(signal.SIGTERM, lambda *_: stop.set())
    try:
        while not stop.wait(0.2):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


def listen(model, host: str, port: int, options: LiveOptions, say: Callable[[str], None],
           stop: threading.Event | None = None, ready: Callable[[str, int], None] | None = None) -> list:
    """The TCP server until ``stop``, SIGINT or SIGTERM: every client's session, with the same sinks."""
    import asyncio

    from .server import LiveServer, ServerOptions
    from .session import warm_up
    with contextlib.ExitStack() as stack:
        publish, hub = _sinks(options, say, stack)
        server = LiveServer(model, ServerOptions(host=host, port=port, out_dir=options.out_dir, token=options.token,
                                                 min_frames=options.min_frames, png=options.png),
                            publish=publish, log=say, session_factory=_factory(model, options, hub, say))

        warm_up(model)                            # the first client does not wait for the compiler

        def listening(h, p):
            say(f"listening on {h}:{p} (recordings as JSON lines, docs/live-protocol.md)")
            if ready is not None:
                ready(h, p)
        return asyncio.run(server.run(stop, listening))
