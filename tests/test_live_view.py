"""The live view, in a real browser (headless Chromium): a real recording's session drawn as its events are pushed.

A person watches this page while demonstrating, so the checks are the
page's, read from its DOM (the ids listed in :mod:`vrdemo.live.view`): the
last label of each channel is the batch pipeline's, events published after
the page loaded appear without a reload, the plan's steps and the robot's
progress and picture show, and a token keeps out whoever does not have it
without ever being written into the page. The browser tests skip only when
Chromium, its driver or selenium is missing; the server's own rules
(tokens, paths, the stream's format) are checked without a browser.
"""
from __future__ import annotations

import gzip
import http.client
import secrets
import shutil
import struct
import threading
import time
import urllib.error
import urllib.request
import zlib
from pathlib import Path
from types import SimpleNamespace

import pytest

from vrdemo.live.hub import Hub
from vrdemo.live.view import PAGE_FILES, LiveView, ViewError, ViewOptions, read_page_files, serve_view

ROOT = Path(__file__).resolve().parent.parent
RECORDING = ROOT / "sim" / "examples" / "truss_p1.jsonl.gz"
SESSION = "truss_p1"
CHANNELS = ("left", "right", "both")
CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
SCREENSHOT = "/tmp/live_view.png"
WAIT_S = 15


def png(width: int, height: int, rgb: tuple[int, int, int]) -> bytes:
    """A plain PNG of one colour (the robot's snapshot stand-in), made with zlib alone."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    rows = b"".join(b"\0" + bytes(rgb) * width for _ in range(height))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def get(url: str, headers: dict | None = None) -> tuple[int, bytes, http.client.HTTPMessage]:
    """Status, body and headers of a GET, errors included (a 403 is an answer here, not a failure)."""
    try:
        with urllib.request.urlopen(urllib.request.Request(url, headers=headers or {}), timeout=5) as r:
            return r.status, r.read(), r.headers
    except urllib.error.HTTPError as e:
        return e.code, e.read(), e.headers


def sse_lines(url: str, count: int, headers: dict | None = None) -> list[str]:
    """The first ``count`` lines of an event stream."""
    with urllib.request.urlopen(urllib.request.Request(url, headers=headers or {}), timeout=5) as r:
        assert r.headers["Content-Type"].startswith("text/event-stream")
        return [r.readline().decode().rstrip("\n") for _ in range(count)]


# ---- the browser ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def browser():
    """Headless Chromium through Debian's chromedriver (nothing downloaded); skipped when one is missing."""
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (pip install selenium)")
    for exe in (CHROMIUM, CHROMEDRIVER):
        if not Path(exe).exists() or not shutil.which(exe):
            pytest.skip(f"{exe} is missing (apt-get install chromium chromium-driver)")
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    yield driver
    driver.quit()


def wait_for(driver, condition, what: str):
    """``condition(driver)`` once it is true (the page's own pace: events arrive pushed)."""
    from selenium.webdriver.support.ui import WebDriverWait
    return WebDriverWait(driver, WAIT_S, poll_frequency=0.05).until(lambda d: condition(d), message=what)


def by_id(driver, element_id: str):
    from selenium.webdriver.common.by import By
    found = driver.find_elements(By.ID, element_id)
    return found[0] if found else None


def attr(driver, element_id: str, name: str) -> str | None:
    e = by_id(driver, element_id)
    return e.get_attribute(name) if e is not None else None


def page_label(driver, channel: str) -> str | None:
    """The label the page shows for a channel now: its name, or None (the page's empty ``data-activity``)."""
    value = attr(driver, f"{SESSION}-{channel}-label", "data-activity")
    return value or None


def open_page(driver, url: str) -> None:
    driver.get(url)
    wait_for(driver, lambda d: attr(d, "connection", "data-state") == "open", "the page's event stream opened")


def severe_logs(driver) -> list[str]:
    return [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]


# ---- a real session, played while the page is open -----------------------------------------------

@pytest.fixture(scope="module")
def model():
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.reasoner.tree import load_model
    return load_model(None, load_rules())


@pytest.fixture(scope="module")
def batch_last_labels(model) -> dict:
    """Each channel's last label as the batch pipeline finds it: what the page must end on."""
    from vrdemo.reasoner.pipeline import reason
    result = reason(RECORDING, model)
    return {ch: result.labels(ch)[-1] for ch in CHANNELS}


