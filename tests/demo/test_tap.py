"""The taps the demo uses to draw what the pad saw."""

from __future__ import annotations

import threading

import numpy as np

from bodypad.capture.memory import MemoryBackend
from bodypad.models.camera import CameraSpec, Rig

from bodypad_demo.tap import ImageTap, ResultTap


def _backend(n: int = 20) -> MemoryBackend:
    rig = Rig(cameras=[CameraSpec(name="c0", size=(4, 3), matrix=[[1, 0, 2], [0, 1, 1.5], [0, 0, 1]])])
    return MemoryBackend(rig, [[np.full((3, 4, 3), i, np.uint8)] for i in range(n)], fps=25.0)


def test_keeps_recent_images_by_index_and_forwards_the_source() -> None:
    tap = ImageTap(_backend(), keep=4)
    sets = list(tap)
    assert len(sets) == 20 and tap.rig.names == ["c0"] and tap.live is False
    assert tap.images(19)[0][0, 0, 0] == 19 and tap.images(16) is not None
    assert tap.images(15) is None  # older than `keep`


def test_holds_the_source_back_until_the_renderer_releases() -> None:
    tap = ImageTap(_backend(), keep=2, max_ahead=5)
    assert [tap.read().index for _ in range(5)] == [0, 1, 2, 3, 4]  # 5 unreleased: the limit
    box: list[int] = []
    th = threading.Thread(target=lambda: box.append(tap.read().index), daemon=True)
    th.start()
    th.join(timeout=0.3)
    assert th.is_alive() and box == []  # the sixth read waits for the renderer
    tap.release(0)
    th.join(timeout=10)
    assert box == [5] and tap.images(5) is not None
    tap.release(19)
    assert [fs.index for fs in tap] == list(range(6, 20))


def test_result_tap_hands_over_each_result_once() -> None:
    tap = ResultTap(keep=3)
    for i in range(5):
        tap.bodypad_on_frame(result=i)
    assert tap.take() == [2, 3, 4] and tap.take() == [] and tap.count == 5
