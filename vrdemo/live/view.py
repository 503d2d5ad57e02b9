"""A live view of the sessions in a browser: timelines, labels, segments, the plan and the robot, pushed as they happen.

The view is a small HTTP server (the standard library's
:class:`~http.server.ThreadingHTTPServer`, no dependency) in front of a
:class:`~vrdemo.live.hub.Hub`. The page subscribes once with an
``EventSource`` and the server pushes every event of the hub to it, so the
page never polls and a page opened late still shows each session from its
start (the hub gives a late subscriber the history first).

Routes:

``GET /``
    the page (``page.html`` beside this module, with ``page.js`` and ``page.css``).
``GET /events``
    Server-Sent Events (``text/event-stream``). Each connection first gets
    ``event: reset`` (the page forgets what it drew, so a reconnection does not
    draw the history twice), then one ``data: <json>`` message a hub event,
    history first, then live; a comment line (``: keep-alive``) every
    ``keepalive_s`` seconds when nothing happens, so proxies and browsers keep
    the connection open.
``GET /snapshot/<session>.png``
    the latest image of a known session (:meth:`Hub.image`), 404 when there is
    none; the name is looked up among the hub's sessions, never used as a path.

Who may look: by default the view listens on loopback only, and then checks
the ``Host`` header is a loopback name (a page on another site cannot reach
it through DNS rebinding). Listening on any other address needs a token
(:class:`ViewError` otherwise, before anything is bound): every request must
then carry it, as ``?token=`` on the first load (the answer sets an
HttpOnly, SameSite=Strict cookie, and the page takes the query out of the
address bar so the token does not stay there), then as that cookie (which
holds a digest of the token, not the token). The first load is answered
directly, not redirected: a browser sends no Strict cookie along a redirect
that began on another site (a link in a chat), so a redirect would lock out
the person the link was sent to. A request without it gets ``403`` and a
one-line body. The token is never written to the log (request lines are
logged without their query), nor into the page, its script or the events.

Use it blocking, as the command line does::

    serve_view(hub, ViewOptions(port=8765), stop=stop_event,
               ready=lambda host, port: print(f"view on http://{host}:{port}/"))

or in the background (tests, a notebook)::

    view = LiveView(hub, ViewOptions()).start()   # port 0: a free one, in view.port
    ...
    view.stop()

The page's elements a test (or a person with the inspector) can read. ``S``
stands for the session's name, as it is, and ``C`` for a channel: each hand's
name (``left``, ``right``) and ``both`` for the two-hand channel.

``#connection``
    ``data-state``: ``connecting``, ``open`` or ``closed``.
``section#session-S``
    one session (``data-session="S"``, ``data-state="live"|"ended"``); the
    newest session on top.
``#S-state``, ``#S-reason``, ``#S-source``, ``#S-progress``
    live or ended (``data-state``); why it ended (text, empty when it ended
    normally); where its frames come from; frames and seconds so far
    (``data-frames``, ``data-t``).
``#S-C-label``
    the channel's current label: text, and ``data-activity`` (empty string
    when the channel has no activity), ``data-t`` (when it began),
    ``data-frame``, ``data-refined-by``.
``#S-C-segment``
    the channel's last finished segment: text, and ``data-activity``,
    ``data-start``, ``data-end``, ``data-object-in-hand``, ``data-object-acted-on``.
``canvas#S-timeline``
    the bars; ``data-runs`` the number of label runs drawn, ``data-t-end``
    the time (s) the axis reaches.
``#S-legend``
    one ``span.legend-item`` a drawn activity, with ``data-activity``.
``table#S-plan``
    the plan so far; each step a row ``tr#S-step-ID`` with ``data-step``,
    ``data-activity``, ``data-needs`` (ids, space-separated) and
    ``data-robot`` (the robot's status for it: empty, ``started``, ``done``,
    ``failed``), ``data-revised="1"`` once a ``revised`` event says the
    final plan does not have it; the cell ``.robot`` shows the robot's status and delay.
``#S-robot``
    the robot's last event as text (``data-step``, ``data-status``).
``img#S-snapshot``
    the robot's snapshot, reloaded on every robot event (hidden until one).
``#S-files``
    the files the session wrote, once it ended.
"""
from __future__ import annotations

