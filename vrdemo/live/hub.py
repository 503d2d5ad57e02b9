"""Where a live session's events meet whoever shows them: the printer, the ``--out`` file, the browser.

A session publishes plain JSON-ready dicts (``{"event": "label", ...}``,
docs/live.md lists them); every subscriber gets each event once, in the order
published, and a subscriber that joins late first gets the history of every
session so far (so a page opened mid-demonstration shows it from its start).
Publishing is thread-safe: the TCP server's event loop, the robot's thread
and the sessions' closing threads all publish. A subscriber that does not
keep up loses nothing: its queue is unbounded, and the history is kept per
session as the events that change the picture (labels, segments, steps,
the robot's progress), not every frame.

>>> hub = Hub()
>>> hub.publish({"event": "session", "session": "s1"})
>>> sub = hub.subscribe()
>>> hub.publish({"event": "label", "session": "s1", "channel": "left", "activity": "Reach"})
>>> [e["event"] for e in (sub.get(0.1), sub.get(0.1))], sub.get(0.01)
(['session', 'label'], None)
>>> sub.close(); hub.subscribers
0
"""
from __future__ import annotations

import queue
import threading
from typing import Iterator

__all__ = ["Hub", "Subscription"]


class Subscription:
    """One subscriber's events: :meth:`get` the next, or None when none came within ``timeout``."""

    def __init__(self, hub: "Hub", backlog: list[dict]):
        self._hub = hub
        self._q: queue.SimpleQueue = queue.SimpleQueue()
        for e in backlog:
            self._q.put(e)

    def put(self, event: dict) -> None:
        self._q.put(event)

    def get(self, timeout: float | None = None) -> dict | None:
        try:
            return self._q.get(timeout=timeout)
        except queue.Empty:
            return None

    def drain(self) -> Iterator[dict]:
        """The events waiting now, without blocking."""
        while True:
            try:
                yield self._q.get_nowait()
            except queue.Empty:
                return

    def close(self) -> None:
        self._hub._drop(self)


class Hub:
    """Events of every live session, to every subscriber; the history for subscribers that come late."""

    def __init__(self):
        self._lock = threading.Lock()
        self._subs: list[Subscription] = []
        self._history: dict[str, list[dict]] = {}
        self._images: dict[str, bytes] = {}

    def publish(self, event: dict) -> None:
        """Send ``event`` (a dict with ``event`` and ``session``) to every subscriber, and keep it."""
        with self._lock:
            self._history.setdefault(str(event.get("session", "")), []).append(event)
            subs = list(self._subs)
        for s in subs:
            s.put(event)

    def subscribe(self) -> Subscription:
        """A new subscriber; its first events are every session's history so far, in order."""
        with self._lock:
            backlog = [e for events in self._history.values() for e in events]
            sub = Subscription(self, backlog)
            self._subs.append(sub)
        return sub

    def _drop(self, sub: Subscription) -> None:
        with self._lock:
            if sub in self._subs:
                self._subs.remove(sub)

    @property
    def subscribers(self) -> int:
        with self._lock:
            return len(self._subs)

    def history(self, session: str) -> list[dict]:
        """The events of one session so far."""
        with self._lock:
            return list(self._history.get(session, ()))

    def sessions(self) -> list[str]:
        with self._lock:
            return [s for s in self._history if s]

    def put_image(self, session: str, png: bytes) -> None:
        """The latest picture of a session (the robot's snapshot), PNG bytes."""
        with self._lock:
            self._images[session] = png

    def image(self, session: str) -> bytes | None:
        with self._lock:
            return self._images.get(session)
