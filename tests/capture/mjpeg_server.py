"""A real MJPEG-over-HTTP camera on 127.0.0.1 (stdlib http.server in a thread), for the network backend's tests.

It streams ``multipart/x-mixed-replace`` JPEG frames like a phone's IP-camera
app. Each frame carries its sequence number as a row of black/white blocks
(:func:`stamp` / :func:`read_stamp`), which survives JPEG, so a test can tell
which frame it got. :meth:`MjpegServer.stop` kills the server *and* its open
connections, like a phone that went away; a new server can then be started on
the same port.
"""

from __future__ import annotations

import http.server
import socket
import socketserver
import threading

import cv2
import numpy as np

BITS = 16


def stamp(img: np.ndarray, n: int) -> np.ndarray:
    """Write ``n`` as ``BITS`` 16×16 blocks along the top-left edge of ``img`` (in place)."""
    for b in range(BITS):
        img[0:16, b * 16:(b + 1) * 16] = 255 if (n >> b) & 1 else 0
    return img


def read_stamp(img: np.ndarray) -> int:
    """The number :func:`stamp` wrote (block centres thresholded at mid-grey)."""
    return sum(1 << b for b in range(BITS) if img[4:12, b * 16 + 4:b * 16 + 12].mean() > 127)


def scene_frames(n: int, size=(320, 240)) -> list[np.ndarray]:
    """Rendered frames: the synthetic world's first camera (player in view) if it exists, else a moving disc."""
    try:
        from bodypad.synthetic import World
    except ImportError:
        World = None
    if World is not None:
        world = World(cameras=2, size=size, seconds=max(1.0, n / 25.0), scenario=())
        return [world.frame(i % world.n_frames)[0].copy() for i in range(n)]
    else:
        w, h = size
        out = []
        for i in range(n):
            img = np.full((h, w, 3), (60, 90, 120), np.uint8)
            cv2.circle(img, (int(w / 2 + w / 3 * np.sin(i / 10)), h // 2), 30, (40, 200, 240), -1)
            out.append(img)
        return out


class MjpegServer:
    """Serves ``frames`` in a loop at ``fps`` as MJPEG at ``http://127.0.0.1:<port>/video``."""

    def __init__(self, frames: list[np.ndarray], *, port: int = 0, fps: float = 25.0) -> None:
        self.frames, self.fps, self._port = frames, fps, port
        self._server: socketserver.TCPServer | None = None
        self._thread: threading.Thread | None = None
        self._conns: set[socket.socket] = set()
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        self.served = 0

    @property
    def port(self) -> int:
        return self._port

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self._port}/video"

    def start(self) -> "MjpegServer":
        outer = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def log_message(self, *args):  # quiet
                pass

            def do_GET(self):
                with outer._lock:
                    outer._conns.add(self.connection)
                self.send_response(200)
                self.send_header("Content-Type", "multipart/x-mixed-replace; boundary=frame")
                self.send_header("Cache-Control", "no-cache")
                self.end_headers()
                try:
                    while not outer._stopping.is_set():
                        with outer._lock:
                            n = outer.served
                            outer.served += 1
                        img = stamp(outer.frames[n % len(outer.frames)].copy(), n)
                        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 90])
                        data = buf.tobytes()
                        self.wfile.write(b"--frame\r\nContent-Type: image/jpeg\r\nContent-Length: "
                                         + str(len(data)).encode() + b"\r\n\r\n" + data + b"\r\n")
                        outer._stopping.wait(1.0 / outer.fps)
                except OSError:
                    pass
                finally:
                    with outer._lock:
                        outer._conns.discard(self.connection)

        class Server(socketserver.ThreadingMixIn, http.server.HTTPServer):
            allow_reuse_address = True
            daemon_threads = False
            block_on_close = True

        self._stopping.clear()
        self._server = Server(("127.0.0.1", self._port), Handler)
        self._port = self._server.server_address[1]
        self._thread = threading.Thread(target=self._server.serve_forever, kwargs={"poll_interval": 0.05},
                                        name="mjpeg-server", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop serving and cut every open connection; joins the server's threads."""
        if self._server is None:
            return
        self._stopping.set()
        with self._lock:
            conns = list(self._conns)
        for c in conns:
            try:
                c.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        self._server.shutdown()
        self._server.server_close()  # joins handler threads (block_on_close)
        self._thread.join(timeout=30)
        self._server = None

    def __enter__(self) -> "MjpegServer":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
