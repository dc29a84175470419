"""Row 4 at the device level (fast, default suite): a camera stops delivering and comes back.

The vision side (tracking on the remaining views) is in test_scenarios.py (slow).
"""

from __future__ import annotations

import time

import numpy as np

import bodypad
from bodypad.capture.live import LiveBackend
from bodypad.capture.memory import MemoryBackend
from bodypad.models.config.capture import CaptureConfig
from bodypad.synthetic.rig import make_rig

from .scenes import null_pipeline, tiny_frames, wait_no_bodypad_threads


def test_missing_camera_images_give_lost_then_connected_and_the_pad_runs_on():
    n, a, b = 120, 40, 70
    rig, frames = tiny_frames(n, cameras=3)
    frames = [[None if (c == 1 and a <= i < b) else im for c, im in enumerate(f)] for i, f in enumerate(frames)]
    with bodypad.open(MemoryBackend(rig, frames), pipeline=null_pipeline()) as pad:
        events = []
        while not pad.ended:
            events.extend(pad.poll())
            time.sleep(0.01)
        events.extend(pad.poll())
        assert pad.state.frames_processed == n
        assert pad.state.cameras[rig.names[1]]["connected"] is True
    cam = [(e.type, e.frame) for e in events if e.type.startswith("camera") and e.camera == rig.names[1]]
    assert cam == [("camera_connected", 0), ("camera_lost", a + 2), ("camera_connected", b)]
    others = [e for e in events if e.type == "camera_lost" and e.camera != rig.names[1]]
    assert others == []


class StoppingCamera:
    """Delivers ``n`` frames, then nothing (unplugged): reads return None, reopening fails."""

    def __init__(self, n: int) -> None:
        self.n = n

    def read(self):
        if self.n <= 0:
            return None
        self.n -= 1
        time.sleep(0.03)
        return np.zeros((48, 64, 3), np.uint8)

    def close(self) -> None:
        pass


def test_every_camera_lost_is_still_reported_to_the_game():
    rig = make_rig(2, (64, 48))
    cams = [StoppingCamera(20), StoppingCamera(20)]
    opened = [0, 0]

    def opener(i):
        def open_():
            opened[i] += 1
            if opened[i] > 1:
                raise OSError("unplugged")
            return cams[i]
        return open_

    backend = LiveBackend(rig, [opener(0), opener(1)], config=CaptureConfig(reconnect_s=0.2))
    with backend, bodypad.open(backend, pipeline=null_pipeline()) as pad:
        got = []
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and sum(e.type == "camera_lost" for e in got) < 2:
            ev = pad.wait(timeout=0.5)
            if ev is not None:
                got.append(ev)
        processed = pad.state.frames_processed
    assert sorted(e.camera for e in got if e.type == "camera_lost") == sorted(rig.names)
    assert all(e.reason for e in got if e.type == "camera_lost")
    assert 0 < processed <= 20
    assert wait_no_bodypad_threads() == []