import hashlib
import hmac
import ipaddress
import json
import math
import socket
import threading
import time
from dataclasses import dataclass
from http import HTTPStatus
from http.cookies import CookieError, SimpleCookie
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Callable
from urllib.parse import parse_qs, unquote, urlsplit

from vrdemo.reasoner.errors import VrdemoError

from .hub import Hub

__all__ = ["ViewOptions", "ViewError", "LiveView", "serve_view", "is_loopback"]

#: the files of the page, served at ``/`` and ``/<name>``, with their content types
PAGE_FILES = {"page.html": "text/html; charset=utf-8", "page.js": "text/javascript; charset=utf-8",
              "page.css": "text/css; charset=utf-8"}
#: the page loads nothing from elsewhere: no CDN, no font, no frame
CONTENT_SECURITY_POLICY = ("default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self'; "
                           "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'")
FORBIDDEN_BODY = b"403 forbidden: this view needs its token (open the address it printed, with ?token=...)\n"
BAD_HOST_BODY = b"403 forbidden: this view answers to a loopback host name only (localhost, 127.0.0.1, [::1])\n"


class ViewError(VrdemoError, ValueError):
    """The view cannot start as asked (a non-loopback address without a token): the command line's one-line error."""


@dataclass(frozen=True)
class ViewOptions:
    """Where the view listens and who may look.

    ``port`` 0 takes a free port (the server's ``port`` tells which).
    ``token`` is required when ``host`` is not a loopback address.
    ``keepalive_s`` is how often an idle event stream gets a comment line.
    ``log`` receives one line per request (its path without the query, the
    status); None logs nothing.
    """
    host: str = "127.0.0.1"
    port: int = 0
    token: str | None = None
    keepalive_s: float = 15.0
    log: Callable[[str], None] | None = None


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine only: ``localhost`` or a loopback IP (``""`` and ``0.0.0.0`` do not).

    >>> [is_loopback(h) for h in ("127.0.0.1", "::1", "localhost", "0.0.0.0", "", "192.168.1.5")]
    [True, True, True, False, False, False]
    """
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def check_options(options: ViewOptions) -> None:
    """Refuse to serve beyond this machine without a token: the events show what a person does."""
    if not is_loopback(options.host) and not options.token:
        raise ViewError(f"the live view on {options.host!r} (not loopback) needs a token: "
                        "anyone who reaches that address would see the sessions; give one, "
                        "or listen on 127.0.0.1")


def event_json(event: dict) -> str:
    """One event as JSON a browser can parse: NaN and infinities become null, numpy values plain numbers."""
    try:
        return json.dumps(event, allow_nan=False, separators=(",", ":"), default=_plain)
    except ValueError:
        return json.dumps(_finite(event), allow_nan=False, separators=(",", ":"), default=_plain)


def _plain(value):
    """numpy scalars and arrays (``.tolist()``), sets and tuples as lists; anything else as its text."""
    if hasattr(value, "tolist"):
        return _finite(value.tolist())
    if isinstance(value, (set, frozenset)):
        return sorted(value, key=str)
    return str(value)


def _finite(value):
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def cookie_value(token: str) -> str:
    """What the cookie holds: a digest of the token, not the token (cookie-safe, and no copy of it in the browser)."""
    return hashlib.sha256(b"vrdemo-live-view\0" + token.encode("utf-8")).hexdigest()


def read_page_files() -> dict[str, bytes]:
    """The page's files, read once when the view starts (a missing file fails then, not on the first visit)."""
    here = resources.files(__package__)
    return {name: (here / name).read_bytes() for name in PAGE_FILES}


