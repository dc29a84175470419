"""The slow background update left for later (``Segmenter(defer_teaching=True)``, what the worker processes do
so a mask is handed on before its camera's band of tiles is taught): the same masks and shadow pixels, and the
deferred teaching never reads the caller's image after ``apply_one`` returned (the workers' shared buffers are
refilled while it runs)."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment import Segmenter


@pytest.fixture(scope="module")
def frames():
    from bodypad.synthetic import World

    world = World("man", motion="commands", cameras=2, size=(160, 120), seed=5, seconds=4.0)
    return world, [list(world.frame(i)) for i in range(world.n_frames)]


@pytest.mark.parametrize("blur_px", [3, 0], ids=["blurred", "unblurred"])  # 0: the band's rows are views of the image
def test_deferred_teaching_gives_the_same_masks_and_never_reads_the_image_later(frames, blur_px):
    world, sets = frames
    cfg = SegmentConfig(blur_px=blur_px, gain_compensation=False)
    plain, later = Segmenter(world.rig, cfg), Segmenter(world.rig, cfg, defer_teaching=True)
    deferred = 0
    for i, images in enumerate(sets):
        a = plain.apply(images)
        mine = [img.copy() for img in images]  # the caller's buffers
        b = later.apply(mine)
        deferred += sum(v.pending is not None for v in later._views)
        for img in mine:  # refilled before the teaching runs, as a worker's shared buffer may be
            img[:] = 255 - img
        if i % 2:
            later.finish_teaching()  # a worker does this after answering; otherwise the next frame does it
        for c in range(2):
            assert np.array_equal(a[c], b[c]), f"frame {i} camera {c}"
            sa, sb = plain.last_shadow(c), later.last_shadow(c)
            assert (sa is None) == (sb is None) and (sa is None or np.array_equal(sa, sb)), f"frame {i} camera {c}"
    # 4 rows of 32-px tiles at 160x120, one band every 16 frames per row: ~1 frame in 4 per camera has one
    assert deferred > 25  # (not an empty test)
    assert sum(int(m.sum()) for m in b) > 50  # a player is in view at the end
    later.finish_teaching()
    assert all(v.pending is None for v in later._views)
    assert [later.path_counts(c) for c in range(2)] == [plain.path_counts(c) for c in range(2)]
