"""Clip background outside where the player is known to be (the second pass of bodypad track)."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.models.config.segment import SegmentConfig

clip = pytest.importorskip("bodypad_mog2.clip")


def _clip(n: int = 20, stay: float = 0.8, k: int = 1):
    rng = np.random.default_rng(3)
    bg = np.kron(rng.integers(40, 200, (6, 8, 3)), np.ones((10 * k, 10 * k, 1))).astype(np.uint8)  # smooth patches
    frames, where = [], []
    for i in range(n):
        f = bg.copy()
        m = np.zeros((60 * k, 80 * k), bool)
        x = 30 if i < stay * n else 60                 # the player stands at x = 30 most of the time
        m[10 * k:50 * k, x * k:(x + 12) * k] = True
        f[m] = (200, 150, 120) + rng.integers(-3, 4, (int(m.sum()), 3))
        frames.append(f)
        where.append(m)
    return bg, np.stack(frames), np.stack(where)


def test_the_densest_mode_alone_keeps_a_player_who_stands_still():
    bg, stack, _ = _clip()
    mode, _ = clip.mode_background(stack, tolerance=12)
    assert np.abs(mode[30, 35] - (200, 150, 120)).max() < 10   # the mode is the player there


def test_excluding_where_the_player_is_recovers_the_background_behind_them():
    bg, stack, where = _clip()
    out, hidden = clip.background_excluding(stack, where, tolerance=12)
    assert not hidden.any()
    assert np.abs(out.astype(int) - bg.astype(int)).max() <= 12


def test_a_pixel_never_uncovered_is_inpainted_from_its_surroundings():
    bg, stack, where = _clip(stay=1.0)
    out, hidden = clip.background_excluding(stack, where, tolerance=12)
    assert hidden[30, 35] and not hidden[5, 5]
    assert np.abs(out[30, 35].astype(int) - (200, 150, 120)).max() > 30    # not the player's colour


def test_the_extractor_primed_with_exclusions_finds_the_player_in_every_frame():
    bg, stack, where = _clip(k=4)
    plain = clip.ClipModeExtractor(None, SegmentConfig.for_recording())
    plain.prime(list(stack))
    assert (plain.apply(stack[0]) > 0)[where[0]].mean() < 0.5   # the standing player is background to it
    ext = clip.ClipModeExtractor(None, SegmentConfig.for_recording())
    ext.prime(list(stack), exclude=list(where))
    fg = ext.apply(stack[0]) > 0
    assert fg[where[0]].mean() > 0.9 and fg[~where[0]].mean() < 0.05
    with pytest.raises(ValueError, match="one mask per image"):
        ext.prime(list(stack), exclude=list(where[:3]))