@pytest.fixture(scope="module")
def played(browser, model):
    """The view on a fresh hub, the page opened on it, then truss_p1 fed line by line to a live session.

    Halfway through, what the page shows is noted (it must already show the
    session, live, without a reload: the events were pushed).
    """
    from vrdemo.live.session import LiveSession, SessionOptions
    hub, events = Hub(), []

    def publish(event: dict) -> None:
        events.append(event)
        hub.publish(event)

    view = LiveView(hub, ViewOptions()).start()
    open_page(browser, view.url)
    empty_before = by_id(browser, "empty") is not None and by_id(browser, f"session-{SESSION}") is None
    with gzip.open(RECORDING, "rb") as f:
        lines = f.readlines()
    session = LiveSession(model, SessionOptions(SESSION, out_dir=None), publish=publish)
    for line in lines[:len(lines) // 2]:
        session.feed(line)
    fed = sum(1 for e in events if e["event"] == "label")
    wait_for(browser, lambda d: int(attr(d, f"{SESSION}-timeline", "data-runs") or 0) == fed,
             "the labels published halfway through, drawn")
    halfway = SimpleNamespace(state=attr(browser, f"session-{SESSION}", "data-state"),
                              runs=int(attr(browser, f"{SESSION}-timeline", "data-runs")),
                              t_end=float(attr(browser, f"{SESSION}-timeline", "data-t-end")))
    for line in lines[len(lines) // 2:]:
        session.feed(line)
    session.close()
    wait_for(browser, lambda d: attr(d, f"session-{SESSION}", "data-state") == "ended", "the session's end shown")
    yield SimpleNamespace(hub=hub, view=view, events=events, halfway=halfway, empty_before=empty_before)
    view.stop()


def test_the_page_shows_the_session_pushed_as_it_happens(played, browser):
    assert played.empty_before, "the page opened before the session showed no session"
    assert played.halfway.state == "live"
    assert played.halfway.runs > 0
    labels = sum(1 for e in played.events if e["event"] == "label")
    wait_for(browser, lambda d: int(attr(d, f"{SESSION}-timeline", "data-runs")) == labels, "every label drawn")
    assert labels > played.halfway.runs
    assert float(attr(browser, f"{SESSION}-timeline", "data-t-end")) > played.halfway.t_end
    assert attr(browser, f"{SESSION}-state", "data-state") == "ended"
    assert by_id(browser, f"{SESSION}-reason").text == ""
    end = [e for e in played.events if e["event"] == "end"][-1]
    assert attr(browser, f"{SESSION}-progress", "data-frames") == str(end["frames"])


def test_the_last_label_of_each_channel_is_the_batch_pipelines(played, browser, batch_last_labels):
    shown = {ch: page_label(browser, ch) for ch in CHANNELS}
    assert shown == batch_last_labels
    published = {e["channel"]: e["activity"] for e in played.events if e["event"] == "label"}
    assert shown == published


def test_each_channels_last_segment_and_the_legend(played, browser, model):
    last = {e["channel"]: e for e in played.events if e["event"] == "segment"}
    for ch, seg in last.items():
        cell = by_id(browser, f"{SESSION}-{ch}-segment")
        assert (cell.get_attribute("data-activity"), cell.get_attribute("data-end")) == (seg["activity"], str(seg["end"]))
    from selenium.webdriver.common.by import By
    legend = [e.get_attribute("data-activity")
              for e in by_id(browser, f"{SESSION}-legend").find_elements(By.CSS_SELECTOR, ".legend-item")]
    drawn = {e["activity"] for e in played.events if e["event"] == "label" and e["activity"]}
    assert set(legend) == drawn and drawn <= set(model.classes)


def test_the_plan_steps_appear_with_their_needs(played, browser):
    steps = [e for e in played.events if e["event"] == "step"]
    assert steps, "the session published no step"
    from selenium.webdriver.common.by import By
    rows = by_id(browser, f"{SESSION}-plan").find_elements(By.CSS_SELECTOR, "tbody tr")
    assert [r.get_attribute("data-step") for r in rows] == [s["id"] for s in steps]
    for step in steps:
        row = by_id(browser, f"{SESSION}-step-{step['id']}")
        assert row.get_attribute("data-activity") == step["activity"]
        assert row.get_attribute("data-needs") == " ".join(step["needs"])
        assert all(o in row.text for o in step["objects"])


def test_robot_events_show_progress_and_reload_the_snapshot(played, browser):
    steps = [e["id"] for e in played.events if e["event"] == "step"][:2]
    snapshot = f"{SESSION}-snapshot"
    assert by_id(browser, snapshot).get_attribute("hidden") is not None, "no picture before the robot's first event"
    for (step, status, size) in ((steps[0], "done", (320, 200)), (steps[1], "started", (160, 100))):
        played.hub.put_image(SESSION, png(*size, (70, 130, 200)))
        played.hub.publish({"event": "robot", "session": SESSION, "wall": time.time(), "step": step,
                            "status": status, "delay_s": 0.03, "detail": f"{status} {step}"})
        wait_for(browser, lambda d: attr(d, f"{SESSION}-step-{step}", "data-robot") == status, f"{step} {status}")
        wait_for(browser, lambda d: d.execute_script(
            "const i = document.getElementById(arguments[0]); return i.complete ? i.naturalWidth : 0;",
            snapshot) == size[0], f"the {size[0]}-pixel snapshot loaded")
    assert attr(browser, f"{SESSION}-robot", "data-status") == "started"
    assert attr(browser, f"{SESSION}-step-{steps[0]}", "data-robot") == "done"


def test_a_page_opened_late_gets_the_whole_history(played, browser, batch_last_labels):
    open_page(browser, played.view.url)
    labels = sum(1 for e in played.events if e["event"] == "label")
    wait_for(browser, lambda d: attr(d, f"session-{SESSION}", "data-state") == "ended", "the replayed end")
    assert int(attr(browser, f"{SESSION}-timeline", "data-runs")) == labels
    assert {ch: page_label(browser, ch) for ch in CHANNELS} == batch_last_labels
    assert severe_logs(browser) == []


def test_screenshot_a_person_can_read(played, browser):
    """The whole page as a person sees it, saved for a look (the report says what it showed)."""
    wait_for(browser, lambda d: attr(d, f"session-{SESSION}", "data-state") == "ended", "the session shown")
    height = browser.execute_script("return document.documentElement.scrollHeight")
    browser.set_window_size(1400, min(max(int(height) + 140, 800), 4000))
    time.sleep(0.3)             # the timeline is redrawn on the next frame after the resize
    assert browser.save_screenshot(SCREENSHOT)
    assert Path(SCREENSHOT).stat().st_size > 10_000
    browser.set_window_size(1400, 1000)


# ---- the token -----------------------------------------------------------------------------------

@pytest.fixture
def guarded():
    """A view that needs a token, its log kept, one session published."""
    hub, log, token = Hub(), [], secrets.token_urlsafe(24)
    hub.publish({"event": "session", "session": "guarded", "wall": time.time(), "hands": ["left", "right"],
                 "objects": [], "rate_hz": 90.0, "lookahead_s": 0.5, "source": "test"})
    view = LiveView(hub, ViewOptions(token=token, log=log.append)).start()
    yield SimpleNamespace(hub=hub, view=view, token=token, log=log)
    view.stop()


def test_without_the_token_every_route_is_refused_with_one_line(guarded):
    for path in ("", "events", "page.js", "snapshot/guarded.png", f"?token={guarded.token}x"):
        status, body, _ = get(guarded.view.url + path)
        assert status == 403, path
        assert body.count(b"\n") == 1 and body.startswith(b"403"), body


def test_with_the_token_the_page_works_and_never_holds_it(guarded, browser):
    from selenium.webdriver.common.by import By
    browser.get(guarded.view.url)
    assert browser.find_element(By.TAG_NAME, "body").text.startswith("403 forbidden")
    open_page(browser, f"{guarded.view.url}?token={guarded.token}")
    assert guarded.token not in browser.current_url, "the token left in the address bar"
    wait_for(browser, lambda d: by_id(d, "session-guarded") is not None, "the session's history, through the cookie")
    guarded.hub.publish({"event": "label", "session": "guarded", "wall": time.time(), "channel": "left",
                         "activity": "Reach", "t": 1.0, "frame": 90, "line": 92, "refined_by": None})
    wait_for(browser, lambda d: attr(d, "guarded-left-label", "data-activity") == "Reach", "a label pushed")
    cookie = next(c for c in browser.get_cookies() if c["name"].startswith("vrdemo_view"))
    assert cookie["httpOnly"] and cookie["sameSite"] == "Strict" and cookie["value"] != guarded.token
    browser.refresh()           # the cookie alone lets the page back in
    wait_for(browser, lambda d: attr(d, "guarded-left-label", "data-activity") == "Reach", "the page after a reload")
    assert guarded.token not in browser.page_source
    served = b"".join(get(f"{guarded.view.url}{name}?token={guarded.token}")[1] for name in PAGE_FILES)
    assert guarded.token.encode() not in served
    assert guarded.log and not any(guarded.token in line for line in guarded.log)
    browser.delete_all_cookies()


def test_a_cookie_from_the_query_lets_the_stream_in(guarded):
    status, _, headers = get(f"{guarded.view.url}?token={guarded.token}")
    cookie = headers["Set-Cookie"].split(";")[0]
    assert status == 200 and "HttpOnly" in headers["Set-Cookie"] and "SameSite=Strict" in headers["Set-Cookie"]
    assert guarded.token not in cookie
    lines = sse_lines(guarded.view.url + "events", 6, {"Cookie": cookie})
    assert lines[:4] == ["retry: 2000", "event: reset", "data: {}", ""]
    assert lines[4].startswith('data: {"event":"session","session":"guarded"') and guarded.token not in lines[4]


# ---- the server's rules, no browser needed -------------------------------------------------------

def test_beyond_loopback_a_token_is_required():
    with pytest.raises(ViewError, match="needs a token"):
        LiveView(Hub(), ViewOptions(host="0.0.0.0"))
    with pytest.raises(ViewError):
        serve_view(Hub(), ViewOptions(host="", port=0))
    LiveView(Hub(), ViewOptions(host="0.0.0.0", token="t"))      # refused only without a token; not started


def test_snapshots_only_of_known_sessions_never_paths():
    hub = Hub()
    hub.publish({"event": "session", "session": "a b", "wall": 0.0})
    with LiveView(hub) as view:
        assert get(view.url + "snapshot/a%20b.png")[0] == 404          # known, but no image yet
        hub.put_image("a b", png(4, 3, (1, 2, 3)))
        status, body, headers = get(view.url + "snapshot/a%20b.png")
        assert (status, headers["Content-Type"], body[:8]) == (200, "image/png", b"\x89PNG\r\n\x1a\n")
        hub.put_image("../view", b"not for you")                      # an image of no session
        for path in ("snapshot/..%2Fview.png", "snapshot/../view.png", "snapshot/nobody.png", "view.py"):
            assert get(view.url + path)[0] == 404, path


def test_loopback_without_a_token_answers_only_to_loopback_host_names():
    with LiveView(Hub()) as view:
        assert get(view.url, {"Host": f"localhost:{view.port}"})[0] == 200
        status, body, _ = get(view.url, {"Host": "attacker.example"})
        assert status == 403 and b"loopback" in body


def test_the_stream_keeps_alive_and_sends_valid_json():
    hub = Hub()
    hub.publish({"event": "progress", "session": "s", "wall": 0.0, "frames": 3, "t": float("nan")})
    with LiveView(hub, ViewOptions(keepalive_s=0.2)) as view:
        lines = sse_lines(view.url + "events", 8)
    assert lines[4] == 'data: {"event":"progress","session":"s","wall":0.0,"frames":3,"t":null}'
    assert ": keep-alive" in lines[6:]


def test_serve_view_blocks_until_stopped_and_says_where():
    stop, where = threading.Event(), []
    thread = threading.Thread(target=serve_view, args=(Hub(), ViewOptions(), stop, lambda h, p: where.append((h, p))))
    thread.start()
    try:
        deadline = time.monotonic() + 5
        while not where and time.monotonic() < deadline:
            time.sleep(0.01)
        host, port = where[0]
        assert get(f"http://{host}:{port}/")[0] == 200
    finally:
        stop.set()
        thread.join(5)
    assert not thread.is_alive()


def test_the_page_loads_nothing_from_elsewhere():
    page = read_page_files()
    assert set(page) == set(PAGE_FILES)
    text = b"".join(page.values()).decode()
    assert "http://" not in text and "https://" not in text and "//cdn" not in text
    assert 'new EventSource("/events")' in text and "setInterval" not in text    # pushed, never polled
