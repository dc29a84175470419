"""The compiled MOG2 (bodypad_mog2.gmm) against OpenCV's: the same masks and background to the bit while learning,
OpenCV's decisions at rate 0 without touching the model, and the segmenter's masks unchanged."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from bodypad.errors import ConfigError
from bodypad.models.config.segment import SegmentConfig

from .scenes import background, noisy, paint, player_mask

pytest.importorskip("numba", reason="the compiled MOG2 needs numba")
plugin = pytest.importorskip("bodypad_mog2.plugin", reason="the mog2 plugin is not installed")


def pair(**kw):
    cv = plugin.Mog2Extractor(None, SegmentConfig(kernels="opencv", **kw))
    nb = plugin.Mog2Extractor(None, SegmentConfig(kernels="compiled", **kw))
    assert not cv.compiled and nb.compiled
    return cv, nb


def frames(n, seed=0):
    """A noisy background with a player (a shirt-coloured figure) sliding across it, and flicker."""
    rng = np.random.default_rng(seed)
    bg = background(7)
    out = []
    for i in range(n):
        img = noisy(bg, rng)
        if i % 3:
            img = paint(img, np.roll(player_mask(), 9 * i, axis=1), (40 + 7 * i % 200, 170, 60))
        if i % 5 == 0:
            img = np.clip(img.astype(np.int16) + int(rng.integers(-12, 12)), 0, 255).astype(np.uint8)
        out.append(img)
    return out


def test_learning_equals_opencv_to_the_bit_on_every_rate_and_on_any_tiles():
    # The per-tile first frames (OpenCV's 1/min(2n, history) whatever is asked), rates in (0, 1), OpenCV's own
    # rate (-1) and a restart (>= 1), on random sets of tiles: masks and backgrounds equal at every step.
    cv, nb = pair(mixtures=3, var_min=4.0, var_threshold=6.0)
    rng = np.random.default_rng(1)
    imgs = frames(40)
    h, w = imgs[0].shape[:2]
    t = cv.tile
    assert np.array_equal(cv.apply(imgs[0], learning_rate=0.02), nb.apply(imgs[0], learning_rate=0.02))
    rates = [0.02, 0.5, -1, 0.002, 1.0, 0.05, 0.25]
    for i, img in enumerate(imgs[1:]):
        rate = rates[i % len(rates)]
        r0, q0 = int(rng.integers(0, 3)), int(rng.integers(0, 3))
        crop = img[r0 * t:, q0 * t:]
        rows, cols = -(-crop.shape[0] // t), -(-crop.shape[1] // t)
        tiles = rng.random((rows, cols)) < 0.6
        a = cv.apply_region(crop, q0 * t, r0 * t, learning_rate=rate, tiles=tiles)
        b = nb.apply_region(crop, q0 * t, r0 * t, learning_rate=rate, tiles=tiles)
        assert np.array_equal(a, b), (i, rate, int((a != b).sum()))
        assert np.array_equal(cv.background(), nb.background()), (i, rate)
    assert np.array_equal(cv.apply(imgs[5], learning_rate=0.01), nb.apply(imgs[5], learning_rate=0.01))
    assert 0 < nb._gmm.used.mean() <= 3 and (nb._gmm.used == 3).any()   # the mixtures were exercised whole
    assert h and w


@pytest.mark.parametrize("mixtures,var_min", [(3, 4.0), (5, 9.0), (1, 2.0)])
def test_detection_at_rate_0_decides_as_opencv_and_leaves_the_model_alone(mixtures, var_min):
    cv, nb = pair(mixtures=mixtures, var_min=var_min, var_threshold=6.0)
    imgs = frames(36, seed=mixtures)
    for img in imgs[:24]:
        assert np.array_equal(cv.apply(img, learning_rate=0.05), nb.apply(img, learning_rate=0.05))
    g = nb._gmm
    before = (g.weight.copy(), g.model.copy(), g.used.copy())
    fg = 0
    for img in imgs[24:]:
        a = cv.apply(img, learning_rate=0)
        b = nb.apply(img, learning_rate=0)
        assert np.array_equal(a, b)
        fg += int((b > 0).sum())
        t = nb.tile
        assert np.array_equal(cv.apply_region(img[t:, 2 * t:], 2 * t, t, learning_rate=0),
                              nb.apply_region(img[t:, 2 * t:], 2 * t, t, learning_rate=0))
    assert fg > 1000                                   # the player was there to be decided
    for x, y in zip(before, (g.weight, g.model, g.used)):
        assert np.array_equal(x, y)                    # read-only at rate 0


def test_a_tile_first_seen_at_rate_0_learns_its_first_frame_as_opencv_does():
    cv, nb = pair()
    imgs = frames(6)
    t = cv.tile
    tiles = np.zeros((-(-imgs[0].shape[0] // t), -(-imgs[0].shape[1] // t)), bool)
    tiles[1, 1] = True
    cv.apply(imgs[0], learning_rate=0.05)
    nb.apply(imgs[0], learning_rate=0.05)
    for img in imgs[1:]:
        assert np.array_equal(cv.apply_region(img, 0, 0, learning_rate=0, tiles=tiles),
                              nb.apply_region(img, 0, 0, learning_rate=0, tiles=tiles))
        tiles = ~tiles                                  # the others' first frame after the whole-frame one


def test_the_segmenters_masks_are_the_same_with_either_model(registry_world):
    from bodypad.pipeline.segment import Segmenter

    world, frames_, pm = registry_world
    out, shadows = {}, {}
    for impl in ("opencv", "compiled"):
        seg = Segmenter(world.rig, SegmentConfig(kernels=impl), pm)
        out[impl], shadows[impl] = [], []
        for imgs in frames_:
            out[impl].append([m.copy() for m in seg.apply(list(imgs))])
            shadows[impl].append([seg.last_shadow(c) for c in range(len(imgs))])
    fg = dark = 0
    for a, b in zip(out["opencv"], out["compiled"]):
        for x, y in zip(a, b):
            assert np.array_equal(x, y)
            fg += int(y.sum())
    for a, b in zip(shadows["opencv"], shadows["compiled"]):   # the cross-view check's candidates
        for x, y in zip(a, b):
            assert (x is None) == (y is None) and (x is None or np.array_equal(x, y))
            dark += 0 if y is None else int(y.sum())
    assert fg > 0 and dark > 0


@pytest.fixture(scope="module")
def registry_world():
    from bodypad.plugins import make_plugin_manager
    from bodypad.synthetic import World

    world = World("woman", motion="locomotion", cameras=2, size=(320, 240), seconds=3.0, scenario=("empty_start:1",))
    return world, [world.render(i)[0] for i in range(world.n_frames)], make_plugin_manager()


def test_compiled_without_numba_is_a_config_error_naming_the_field(monkeypatch, caplog):
    monkeypatch.setitem(sys.modules, "bodypad_mog2.gmm", None)      # import fails as without numba
    with pytest.raises(ConfigError) as e:
        plugin.mog2_compiled("compiled")
    assert e.value.field == "segment.kernels"
    assert plugin.mog2_compiled("auto") is False
    assert "numba cannot be imported" in caplog.text
    assert plugin.mog2_compiled("opencv") is False


def test_no_frame_pays_for_a_compilation(registry_world):
    # numba compiles a kernel once per argument layout; warm_up must cover every layout a segmenter passes
    # (whole images and regions' crops), or a worker stalls ~1 s mid-session (and its memory steps up).
    from bodypad.pipeline import _segment_nb
    from bodypad.pipeline.segment import Segmenter
    from bodypad_mog2 import gmm

    kernels = [gmm._learn, gmm._detect, gmm._background, _segment_nb.shadow_box, _segment_nb.hide_stats,
               _segment_nb.hide_put, _segment_nb.shadow_dark, _segment_nb.gain_stats]
    world, frames_, pm = registry_world
    seg = Segmenter(world.rig, SegmentConfig(kernels="compiled"), pm)     # warms both modules up
    before = [list(k.signatures) for k in kernels]
    for imgs in frames_:
        seg.apply(list(imgs))
    assert [list(k.signatures) for k in kernels] == before
