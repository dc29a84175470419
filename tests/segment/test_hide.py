"""The hidden pixels' teaching image (``segment._hide``) equals the plain (N, 3) expressions, bit for bit.

The segmenter computes it a channel at a time on flat pixel indices (numpy's boolean row selection on rows
of three is slow); this is the plain version it replaced, kept here as the definition.
"""

import numpy as np
import pytest

from bodypad.pipeline.segment import _hide


def _plain(image, background, hidden, rng, sample=1000):
    out = image.copy()
    if rng is None:
        out[hidden] = background[hidden]
        return out
    seen = np.flatnonzero(~hidden.ravel())
    bg_hidden = background[hidden].astype(np.float32)
    if len(seen) >= 50:
        seen = seen[::max(1, len(seen) // sample)]
        i_s = image.reshape(-1, 3)[seen].astype(np.float32)
        b_s = background.reshape(-1, 3)[seen].astype(np.float32)
        ratio = np.median(i_s / np.maximum(b_s, 1.0), axis=0).astype(np.float32)
        d = i_s - b_s * ratio
        sd = 1.4826 * np.median(np.abs(d - np.median(d, axis=0).astype(np.float32)), axis=0).astype(np.float32)
        bg_hidden = bg_hidden * ratio + rng.standard_normal(bg_hidden.shape, dtype=np.float32) * sd.astype(np.float32)
    out[hidden] = np.clip(np.rint(bg_hidden), 0, 255).astype(np.uint8)
    return out


def _band(seed, hidden_frac, shape=(32, 640)):
    rng = np.random.default_rng(seed)
    bg = rng.integers(0, 256, (*shape, 3), dtype=np.uint8)
    gain = rng.uniform(0.9, 1.1, 3)
    img = np.clip(bg * gain + rng.normal(0, 4, bg.shape), 0, 255).astype(np.uint8)
    hidden = np.zeros(shape, bool)
    w = int(shape[1] * hidden_frac)
    x0 = int(rng.integers(0, shape[1] - w + 1))
    hidden[:, x0:x0 + w] = True
    hidden &= rng.random(shape) < 0.9  # ragged, like a dilated mask's rows
    img[hidden] = (200, 30, 40)  # the player's colour
    return img, bg, hidden


def _compiled_available():
    from bodypad.pipeline.segment_compiled import compiled_loops

    try:
        return compiled_loops("compiled")
    except Exception:  # noqa: BLE001 - no numba: the compiled variant is skipped below
        return False


@pytest.mark.parametrize("seed,frac", [(0, 0.1), (1, 0.35), (2, 0.9), (3, 1.0), (4, 0.0)])
@pytest.mark.parametrize("noise", [True, False])
@pytest.mark.parametrize("compiled", [False, True])
def test_hide_equals_the_plain_expressions(seed, frac, noise, compiled):
    if compiled and not _compiled_available():
        pytest.skip("the compiled loops need numba")
    img, bg, hidden = _band(seed, frac)
    r1, r2 = (np.random.default_rng(seed), np.random.default_rng(seed)) if noise else (None, None)
    fast, plain = _hide(img, bg, hidden, r1, 1000, compiled=compiled), _plain(img, bg, hidden, r2, 1000)
    assert fast.dtype == np.uint8 and fast.shape == img.shape
    assert np.array_equal(fast, plain)
    if noise:  # the same draws were taken: the generators are in the same state afterwards
        assert r1.bit_generator.state == r2.bit_generator.state
        if 0 < frac < 1:
            assert not np.array_equal(fast[hidden], bg[hidden])  # noise and gain were applied


@pytest.mark.parametrize("compiled", [False, True])
def test_hide_of_a_non_contiguous_crop(compiled):
    if compiled and not _compiled_available():
        pytest.skip("the compiled loops need numba")
    img, bg, hidden = _band(5, 0.4, shape=(40, 700))
    crop, bgc, hc = img[4:36, 30:670], bg[4:36], hidden[4:36, 30:670]  # a crop of a bigger (blurred) image
    bgc = np.ascontiguousarray(bg[4:36, 30:670])
    out = _hide(crop, bgc, hc, np.random.default_rng(9), compiled=compiled)
    assert np.array_equal(out, _plain(np.ascontiguousarray(crop), bgc, hc, np.random.default_rng(9)))
    assert np.shares_memory(out, img) is False
