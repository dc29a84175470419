"""The live backend with test-double cameras, and the camera plugin on a machine without cameras."""

from __future__ import annotations

import logging
import threading
import time

import cv2
import numpy as np
import pytest

from bodypad.capture.live import CameraReader, LiveBackend, open_videocapture, placeholder_rig
from bodypad.capture.usb import Discovery, UsbCamera
from bodypad.errors import SourceError
from bodypad.models.config.capture import CaptureConfig
from bodypad.plugins import make_plugin_manager

GUARD_S = 60.0  # failure guard for thread waits, not a speed assertion


class FakeCamera:
    """A grabber that delivers ``n`` frames about every ``period`` s with random jitter, then fails (None)."""

    def __init__(self, cam: int, *, period=0.02, jitter=0.004, n=10_000, seed=0, fail_with=None):
        self.cam, self.period, self.jitter, self.n = cam, period, jitter, n
        self.rng = np.random.default_rng(seed + 100 * cam)
        self.i = 0
        self.fail_with = fail_with
        self.granted = {"width": 8, "height": 6, "fps": 1 / period}
        self.closed = threading.Event()

    def read(self):
        if self.i >= self.n:
            if self.fail_with is not None:
                raise self.fail_with
            return None
        time.sleep(max(0.0, self.period + self.rng.uniform(-self.jitter, self.jitter)))
        img = np.full((6, 8, 3), self.i % 256, np.uint8)
        img[0, 0] = self.cam
        self.i += 1
        return img

    def close(self):
        self.closed.set()


def until(pred, what):
    deadline = time.monotonic() + GUARD_S
    while time.monotonic() < deadline:
        if pred():
            return
        time.sleep(0.01)
    raise AssertionError(f"{what} did not happen within {GUARD_S} s")


def read_n(backend, n):
    out = []
    deadline = time.monotonic() + GUARD_S
    while len(out) < n and time.monotonic() < deadline:
        try:
            out.append(backend.read(timeout=0.5))
        except TimeoutError:
            pass
    assert len(out) == n
    return out


def test_three_jittery_cameras_are_synchronised_within_tolerance_and_threads_joined():
    cfg = CaptureConfig(sync_tolerance_s=0.015, min_cameras=2, incomplete="carve")
    rig = placeholder_rig(["a", "b", "c"], size=(8, 6))
    cams = [FakeCamera(c, seed=3) for c in range(3)]
    backend = LiveBackend(rig, [lambda c=c: c for c in cams], config=cfg)
    with backend:
        sets = read_n(backend, 40)
        status = backend.status()
    assert all(not r.alive for r in backend.readers)
    assert all(c.closed.is_set() for c in cams)
    assert [fs.index for fs in sets] == list(range(40))
    assert all(fs.meta["spread_s"] <= cfg.sync_tolerance_s for fs in sets)
    for fs in sets:
        ts = [t for t in fs.meta["frame_t"] if t is not None]
        assert max(ts) - min(ts) <= cfg.sync_tolerance_s
        for c, im in enumerate(fs.images):
            if im is not None:
                assert im[0, 0, 0] == c  # each slot holds its own camera's frame
    assert all(sum(fs.present) >= 2 for fs in sets)
    assert sets == sorted(sets, key=lambda fs: fs.t)
    for name in "abc":
        st = status[name]
        assert st["connected"] and st["fps"] > 0 and st["granted"]["width"] == 8
        assert {"drops", "missing", "skew_s", "drops_by_reason"} <= set(st)


def test_a_camera_that_fails_then_comes_back_gives_lost_and_connected_events():
    cfg = CaptureConfig(reconnect_s=0.01, min_cameras=1)
    attempts = {"n": 0}

    def flaky_open():
        attempts["n"] += 1
        if attempts["n"] <= 2:
            raise OSError("no such device")
        return FakeCamera(0, n=5 if attempts["n"] == 3 else 10_000, fail_with=RuntimeError("USB unplugged"))

    backend = LiveBackend(placeholder_rig(["cam"]), [flaky_open], config=cfg)
    events = []
    with backend:
        def saw(kinds):
            events.extend(backend.pop_events())
            return [e.type for e in events if e.type != "frames_dropped"] == kinds
        until(lambda: saw(["camera_lost", "camera_connected", "camera_lost", "camera_connected"]), "events")
        read_n(backend, 3)
        assert backend.status()["cam"]["reconnects"] >= 2
    lost = [e for e in events if e.type == "camera_lost"]
    assert "cannot open" in lost[0].reason and "no such device" in lost[0].reason
    assert "USB unplugged" in lost[1].reason
    assert backend.read() is None  # closed


def test_missing_camera_sets_are_carved_or_dropped_per_config():
    for policy in ("carve", "drop"):
        cfg = CaptureConfig(incomplete=policy, min_cameras=1, reconnect_s=5.0)

        def dead():
            raise OSError("gone")

        backend = LiveBackend(placeholder_rig(["a", "b"]), [lambda: FakeCamera(0), dead], config=cfg)
        with backend:
            if policy == "carve":
                sets = read_n(backend, 5)
                assert all(fs.present == (True, False) for fs in sets)
                assert backend.status()["b"]["missing"] >= 5
            else:
                with pytest.raises(TimeoutError):
                    backend.read(timeout=0.3)
                until(lambda: backend.status()["a"]["drops_by_reason"]["incomplete"] > 0, "incomplete drops")
                until(lambda: any(e.type == "frames_dropped" and e.reason == "incomplete" for e in backend.pop_events()),
                      "frames_dropped event")


