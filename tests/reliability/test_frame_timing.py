"""Row 5: frames that arrive late, out of order or duplicated are dropped and counted, never mixed into a set.

Live cameras are test doubles behind the real :class:`LiveBackend` (a capture
thread each, software sync) and a real pad; the clock that stamps arrivals is
skewed for chosen frames of one camera. Each image carries its (camera,
frame number) so the test sees exactly which frames reached which set.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import bodypad
from bodypad.capture.live import LiveBackend
from bodypad.capture.sync import Synchronizer, TimedFrame
from bodypad.errors import SourceError
from bodypad.models.config.capture import CaptureConfig
from bodypad.synthetic.rig import make_rig
from .scenes import null_pipeline, wait_no_bodypad_threads

N = 60
LATE = {20, 40}  # camera 2 stalls, then hands over a frame stamped inside windows already closed
OUT_OF_ORDER = {30, 50}  # camera 2's frame stamped before its previous one
_shift = threading.local()


def skewed_clock() -> float:
    s = getattr(_shift, "next", 0.0)
    _shift.next = 0.0
    return time.perf_counter() + s


class Camera:
    def __init__(self, index: int) -> None:
        self.index, self.k = index, 0

    def read(self):
        if self.k >= N:
            time.sleep(0.05)
            return None
        time.sleep(0.04)
        k, self.k = self.k, self.k + 1
        if self.index == 2 and k in LATE:
            time.sleep(0.25)
            _shift.next = -0.15
        if self.index == 2 and k in OUT_OF_ORDER:
            _shift.next = -0.12
        img = np.zeros((48, 64, 3), np.uint8)
        img[0, 0] = (self.index, k, 7)
        return img

    def close(self) -> None:
        pass


def recording_pipeline(seen: list):
    base = null_pipeline()

    class Recording(base):  # type: ignore[misc, valid-type]
        def process(self, fs):
            seen.append(fs)
            return super().process(fs)

    return Recording


def test_late_and_out_of_order_frames_are_dropped_counted_and_never_in_a_set():
    cfg = CaptureConfig(reconnect_s=5.0, read_timeout_s=5.0)
    backend = LiveBackend(make_rig(3, (64, 48)), [lambda i=i: Camera(i) for i in range(3)], config=cfg,
                          clock=skewed_clock)
    seen: list = []
    events: list = []
    with backend, bodypad.open(backend, pipeline=recording_pipeline(seen)) as pad:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and backend.status()[backend.rig.names[2]]["frames"] < N:
            events.extend(pad.poll())
            time.sleep(0.05)
        time.sleep(0.5)
        events.extend(pad.poll())
        status = backend.status()
    assert wait_no_bodypad_threads() == []

    drops = {e.reason: 0 for e in events if e.type == "frames_dropped"}
    for e in events:
        if e.type == "frames_dropped":
            drops[e.reason] += e.count
    cam2 = status[backend.rig.names[2]]
    # the skewed frames are counted (a loaded machine may add genuinely late frames of its own)
    assert cam2["drops_by_reason"]["late"] >= len(LATE)
    assert cam2["drops_by_reason"]["out_of_order"] >= len(OUT_OF_ORDER)
    for reason in ("late", "out_of_order", "duplicate"):  # every drop the backend counted reached the game
        assert drops.get(reason, 0) == sum(st["drops_by_reason"][reason] for st in status.values()), reason

    used: list[tuple[int, int]] = []
    tol = cfg.sync_tolerance_s
    for fs in seen:
        times = [t for t in fs.meta["frame_t"] if t is not None]
        assert max(times) - min(times) <= tol + 1e-9  # one set = one moment
        for c, img in enumerate(fs.images):
            if img is not None:
                assert img[0, 0, 0] == c and img[0, 0, 2] == 7
                used.append((c, int(img[0, 0, 1])))
    assert len(used) == len(set(used))  # no frame in two sets
    assert not {(2, k) for k in LATE | OUT_OF_ORDER} & set(used)  # the dropped ones are in none
    assert len(seen) > N // 2


def test_a_repeated_frame_number_is_a_counted_duplicate():
    """Readers number frames themselves, so duplicates come from a source that repeats: the synchroniser drops them."""
    sync = Synchronizer(2, CaptureConfig())
    img = np.zeros((2, 2, 3), np.uint8)
    assert sync.push(TimedFrame(camera=0, seq=0, t=1.000, image=img)) is None
    assert sync.push(TimedFrame(camera=0, seq=0, t=1.001, image=img)) == "duplicate"
    assert sync.push(TimedFrame(camera=1, seq=0, t=1.002, image=img)) is None
    sets = sync.pop_ready(2.0)
    assert len(sets) == 1 and sync.stats[0].drops["duplicate"] == 1
    assert sets[0].frames[0].t == 1.000


def test_recording_with_repeated_timestamps_is_refused_naming_the_entry(tmp_path):
    import cv2

    from bodypad.io.rigfile import save_rig
    from bodypad_recorded.recording import open_recording

    rig_path = save_rig(make_rig(2, (64, 48)), tmp_path / "rig.toml")
    videos = []
    for c in range(2):
        d = tmp_path / f"cam{c}"
        d.mkdir()
        for i in range(3):
            cv2.imwrite(str(d / f"{i:04d}.png"), np.zeros((48, 64, 3), np.uint8))
        (d / "timestamps.txt").write_text("0.00\n0.04\n0.04\n" if c else "0.00\n0.04\n0.08\n")
        videos.append(d)
    with pytest.raises(SourceError, match="timestamps must increase") as info:
        open_recording(rig_path, videos)
    assert "timestamps.txt" in str(info.value)