class _Server(ThreadingHTTPServer):
    """The HTTP server, holding what the handlers share: the hub, the options, the page, the stop flag."""
    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, hub: Hub, options: ViewOptions, page: dict[str, bytes]):
        self.address_family = socket.AF_INET6 if ":" in options.host else socket.AF_INET
        self.hub = hub
        self.options = options
        self.page = page
        self.stopping = threading.Event()
        self.cookie_name = "vrdemo_view"
        super().__init__((options.host.strip("[]"), options.port), _Handler)
        # two views on one machine (other ports) share cookies by host: each its own name
        self.cookie_name = f"vrdemo_view_{self.server_address[1]}"


class _Handler(BaseHTTPRequestHandler):
    """One request: the page, the event stream or a snapshot; the token and the Host checked first."""
    server: _Server
    server_version = "vrdemo-live-view"
    sys_version = ""
    _cookie_to_set = ""

    def do_GET(self) -> None:
        url = urlsplit(self.path)
        if not self._allowed(url):
            return
        if url.path == "/":
            self._send_file("page.html")
        elif url.path.lstrip("/") in PAGE_FILES:
            self._send_file(url.path.lstrip("/"))
        elif url.path == "/favicon.ico":
            self._send_text(HTTPStatus.NO_CONTENT, b"")     # no icon: said, so the browser does not log a 404
        elif url.path == "/events":
            self._stream_events()
        elif url.path.startswith("/snapshot/") and url.path.endswith(".png"):
            self._send_snapshot(unquote(url.path[len("/snapshot/"):-len(".png")]))
        else:
            self._send_text(HTTPStatus.NOT_FOUND, b"404 not found\n")

    # -- who may look --------------------------------------------------------------------------

    def _allowed(self, url) -> bool:
        """Whether this request may be answered (a right token is kept as a cookie); answers 403 if not."""
        token = self.server.options.token
        if not token:
            if self._host_is_loopback():
                return True
            self._send_text(HTTPStatus.FORBIDDEN, BAD_HOST_BODY)
            return False
        given = parse_qs(url.query).get("token", [None])[0]
        if given is not None and hmac.compare_digest(given.encode(), token.encode()):
            self._cookie_to_set = cookie_value(token)
            return True
        if hmac.compare_digest(self._cookie_value().encode(), cookie_value(token).encode()):
            return True
        self._send_text(HTTPStatus.FORBIDDEN, FORBIDDEN_BODY)
        return False

    def _host_is_loopback(self) -> bool:
        host = (self.headers.get("Host") or "").strip()
        if host.startswith("["):
            name = host[1:host.find("]")] if "]" in host else host
        else:
            name = host.rsplit(":", 1)[0]
        return is_loopback(name)

    def _cookie_value(self) -> str:
        try:
            jar = SimpleCookie(self.headers.get("Cookie") or "")
        except CookieError:
            return ""
        morsel = jar.get(self.server.cookie_name)
        return morsel.value if morsel is not None else ""

    # -- answers -------------------------------------------------------------------------------

    def _send(self, status: HTTPStatus, content_type: str, body: bytes) -> None:
        """One whole answer: never cached, with the headers every answer has."""
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self._security_headers()
        self.end_headers()
        self.wfile.write(body)

    def _send_file(self, name: str) -> None:
        self._send(HTTPStatus.OK, PAGE_FILES[name], self.server.page[name])

    def _send_snapshot(self, session: str) -> None:
        """The session's latest image; the name must be one of the hub's sessions (never a path)."""
        hub = self.server.hub
        png = hub.image(session) if session in hub.sessions() else None
        if png is None:
            self._send_text(HTTPStatus.NOT_FOUND, b"404 no snapshot for that session\n")
            return
        self._send(HTTPStatus.OK, "image/png", png)

    def _send_text(self, status: HTTPStatus, body: bytes) -> None:
        self._send(status, "text/plain; charset=utf-8", body)

    def _security_headers(self) -> None:
        """The headers of every answer: nothing loaded from elsewhere; the cookie, when the token came in the query."""
        if self._cookie_to_set:
            self.send_header("Set-Cookie", f"{self.server.cookie_name}={self._cookie_to_set}; "
                                           "Path=/; HttpOnly; SameSite=Strict")
        self.send_header("Content-Security-Policy", CONTENT_SECURITY_POLICY)
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Referrer-Policy", "no-referrer")

    def _stream_events(self) -> None:
        """Every hub event, history first, as Server-Sent Events, until the client goes or the view stops."""
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream; charset=utf-8")
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Accel-Buffering", "no")
        self._security_headers()
        self.end_headers()
        self.close_connection = True
        sub = self.server.hub.subscribe()
        keepalive = self.server.options.keepalive_s
        try:
            self._write("retry: 2000\nevent: reset\ndata: {}\n\n")
            last = time.monotonic()
            while not self.server.stopping.is_set():
                event = sub.get(timeout=min(0.25, keepalive))
                if event is not None:
                    lines = [event] + list(sub.drain())
                    self._write("".join(f"data: {event_json(e)}\n\n" for e in lines))
                    last = time.monotonic()
                elif time.monotonic() - last >= keepalive:
                    self._write(": keep-alive\n\n")
                    last = time.monotonic()
        except (BrokenPipeError, ConnectionResetError, ConnectionAbortedError, TimeoutError):
            pass            # the page went away: nothing to tell
        finally:
            sub.close()

    def _write(self, text: str) -> None:
        self.wfile.write(text.encode("utf-8"))
        self.wfile.flush()

    # -- the log, without the token -----------------------------------------------------------

    def log_request(self, code="-", size="-") -> None:
        log = self.server.options.log
        if log is not None:
            path = urlsplit(self.path).path if hasattr(self, "path") else "-"
            code = getattr(code, "value", code)
            log(f"view: {self.address_string()} {self.command} {path} {code}")

    def log_error(self, format: str, *args) -> None:
        """The standard errors (a bad request line) would quote the request, token and all: not logged."""
        log = self.server.options.log
        if log is not None:
            log(f"view: {self.address_string()} error {args[0] if args else ''}")

    def log_message(self, format: str, *args) -> None:
        pass


