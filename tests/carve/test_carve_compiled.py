"""``carve.kernels``: the compiled walk and cross-view check give the numpy path's results exactly.

The full path's coarse-to-fine walk and the shadow test's cross-view check (``Carver.rescue_shadows``) have a
compiled twin (:mod:`bodypad.pipeline._carve_nb`); both read the same tables and apply the same integer rule,
so the hull (ids, votes, the voxels voted) and the pixels given back must be the same arrays.
"""

from __future__ import annotations

import sys

import cv2
import numpy as np
import pytest

from bodypad.errors import ConfigError
from bodypad.models.config.carve import CarveConfig
from bodypad.models.config.segment import ShadowConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.carve import Carver
from carve_scene import masks_sequence, ring_rig

pytest.importorskip("numba", reason="the compiled path needs numba")

GRID = VoxelGridSpec(lo=(-1, -1, 0), hi=(1.2, 1, 2.2), voxel_m=0.04)


@pytest.fixture(scope="module")
def pair():
    cams = ring_rig(4, size=(320, 240), f=260.0)
    plain = Carver(cams, GRID, CarveConfig(kernels="numpy", path="full"))
    fast = Carver(cams, GRID, CarveConfig(kernels="compiled", path="full"), lut=plain.lut)
    assert plain._nb is None and fast._nb is not None
    return cams, plain, fast


def _noisy(masks, rng, flip):
    return [m ^ (rng.random(m.shape) < flip) for m in masks]


@pytest.mark.parametrize("tolerance,min_views", [(0, 2), (1, 2), (2, 1)])
def test_the_compiled_walk_gives_the_numpy_hull(pair, tolerance, min_views):
    cams, _, _ = pair
    cfg = CarveConfig(path="full", tolerance=tolerance, min_views=min_views)
    plain = Carver(cams, GRID, cfg.model_copy(update={"kernels": "numpy"}))
    fast = Carver(cams, GRID, cfg.model_copy(update={"kernels": "compiled"}), lut=plain.lut)
    rng = np.random.default_rng(tolerance)
    for i, masks in enumerate(masks_sequence(cams, 5, fps=5.0)):
        masks = _noisy(masks, rng, 0.02 * i)   # speckle: many cells pass their rectangle test and then fail
        if i == 3:
            masks[1] = None                    # an absent camera abstains on both paths
        a, b = plain.carve(masks), fast.carve(masks)
        assert len(a) > 100
        np.testing.assert_array_equal(a.indices, b.indices)
        np.testing.assert_array_equal(a.views, b.views)
        np.testing.assert_array_equal(a.centres, b.centres)
        assert plain._last_voted == fast._last_voted   # the same cells reached the voxels (the chooser's work)


def test_a_hull_larger_than_the_output_buffer_grows_it(pair, monkeypatch):
    import bodypad.pipeline.carve as carve_mod

    cams, plain, fast = pair
    full = [np.ones((240, 320), bool)] * 4   # every voxel any camera sees
    fast._out_ids, fast._out_votes = np.empty(7, np.int64), np.empty(7, np.uint8)
    a, b = plain.carve(full), fast.carve(full)
    assert len(b) > 10_000 and len(fast._out_ids) >= len(b)
    np.testing.assert_array_equal(a.indices, b.indices)
    np.testing.assert_array_equal(a.views, b.views)
    # a hull beyond the cap is carved right but not kept as a buffer for the session (the pad's memory)
    monkeypatch.setattr(carve_mod, "_OUT_CAP", 1000)
    fast._out_ids, fast._out_votes = np.empty(7, np.int64), np.empty(7, np.uint8)
    c = fast.carve(full)
    np.testing.assert_array_equal(a.indices, c.indices)
    assert len(fast._out_ids) == 7
    assert len(fast.carve([np.zeros((240, 320), bool)] * 4)) == 0 and len(fast._out_ids) == 7


def _ring(mask: np.ndarray, r: int) -> np.ndarray:
    """The pixels outside ``mask`` within ``r`` + 2 px of it (some beyond the check's band)."""
    m = mask.astype(np.uint8)
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 5, 2 * r + 5))
    return (cv2.dilate(m, k) > 0) & ~mask


@pytest.mark.parametrize("band,min_views,height", [(4.0, 2, 0.4), (8.0, 1, 0.0), (1.0, 3, 0.4), (16.0, 2, 1.0)])
def test_the_compiled_check_gives_back_the_numpy_pixels(pair, band, min_views, height):
    cams, plain, fast = pair
    rng = np.random.default_rng(int(band))
    cfg = ShadowConfig(cross_view_band_px=band, cross_view_min_views=min_views, cross_view_min_height_m=height)
    total = 0
    for i, masks in enumerate(masks_sequence(cams, 4, fps=5.0)):
        cut, shadows = [], []
        for m in masks:
            hole = (rng.random(m.shape) < 0.3) & m   # body pixels the shadow test "removed"
            cut.append(m & ~hole)
            sh = hole | (_ring(m, int(band)) & (rng.random(m.shape) < 0.5))
            shadows.append(None if (i == 2 and len(shadows) == 3) else sh)
        a, ga = plain.rescue_shadows(cut, shadows, cfg)
        b, gb = fast.rescue_shadows(cut, shadows, cfg)
        assert ga == gb
        for x, y, c in zip(a, b, cut):
            assert x.dtype == y.dtype and np.array_equal(x, y)
            assert (x is c) == (y is c)   # a view with nothing given back stays the caller's array on both
        total += ga
    assert total > 100


def test_no_frame_pays_for_a_compilation():
    # numba compiles a kernel once per argument type; the carver's warm-up must cover what its frames pass
    from bodypad.pipeline import _carve_nb

    cams = ring_rig(3, size=(160, 120), f=130.0)
    carver = Carver(cams, GRID, CarveConfig(kernels="compiled", path="full"))
    before = [list(k.signatures) for k in (_carve_nb.full_hull, _carve_nb.rescue_view)]
    for masks in masks_sequence(cams, 3, fps=5.0):
        shadows = [_ring(m, 4) for m in masks]
        checked, _ = carver.rescue_shadows([m.astype(np.uint8) * 255 for m in masks], shadows, ShadowConfig())
        carver.carve(checked)
    assert [list(k.signatures) for k in (_carve_nb.full_hull, _carve_nb.rescue_view)] == before


def test_carve_kernels_compiled_without_numba_is_a_config_error_naming_the_field(monkeypatch, caplog):
    cams = ring_rig(2, size=(64, 48), f=50.0)
    grid = VoxelGridSpec(lo=(-0.5, -0.5, 0), hi=(0.5, 0.5, 1.0), voxel_m=0.1)
    monkeypatch.setitem(sys.modules, "bodypad.pipeline._carve_nb", None)
    with pytest.raises(ConfigError) as e:
        Carver(cams, grid, CarveConfig(kernels="compiled"))
    assert e.value.field == "carve.kernels" and "numpy" in str(e.value)
    assert Carver(cams, grid, CarveConfig(kernels="auto"))._nb is None
    assert "numba cannot be imported" in caplog.text
