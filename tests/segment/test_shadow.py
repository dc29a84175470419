"""Shadow removal: a darker copy of the background is a shadow; an object is not."""

from __future__ import annotations

import numpy as np

from bodypad.models.config.segment import ShadowConfig
from bodypad.pipeline.segment_shadow import shadow_mask, shadow_scores

from .scenes import background


def test_darker_copy_of_background_is_shadow_object_is_not():
    bg = background(1)
    img = bg.copy()
    cand = np.zeros(bg.shape[:2], bool)
    img[50:100, 50:150] = (bg[50:100, 50:150] * 0.65).astype(np.uint8)   # cast shadow
    cand[50:100, 50:150] = True
    img[150:200, 50:150] = (30, 160, 60)                                  # a green shirt
    cand[150:200, 50:150] = True
    sh = shadow_mask(img, bg, cand, ShadowConfig())
    assert sh[50:100, 50:150].mean() > 0.97
    assert sh[150:200, 50:150].mean() < 0.03
    assert not (sh & ~cand).any()


def test_too_dark_or_brighter_is_not_shadow():
    bg = np.full((10, 10, 3), (100, 140, 180), np.uint8)
    cand = np.ones((10, 10), bool)
    cfg = ShadowConfig()
    very_dark = (bg * (cfg.min_ratio * 0.5)).astype(np.uint8)   # black hair on a wall: an object
    brighter = np.clip(bg * 1.2, 0, 255).astype(np.uint8)
    assert not shadow_mask(very_dark, bg, cand, cfg).any()
    assert not shadow_mask(brighter, bg, cand, cfg).any()


def test_thresholds_come_from_config():
    bg = np.full((4, 4, 3), (100, 140, 180), np.uint8)
    img = (bg * 0.6).astype(np.uint8)
    cand = np.ones((4, 4), bool)
    assert shadow_mask(img, bg, cand, ShadowConfig()).all()
    assert not shadow_mask(img, bg, cand, ShadowConfig(min_ratio=0.7)).any()
    assert not shadow_mask(img, bg, cand, ShadowConfig(enabled=False)).any()


def test_scores_ratio_and_chroma():
    b = np.array([[100.0, 100.0, 100.0], [50.0, 100.0, 200.0]])
    a, c = shadow_scores(b * 0.5, b)
    np.testing.assert_allclose(a, 0.5, atol=1e-6)
    np.testing.assert_allclose(c, 0.0, atol=1e-6)
    a, c = shadow_scores(np.array([[200.0, 100.0, 50.0]]), b[1:])
    assert c[0] > 0.5
