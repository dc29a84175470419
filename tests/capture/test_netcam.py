"""The network backend streams a real MJPEG server on 127.0.0.1 through OpenCV, and survives its death."""

from __future__ import annotations

import time

import pytest

from bodypad.errors import SourceError
from bodypad.models.config import PadConfig
from bodypad.models.config.capture import CaptureConfig
from bodypad.plugins import make_plugin_manager

from .mjpeg_server import MjpegServer, read_stamp, scene_frames

GUARD_S = 60.0  # a failure guard for waits on threads, never a speed assertion


def wait_for(backend, kind: str, seen: list) -> None:
    deadline = time.monotonic() + GUARD_S
    while time.monotonic() < deadline:
        evs = backend.pop_events()
        seen += evs
        if any(e.type == kind for e in evs):
            return
        try:
            backend.read(timeout=0.05)
        except TimeoutError:
            pass
    raise AssertionError(f"no {kind} event within {GUARD_S} s; saw {[e.type for e in seen]}")


def read_sets(backend, n: int) -> list:
    out = []
    deadline = time.monotonic() + GUARD_S
    while len(out) < n and time.monotonic() < deadline:
        try:
            fs = backend.read(timeout=1.0)
        except TimeoutError:
            continue
        assert fs is not None
        out.append(fs)
    assert len(out) == n, f"only {len(out)} of {n} frame sets within {GUARD_S} s"
    return out


@pytest.fixture(scope="module")
def frames():
    return scene_frames(40)


def test_stream_kill_restart_gives_lost_then_connected_and_keeps_running(frames):
    cfg = PadConfig(capture=CaptureConfig(read_timeout_s=1.0, open_timeout_s=2.0, reconnect_s=0.1, min_cameras=1))
    registry = make_plugin_manager()
    server = MjpegServer(frames, fps=30.0).start()
    try:
        backend = registry.backend("http")(server.url, rig=None, config=cfg)
        with backend:
            assert backend.live and backend.rig.names == ["cam_01"]
            seen: list = []
            wait_for(backend, "camera_connected", seen)
            first = read_sets(backend, 15)
            h, w = frames[0].shape[:2]
            assert all(fs.images[0].shape == (h, w, 3) for fs in first)
            stamps = [read_stamp(fs.images[0]) for fs in first]
            assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps), stamps  # real frames, in order
            assert [fs.index for fs in first] == list(range(first[0].index, first[0].index + 15))
            status = backend.status()["cam_01"]
            assert status["connected"] and status["fps"] > 0 and status["granted"]["width"] == w

            server.stop()  # the phone goes away mid-stream
            wait_for(backend, "camera_lost", seen)
            assert backend.status()["cam_01"]["connected"] is False
            with pytest.raises(TimeoutError):
                backend.read(timeout=0.3)  # still running, just nothing to give

            server = MjpegServer(frames, port=server.port, fps=30.0).start()  # back on the same address
            wait_for(backend, "camera_connected", seen)
            after = read_sets(backend, 10)
            assert after[0].index > first[-1].index
            st = backend.status()["cam_01"]
            assert st["connected"] and st["reconnects"] >= 1
            lost = [e for e in seen if e.type == "camera_lost"]
            assert lost and lost[0].camera == "cam_01" and lost[0].reason
            readers = backend.readers
        assert all(not r.alive for r in readers), "capture threads not joined on close()"
        assert backend.read() is None
    finally:
        server.stop()


def test_netcam_scheme_takes_several_urls_and_validates_them(frames):
    from urllib.parse import quote

    registry = make_plugin_manager()
    cfg = CaptureConfig(read_timeout_s=1.0, reconnect_s=0.1, sync_tolerance_s=0.05)
    with MjpegServer(frames, fps=30.0) as a, MjpegServer(frames, fps=30.0) as b:
        uri = f"netcam://?url={quote(a.url, safe='')}&url={quote(b.url, safe='')}"
        with registry.backend("netcam")(uri, rig=None, config=cfg) as backend:
            assert backend.rig.names == ["cam_01", "cam_02"]
            assert [c.device_id for c in backend.rig.cameras] == [a.url, b.url]
            sets = read_sets(backend, 8)
            assert all(fs.meta["spread_s"] <= 0.05 for fs in sets)
            assert any(all(fs.present) for fs in sets)
    with pytest.raises(SourceError):
        registry.backend("netcam")("netcam://?url=ftp%3A%2F%2Fx", rig=None, config=cfg)
    with pytest.raises(SourceError):
        registry.backend("netcam")("netcam://", rig=None, config=cfg)
    with pytest.raises(SourceError, match="unknown option"):
        registry.backend("netcam")("netcam://?url=http%3A%2F%2Fa%2Fb&widht=3", rig=None, config=cfg)


class _StubPipeline:
    """Stands in for the vision pipeline: the pad's camera events come from frame presence and status."""

    def __init__(self, rig, config, registry, interpreter=None):
        self.n = len(rig.cameras)

    def process(self, fs):
        from bodypad.pipeline.types import FrameResult

        return FrameResult(index=fs.index, t=fs.t, arrival=fs.arrival, masks=[None] * self.n, hull=None, fit=None)


def test_pad_on_two_phones_reports_one_lost_and_back_and_keeps_running(frames):
    import bodypad
    from urllib.parse import quote

    cfg = PadConfig(capture=CaptureConfig(read_timeout_s=1.0, open_timeout_s=2.0, reconnect_s=0.1, min_cameras=1,
                                          sync_tolerance_s=0.05))
    a = MjpegServer(frames, fps=30.0).start()
    b = MjpegServer(frames, fps=30.0).start()
    try:
        uri = f"netcam://?url={quote(a.url, safe='')}&url={quote(b.url, safe='')}"
        with bodypad.open(uri, config=cfg, pipeline=_StubPipeline) as pad:
            seen = []

            def until(pred):
                deadline = time.monotonic() + GUARD_S
                while time.monotonic() < deadline:
                    ev = pad.wait(timeout=0.2)
                    if ev is not None:
                        seen.append(ev)
                    seen.extend(pad.poll())
                    if pred():
                        return
                raise AssertionError(f"condition not met; events: {[(e.type, getattr(e, 'camera', '')) for e in seen]}")

            def has(kind, cam):
                return any(e.type == kind and getattr(e, "camera", None) == cam for e in seen)

            until(lambda: has("camera_connected", "cam_01") and has("camera_connected", "cam_02"))
            b.stop()
            until(lambda: has("camera_lost", "cam_02"))
            frames_at_loss = pad.state.frames_processed
            b = MjpegServer(frames, port=b.port, fps=30.0).start()
            n_conn = sum(1 for e in seen if e.type == "camera_connected" and e.camera == "cam_02")
            until(lambda: sum(1 for e in seen if e.type == "camera_connected" and e.camera == "cam_02") > n_conn)
            assert pad.state.running and pad.state.frames_processed > frames_at_loss
            assert not has("camera_lost", "cam_01")
            assert pad.state.cameras["cam_02"]["connected"]
    finally:
        a.stop()
        b.stop()
