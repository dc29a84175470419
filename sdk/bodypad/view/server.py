"""The live view in a browser: a small local HTTP server (stdlib only).

It serves exactly these paths and nothing else (no files from disk):

- ``/`` — the page: the view as a live image and the event log;
- ``/stream.mjpg`` — the view as an MJPEG stream (``multipart/x-mixed-replace``);
- ``/frame.jpg`` — the latest view as one JPEG;
- ``/events`` — the event log as Server-Sent Events (``text/event-stream``),
  every published event as one ``data:`` line of JSON, backlog first;
- ``/events.json`` — the same log as a JSON list, for polling.

Bound to 127.0.0.1 unless told otherwise. A game publishes rendered frames
with :meth:`LiveServer.publish_frame` and events with
:meth:`LiveServer.publish_event`; neither blocks on slow clients.

Example
-------
>>> with LiveServer(port=0) as server:          # doctest: +SKIP
...     print(server.url)                       # http://127.0.0.1:PORT/
...     server.publish_frame(image); server.publish_event({"type": "command", "name": "yes"})
"""

from __future__ import annotations

import json
import logging
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import cv2
import numpy as np

__all__ = ["LiveServer", "PAGE"]

log = logging.getLogger(__name__)
_BOUNDARY = "bodypadframe"

PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>bodypad live view</title>
<style>
 body { background:#161616; color:#ddd; font:14px/1.4 system-ui,sans-serif; margin:0; display:flex; gap:12px; padding:12px; }
 #view { max-width:72vw; border:1px solid #333; background:#000; }
 #side { flex:1; min-width:240px; }
 h1 { font-size:18px; margin:0 0 8px; }
 #status { color:#8c8; margin-bottom:8px; }
 #log { list-style:none; padding:0; margin:0; font-family:monospace; max-height:85vh; overflow:auto; }
 #log li { padding:2px 4px; border-bottom:1px solid #262626; }
 #log li.command { color:#ffd866; }
</style></head>
<body>
<img id="view" src="/stream.mjpg" alt="bodypad view">
<div id="side">
 <h1>bodypad live view</h1>
 <div id="status">connecting&hellip;</div>
 <ul id="log"></ul>
</div>
<script>
 const log = document.getElementById('log'), status = document.getElementById('status');
 let count = 0;
 function add(ev) {
   count += 1;
   const li = document.createElement('li');
   li.className = ev.type || 'event';
   const t = (typeof ev.t === 'number') ? ev.t.toFixed(2) + ' s  ' : '';
   li.textContent = t + (ev.text || ((ev.type || '') + (ev.name ? ' ' + ev.name : '')));
   log.appendChild(li);
   while (log.children.length > 200) log.removeChild(log.firstChild);
   log.scrollTop = log.scrollHeight;
   status.textContent = count + ' events';
 }
 const es = new EventSource('/events');
 es.onopen = () => { status.textContent = 'live (' + count + ' events)'; };
 es.onmessage = (m) => { try { add(JSON.parse(m.data)); } catch (e) {} };
 es.onerror = () => { status.textContent = 'disconnected; retrying'; };
</script>
</body></html>
"""


class _State:
    """What the handlers share: the latest JPEG and the event log, guarded by one condition."""

    def __init__(self, max_events: int) -> None:
        self.cond = threading.Condition()
        self.jpeg: bytes | None = None
        self.frame_no = 0
        self.events: list[str] = []  # JSON strings
        self.first_event = 0  # index of events[0] in the whole log (older ones trimmed)
        self.max_events = max_events
        self.closing = False
        self.frames_sent = 0


class _Handler(BaseHTTPRequestHandler):
    server_version = "bodypad-live/1"
    state: _State  # set on the subclass made per server

    def log_message(self, fmt: str, *args: Any) -> None:  # route http.server's chatter to logging
        log.debug("%s " + fmt, self.address_string(), *args)

    def do_GET(self) -> None:  # noqa: N802 - http.server's naming
        path = self.path.split("?", 1)[0]
        route = {"/": self._page, "/index.html": self._page, "/stream.mjpg": self._stream,
                 "/frame.jpg": self._frame, "/events": self._sse, "/events.json": self._events_json}.get(path)
        if route is None:
            self.send_error(404, "not found")
            return
        try:
            route()
        except (BrokenPipeError, ConnectionResetError, ConnectionAbortedError):
            pass  # the browser went away

    def _send(self, body: bytes, ctype: str) -> None:
        self.send_response(200)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _page(self) -> None:
        self._send(PAGE.encode("utf-8"), "text/html; charset=utf-8")

    def _frame(self) -> None:
        st = self.state
        with st.cond:
            jpeg = st.jpeg
        if jpeg is None:
            self.send_error(503, "no frame yet")
            return
        self._send(jpeg, "image/jpeg")

    def _events_json(self) -> None:
        st = self.state
        with st.cond:
            body = ("[" + ",".join(st.events) + "]").encode("utf-8")
        self._send(body, "application/json")

    def _stream(self) -> None:
        st = self.state
        self.send_response(200)
        self.send_header("Content-Type", f"multipart/x-mixed-replace; boundary={_BOUNDARY}")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")
        self.end_headers()
        seen = -1
        while True:
            with st.cond:
                st.cond.wait_for(lambda: st.closing or (st.jpeg is not None and st.frame_no != seen), timeout=1.0)
                if st.closing:
                    return
                if st.jpeg is None or st.frame_no == seen:
                    continue
                jpeg, seen = st.jpeg, st.frame_no
            self.wfile.write(f"--{_BOUNDARY}\r\nContent-Type: image/jpeg\r\nContent-Length: {len(jpeg)}\r\n\r\n"
                             .encode("ascii") + jpeg + b"\r\n")
            self.wfile.flush()
            with st.cond:
                st.frames_sent += 1

    def _sse(self) -> None:
        st = self.state
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")
        self.end_headers()
        self.wfile.write(b"retry: 1000\n\n")
        self.wfile.flush()
        nxt = 0  # index in the whole log of the next event to send
        while True:
            with st.cond:
                st.cond.wait_for(lambda: st.closing or st.first_event + len(st.events) > nxt, timeout=5.0)
                if st.closing:
                    return
                start = max(nxt, st.first_event)
                batch = st.events[start - st.first_event:]
                nxt = st.first_event + len(st.events)
            if batch:
                self.wfile.write("".join(f"data: {e}\n\n" for e in batch).encode("utf-8"))
            else:
                self.wfile.write(b": keep-alive\n\n")
            self.wfile.flush()


class LiveServer:
    """The live view's HTTP server. Use as a context manager.

    Parameters
    ----------
    host:
        Interface to bind; ``"127.0.0.1"`` (this machine only) unless told otherwise.
    port:
        TCP port; 0 picks a free one (see :attr:`url` / :attr:`port`).
    quality:
        JPEG quality of the stream, 1–100.
    max_events:
        How many events the log keeps for clients that connect late.
    """

    def __init__(self, *, host: str = "127.0.0.1", port: int = 8765, quality: int = 80,
                 max_events: int = 1000) -> None:
        self.host = host
        self.requested_port = int(port)
        self.quality = int(quality)
        self._state = _State(max_events)
        self._httpd: ThreadingHTTPServer | None = None
        self._thread: threading.Thread | None = None

    # --- lifecycle ----------------------------------------------------------------------

    def start(self) -> "LiveServer":
        """Bind and serve on a background thread. Raises ``OSError`` if the port is taken."""
        if self._httpd is not None:
            return self
        handler = type("BoundHandler", (_Handler,), {"state": self._state})
        self._httpd = ThreadingHTTPServer((self.host, self.requested_port), handler)
        self._httpd.daemon_threads = True
        self._thread = threading.Thread(target=self._httpd.serve_forever, name="bodypad-live-view", daemon=True)
        self._thread.start()
        log.info("live view at %s", self.url)
        return self

    def close(self) -> None:
        """Stop serving and end every open stream. Idempotent."""
        if self._httpd is None:
            return
        with self._state.cond:
            self._state.closing = True
            self._state.cond.notify_all()
        self._httpd.shutdown()
        self._httpd.server_close()
        if self._thread is not None:
            self._thread.join(timeout=5)
        self._httpd = None

    def __enter__(self) -> "LiveServer":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def port(self) -> int:
        """The bound port (after :meth:`start`)."""
        if self._httpd is None:
            return self.requested_port
        return int(self._httpd.server_address[1])

    @property
    def url(self) -> str:
        """The page's address, e.g. ``http://127.0.0.1:8765/``."""
        return f"http://{self.host}:{self.port}/"

    @property
    def frames_sent(self) -> int:
        """How many JPEG parts the MJPEG streams have delivered to clients, in total."""
        with self._state.cond:
            return self._state.frames_sent

    # --- publishing ---------------------------------------------------------------------

    def publish_frame(self, image: np.ndarray) -> None:
        """Make ``image`` ((H, W, 3) uint8 BGR) the latest view; streams send it as soon as they can."""
        ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self.quality])
        if not ok:  # pragma: no cover - OpenCV encodes any uint8 BGR image
            raise ValueError("could not encode the frame as JPEG")
        with self._state.cond:
            self._state.jpeg = buf.tobytes()
            self._state.frame_no += 1
            self._state.cond.notify_all()

    def publish_event(self, event: Any) -> None:
        """Append an event to the log: a dict, a pydantic model (dumped as JSON) or a string (as ``text``)."""
        if hasattr(event, "model_dump"):
            data = event.model_dump(mode="json")
        elif isinstance(event, dict):
            data = event
        else:
            data = {"type": "message", "text": str(event)}
        line = json.dumps(data, default=str, separators=(",", ":"))
        st = self._state
        with st.cond:
            st.events.append(line)
            if len(st.events) > st.max_events:
                drop = len(st.events) - st.max_events
                del st.events[:drop]
                st.first_event += drop
            st.cond.notify_all()
