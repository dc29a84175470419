"""The live view: its HTTP surface, and end to end in headless Chromium."""

from __future__ import annotations

import json
import threading
import time
import urllib.error
import urllib.request

import cv2
import numpy as np
import pytest

from bodypad.models.events import CommandEvent
from bodypad.view import LiveServer, Overlay, render_view

from . import cdp, scene


def _get(url: str, n: int | None = None, timeout: float = 5.0) -> tuple[int, str, bytes]:
    with urllib.request.urlopen(url, timeout=timeout) as r:
        return r.status, r.headers.get("Content-Type", ""), r.read(n) if n else r.read()


class Feeder:
    """Publishes rendered frames (25 per second) and an event every few frames, like a running game."""

    def __init__(self, server: LiveServer) -> None:
        self.server = server
        self.group = scene.cameras()
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)

    def run(self) -> None:
        i = 0
        while not self.stop.is_set():
            images, res = scene.frame(i, self.group)
            self.server.publish_frame(render_view(images, res, self.group, width=640,
                                                  overlay=Overlay(title="POSE SAYS", big=f"ROUND {i // 25}")))
            if i % 10 == 0:
                self.server.publish_event(CommandEvent(t=i / 25, frame=i, name="yes" if i % 20 == 0 else "t-pose"))
                self.server.publish_event({"type": "game", "t": i / 25, "text": f"+100 frame {i}"})
            i += 1
            time.sleep(0.04)

    def __enter__(self) -> "Feeder":
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop.set()
        self.thread.join(timeout=5)


def test_serves_only_its_page_stream_and_events_on_localhost() -> None:
    with LiveServer(port=0) as server:
        assert server.url.startswith("http://127.0.0.1:")
        status, ctype, body = _get(server.url)
        assert status == 200 and ctype.startswith("text/html") and b"/stream.mjpg" in body and b"/events" in body
        with pytest.raises(urllib.error.HTTPError) as err:
            _get(server.url + "frame.jpg")
        assert err.value.code == 503  # no frame published yet
        for path in ("etc/passwd", "../pyproject.toml", "static/x.js"):
            with pytest.raises(urllib.error.HTTPError) as err:
                _get(server.url + path)
            assert err.value.code == 404
        img = np.zeros((48, 64, 3), np.uint8)
        img[:, 32:] = 255
        server.publish_frame(img)
        server.publish_event(CommandEvent(t=1.5, frame=37, name="yes"))
        server.publish_event("hello")
        _, ctype, jpeg = _get(server.url + "frame.jpg")
        decoded = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
        assert ctype == "image/jpeg" and decoded.shape == img.shape and decoded[:, 40:].mean() > 200
        events = json.loads(_get(server.url + "events.json")[2])
        assert events[0]["type"] == "command" and events[0]["name"] == "yes" and events[0]["frame"] == 37
        assert events[1] == {"type": "message", "text": "hello"}


def test_streams_reach_a_client_as_they_are_published() -> None:
    with LiveServer(port=0) as server, Feeder(server):
        with urllib.request.urlopen(server.url + "stream.mjpg", timeout=5) as r:
            assert r.headers["Content-Type"].startswith("multipart/x-mixed-replace")
            data = b""
            while data.count(b"--bodypadframe") < 3:
                data += r.read1(1 << 16)
        with urllib.request.urlopen(server.url + "events", timeout=5) as r:
            assert r.headers["Content-Type"].startswith("text/event-stream")
            lines = []
            while len(lines) < 2:
                line = r.readline().decode()
                if line.startswith("data: "):
                    lines.append(json.loads(line[6:]))
        assert lines[0]["type"] == "command"
    assert server.frames_sent >= 3


def test_log_keeps_only_the_newest_events() -> None:
    with LiveServer(port=0, max_events=5) as server:
        for i in range(12):
            server.publish_event({"type": "n", "i": i})
        events = json.loads(_get(server.url + "events.json")[2])
        assert [e["i"] for e in events] == list(range(7, 12))


@pytest.mark.browser
def test_live_view_in_headless_chromium(tmp_path) -> None:
    binary = cdp.find_chromium()
    if binary is None:
        pytest.skip("Chromium is not installed (.ci/run installs Debian's chromium; apt-get install chromium)")
    with LiveServer(port=0) as server, Feeder(server), cdp.launch(binary, tmp_path / "profile") as browser:
        page = browser.page()
        try:
            page.call("Page.enable")
            page.call("Page.navigate", url=server.url)
            deadline = time.monotonic() + 30
            state: dict = {}
            while time.monotonic() < deadline:
                state = page.evaluate(
                    "(() => { const v = document.getElementById('view'), log = document.getElementById('log');"
                    " if (!v || !log) return {};"
                    " return {w: v.naturalWidth, n: log.querySelectorAll('li').length,"
                    " cmd: log.querySelectorAll('li.command').length, text: log.innerText,"
                    " status: document.getElementById('status').textContent}; })()") or {}
                if state.get("w", 0) > 0 and state.get("n", 0) >= 4:
                    break
                time.sleep(0.25)
            assert state.get("w") == 640, state  # frames of the view arrived in the <img>
            assert state["n"] >= 4 and state["cmd"] >= 1, state  # events appeared in the log
            assert "yes" in state["text"] and "+100 frame" in state["text"]
            sent = server.frames_sent
            deadline = time.monotonic() + 15
            while server.frames_sent <= sent + 2 and time.monotonic() < deadline:
                time.sleep(0.1)
            assert server.frames_sent > sent + 2  # the stream keeps flowing to the browser
            shot = page.screenshot(tmp_path / "live_view.png")
        finally:
            page.close()
    png = cv2.imread(str(shot))
    assert png is not None and png.shape[0] > 300 and png.shape[1] > 600
    view = png[12:12 + 300, 12:12 + 600]  # where the <img> sits
    assert view.std() > 10  # a rendered frame, not a blank page