def test_one_source_per_rig_camera():
    with pytest.raises(SourceError, match="one source per rig camera"):
        LiveBackend(placeholder_rig(["a", "b"]), [lambda: FakeCamera(0)])


def test_reader_close_joins_a_blocked_read():
    release, reading = threading.Event(), threading.Event()
    changes = []

    class Blocking(FakeCamera):
        def read(self):
            reading.set()
            release.wait(0.3)  # like a driver blocking until its read timeout
            return None

    r = CameraReader(0, "x", lambda: Blocking(0), on_frame=lambda f: None,
                     on_change=lambda *c: changes.append(c), config=CaptureConfig(reconnect_s=0.01))
    with r:
        until(reading.is_set, "a blocked read")
        until(lambda: changes, "a state change")
    assert not r.alive
    # it opened but never delivered: not "connected", reported lost once with why
    assert changes == [(False, "opened, but no frame came: no frame (stream ended or timed out)")]
    assert not r.connected


def test_open_videocapture_reports_what_was_granted(tmp_path, caplog):
    path = str(tmp_path / "clip.mkv")
    w = cv2.VideoWriter(path, cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*"FFV1"), 25, (64, 48))
    for i in range(3):
        w.write(np.full((48, 64, 3), i * 40, np.uint8))
    w.release()
    cfg = CaptureConfig(width=1280, height=720, fps=30, fourcc="auto")
    with caplog.at_level(logging.WARNING):
        g = open_videocapture(path, config=cfg, api=cv2.CAP_FFMPEG)
    try:
        assert g.granted["requested"] == {"fourcc": "MJPG", "width": 1280, "height": 720, "fps": 30}
        assert (g.granted["width"], g.granted["height"]) == (64, 48)  # a file cannot grant the request
        assert "asked for" in caplog.text
        img = g.read()
        assert img.shape == (48, 64, 3) and img.dtype == np.uint8
    finally:
        g.close()
    with pytest.raises(SourceError, match="cannot open camera"):
        open_videocapture(str(tmp_path / "none.mkv"), config=cfg, api=cv2.CAP_FFMPEG)


def test_camera_plugin_without_cameras_keeps_running_and_reports_the_camera_lost():
    reg = make_plugin_manager()
    cfg = CaptureConfig(reconnect_s=0.05, open_timeout_s=1.0)
    with reg.backend("camera")("camera://0,1?width=640&height=480", rig=None, config=cfg) as backend:
        assert backend.rig.names == ["cam_01", "cam_02"] and backend.rig.metadata["calibrated"] is False
        events = []

        def both_lost():
            events.extend(backend.pop_events())
            return {e.camera for e in events if e.type == "camera_lost"} == {"cam_01", "cam_02"}

        until(both_lost, "camera_lost for both")
        assert all("cannot open" in e.reason for e in events if e.type == "camera_lost")
        with pytest.raises(TimeoutError):
            backend.read(timeout=0.1)
        assert backend.status()["cam_01"]["connected"] is False
        readers = backend.readers
    assert all(not r.alive for r in readers)


def test_camera_plugin_uri_errors():
    reg = make_plugin_manager()
    with pytest.raises(SourceError, match="no cameras named"):
        reg.backend("camera")("camera://", rig=None, config=None)
    with pytest.raises(SourceError, match="not a camera"):
        reg.backend("camera")("camera://webcam", rig=None, config=None)
    with pytest.raises(SourceError, match="unknown option"):
        reg.backend("camera")("camera://0?fsp=30", rig=None, config=None)
    with pytest.raises(SourceError, match="fps"):
        reg.backend("camera")("camera://0?fps=-1", rig=None, config=None)


def test_stable_ids_and_by_id_paths_resolve_to_the_capture_node(tmp_path):
    from bodypad_opencv_camera.plugin import device_target

    cam = UsbCamera(0x046D, 0x082D, serial="A1B2", port_path="1-2", video_nodes=("/dev/video4",))
    d = Discovery(cameras=(cam,))
    assert device_target("usb:046d:082d:sn:A1B2", discover_fn=lambda: d) == ("/dev/video4", "usb:046d:082d:sn:A1B2")
    assert device_target("usb:046d:082d:port:1-2", discover_fn=lambda: d)[0] == "/dev/video4"
    with pytest.raises(SourceError, match="not connected") as e:
        device_target("usb:046d:082d:sn:OTHER", discover_fn=lambda: d)
    assert "usb:046d:082d:sn:A1B2" in str(e.value)  # says what is connected
    link = tmp_path / "usb-046d_C920_A1B2-video-index0"
    node = tmp_path / "video4"
    node.write_text("")
    link.symlink_to(node)
    cam2 = UsbCamera(0x046D, 0x082D, serial="A1B2", port_path="1-2", video_nodes=(str(node),))
    assert device_target(str(link), discover_fn=lambda: Discovery(cameras=(cam2,))) == (str(node), cam2.device_id)
    assert device_target("3", discover_fn=lambda: d) == (3, None)
    with pytest.raises(SourceError, match="no such camera device"):
        device_target(str(tmp_path / "gone"), discover_fn=lambda: d)