class LiveView:
    """The view's server in a background thread: :meth:`start`, then ``port`` and ``url``; :meth:`stop`.

    The server is bound in :meth:`start` (its ``port`` is known when it
    returns); :class:`ViewError` if the options are refused.
    """

    def __init__(self, hub: Hub, options: ViewOptions = ViewOptions()):
        check_options(options)
        self.hub = hub
        self.options = options
        self._page = read_page_files()
        self._server: _Server | None = None
        self._thread: threading.Thread | None = None

    def start(self) -> "LiveView":
        self._server = _Server(self.hub, self.options, self._page)
        self._thread = threading.Thread(target=self._server.serve_forever, kwargs={"poll_interval": 0.2},
                                        name="vrdemo-live-view", daemon=True)
        self._thread.start()
        return self

    @property
    def host(self) -> str:
        return self.options.host

    @property
    def port(self) -> int:
        if self._server is None:
            raise RuntimeError("the view is not started")
        return self._server.server_address[1]

    @property
    def url(self) -> str:
        """The page's address, without the token (say it apart, or add ``?token=``)."""
        host = f"[{self.host.strip('[]')}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    def stop(self) -> None:
        """Close every event stream, stop serving and release the port."""
        if self._server is None:
            return
        self._server.stopping.set()
        self._server.shutdown()
        self._server.server_close()
        if self._thread is not None:
            self._thread.join(timeout=5)
        self._server = None

    def __enter__(self) -> "LiveView":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def serve_view(hub: Hub, options: ViewOptions = ViewOptions(), stop: threading.Event | None = None,
               ready: Callable[[str, int], None] | None = None) -> None:
    """Serve the view until ``stop`` is set (forever without one); ``ready(host, port)`` once it listens.

    Blocking: the command line runs it in a thread of its own beside the
    sessions. :class:`ViewError` before binding if the options are refused.
    """
    view = LiveView(hub, options).start()
    try:
        if ready is not None:
            ready(options.host, view.port)
        (stop or threading.Event()).wait()
    finally:
        view.stop()
