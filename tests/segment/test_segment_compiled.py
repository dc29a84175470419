"""The segmenter's compiled shadow test equals the OpenCV definition to the bit (boundaries included).

Honest limit: the order of the chroma bound's product ((B·B)·B·B·c² against B·B·(B·B·c²)) is not pinned down by
these cases — no pixel among 60 million random shadow-like ones sits between the two roundings.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from bodypad.errors import ConfigError
from bodypad.models.config.segment import ShadowConfig
from bodypad.pipeline.segment_compiled import compiled_loops
from bodypad.pipeline.segment_shadow import shadow_mask

pytest.importorskip("numba", reason="the compiled loops need numba")


def boundary_pixels():
    """Pixels exactly on each bound of the default test (in float32 as OpenCV computes it)."""
    bg = np.full((12, 12, 3), 100, np.uint8)   # >= 64 pixels: not the tiny-box path
    img = bg.copy()
    img[0, 0] = 40        # I·B = 0.4 · B·B exactly: on min_ratio (kept with >=)
    img[0, 1] = 39        # just below it
    img[0, 2] = 97        # on max_ratio 0.97 (kept with <=)
    img[0, 3] = 98        # above it
    bg[1, 0] = (20, 20, 20)
    img[1, 0] = (10, 10, 10)   # B·B = 3 · 20² exactly: on min_background (kept with >=)
    bg[1, 1] = (19, 20, 20)
    img[1, 1] = (10, 10, 10)   # below it
    return img, bg


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_shadow_test_equals_opencvs(seed):
    assert compiled_loops("compiled")
    rng = np.random.default_rng(seed)
    bg = rng.integers(0, 256, (120, 160, 3), np.uint8)
    a = rng.uniform(0.3, 1.1, (120, 160, 1))
    img = np.clip(bg * a + rng.normal(0, 3, bg.shape), 0, 255).astype(np.uint8)
    cand = rng.random((120, 160)) < 0.7
    for cfg in (ShadowConfig(), ShadowConfig(min_ratio=0.55, max_ratio=0.9, max_chroma=0.02, min_background=35)):
        want = shadow_mask(img, bg, cand, cfg)
        got = shadow_mask(img, bg, cand, cfg, compiled=True)
        assert want.sum() > 500 and np.array_equal(got, want)
    bimg, bbg = boundary_pixels()
    all_ = np.ones(bimg.shape[:2], bool)
    want = shadow_mask(bimg, bbg, all_, ShadowConfig())
    assert want[0, 0] and not want[0, 1] and want[0, 2] and not want[0, 3] and want[1, 0] and not want[1, 1]
    assert np.array_equal(shadow_mask(bimg, bbg, all_, ShadowConfig(), compiled=True), want)


def test_compiled_loops_without_numba_is_a_config_error_naming_the_field(monkeypatch, caplog):
    monkeypatch.setitem(sys.modules, "bodypad.pipeline._segment_nb", None)
    with pytest.raises(ConfigError) as e:
        compiled_loops("compiled")
    assert e.value.field == "segment.kernels"
    assert compiled_loops("auto") is False and "numba cannot be imported" in caplog.text
    assert compiled_loops("opencv") is False
