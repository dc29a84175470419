"""The cross-view check of the shadow test (``Carver.rescue_shadows``): a body pixel the shadow test removed in
one view comes back when the other views see body along its ray; a shadow on the floor does not."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from bodypad.errors import BodypadInputError
from bodypad.models.config.carve import CarveConfig
from bodypad.models.config.segment import ShadowConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.carve import Carver
from carve_scene import player_capsules, player_masks, ring_rig

GRID = VoxelGridSpec(lo=(-1, -1, 0), hi=(1.5, 1, 2.2), voxel_m=0.03)


@pytest.fixture(scope="module")
def scene():
    cams = ring_rig(4, size=(320, 240), f=260.0)
    return cams, Carver(cams, GRID, CarveConfig()), player_masks(cams, 0.0)


def _disc(cam, point, r: int) -> np.ndarray:
    """(H, W) bool disc of radius ``r`` px round the projection of a world point."""
    w, h = cam.size
    u, v = np.round(cam.project(np.asarray(point, float)[None])[0]).astype(int)
    d = np.zeros((h, w), np.uint8)
    cv2.circle(d, (int(u), int(v)), r, 1, -1)
    return d.astype(bool)


def _cut(masks, view, region):
    """Masks with ``region`` removed from ``view``'s, and the shadow masks saying the shadow test removed it."""
    cut = [m.copy() for m in masks]
    cut[view] &= ~region
    shadows = [None] * len(masks)
    shadows[view] = region & masks[view]
    return cut, shadows


def _shin_point(z: float) -> np.ndarray:
    knee, foot, _ = player_capsules(0.0)[3]  # the first leg's lower part
    s = (knee[2] - z) / (knee[2] - foot[2])
    return knee + s * (foot - knee)


def test_a_body_patch_taken_for_shadow_comes_back(scene):
    cams, carver, masks = scene
    hole = _disc(cams[0], (0.5, 0.0, 1.2), 3) & masks[0]  # on the torso, well above the floor
    assert hole.sum() > 20
    cut, shadows = _cut(masks, 0, hole)
    out, given = carver.rescue_shadows(cut, shadows, ShadowConfig(cross_view_band_px=8.0))  # 4 px at 320 px width
    back = out[0] & hole
    assert given == int(back.sum()) and np.array_equal(out[0] & ~hole, cut[0])  # only the removed patch
    # nearly all of it: a pixel comes back only through a voxel centre that projects onto it (3 cm voxels,
    # ~1.2 cm pixels here), and the patch's edge pixels may have none inside the others' silhouettes
    assert given >= 0.8 * hole.sum()
    assert all(out[c] is cut[c] for c in (1, 2, 3))  # untouched views are the caller's own arrays
    assert not cut[0][hole].any()  # the input was not changed


def test_low_support_is_not_enough_a_floor_shadow_stays_out(scene):
    cams, carver, masks = scene
    shin = _disc(cams[0], _shin_point(0.22), 2) & masks[0]
    assert shin.sum() > 5
    cut, shadows = _cut(masks, 0, shin)
    out, given = carver.rescue_shadows(cut, shadows, ShadowConfig(cross_view_min_height_m=0.4))
    assert given == 0 and out[0] is cut[0]
    out, given = carver.rescue_shadows(cut, shadows, ShadowConfig(cross_view_min_height_m=0.0))  # the height rule is what kept it out
    assert given > 0 and out[0][shin].mean() > 0.5

    foot = player_capsules(0.0)[3][1]
    floor = np.zeros_like(masks[0])
    for dx, dy in ((0.12, 0), (-0.12, 0), (0, 0.12), (0, -0.12), (0.09, 0.09), (-0.09, -0.09)):
        floor |= _disc(cams[0], (foot[0] + dx, foot[1] + dy, 0.0), 4)
    floor &= ~masks[0]
    assert floor.sum() > 30
    shadows = [floor, None, None, None]
    out, given = carver.rescue_shadows(masks, shadows, ShadowConfig(cross_view_band_px=8.0))
    assert given == 0


def test_only_pixels_near_the_mask_are_checked(scene):
    cams, carver, masks = scene
    hole = _disc(cams[0], (0.5, 0.0, 1.15), 8) & masks[0]
    cut, shadows = _cut(masks, 0, hole)
    out, given = carver.rescue_shadows(cut, shadows, ShadowConfig(cross_view_band_px=4.0))  # 2 px at 320 px width
    dist = cv2.distanceTransform((~cut[0]).astype(np.uint8), cv2.DIST_L2, 5)
    back = out[0] & hole
    assert 0 < given == int(back.sum()) < int(hole.sum())
    assert dist[back].max() <= 2.5 and not back[dist > 3].any()  # the ring within the band, not the middle


def test_two_views_cannot_confirm_each_other_with_min_views_2(scene):
    cams, carver, masks = scene
    hole = _disc(cams[0], (0.5, 0.0, 1.2), 3) & masks[0]
    cut, shadows = _cut(masks, 0, hole)
    two = [cut[0], cut[1], None, None]
    out, given = carver.rescue_shadows(two, shadows, ShadowConfig(cross_view_min_views=2))
    assert given == 0
    out, given = carver.rescue_shadows(two, shadows, ShadowConfig(cross_view_min_views=1))
    assert given > 0
    carver.carve(masks)  # the camera set changes back: the carver is still consistent
    assert len(carver.carve(masks)) == len(Carver(cams, GRID, CarveConfig(), lut=carver.lut).carve(masks))


def test_bad_shadow_masks_are_input_errors(scene):
    cams, carver, masks = scene
    with pytest.raises(BodypadInputError, match="shadows"):
        carver.rescue_shadows(masks, [None, None])
    with pytest.raises(BodypadInputError, match=r"shadows\[2\].*shape"):
        carver.rescue_shadows(masks, [None, None, np.zeros((5, 5), bool), None])


@pytest.mark.parametrize("on", [True, False])
def test_the_pipeline_checks_before_carving_and_reports_the_checked_masks(scene, on):
    from bodypad.models.config import PadConfig
    from bodypad.pipeline.run import Pipeline

    cams, _, masks = scene
    cfg = PadConfig.model_validate({"carve": {"bounds": [list(GRID.lo), list(GRID.hi)], "voxel_m": GRID.voxel_m},
                                    "segment": {"shadow": {"cross_view": on, "cross_view_band_px": 8.0}}})
    pipe = Pipeline(cams.to_rig(), cfg, processes=0)
    hole = _disc(cams[0], (0.5, 0.0, 1.2), 3) & masks[0]
    cut, shadows = _cut(masks, 0, hole)
    whole = pipe.process_masks(0, 0.0, masks)
    res = pipe.process_masks(1, 0.04, cut, shadows=shadows)
    back = res.masks[0] & hole
    assert (back.sum() >= 0.8 * hole.sum()) if on else (res.masks[0] is cut[0])
    assert (len(res.hull) == len(whole.hull)) == on  # given back, the patch carves nothing away
    pipe.close()


def test_recordings_get_the_check_too(scene):
    from bodypad.pipeline.recording import RecordingStages

    cams, carver, masks = scene
    hole = _disc(cams[0], (0.5, 0.0, 1.2), 3) & masks[0]
    cut, shadows = _cut(masks, 0, hole)
    on = RecordingStages(carver, cams, consistent=False, shadow=ShadowConfig(cross_view_band_px=8.0))
    off = RecordingStages(carver, cams, consistent=False, shadow=ShadowConfig(cross_view=False))
    assert on(cut, shadows)[0][0][hole].mean() >= 0.8
    assert off(cut, shadows)[0][0] is cut[0] and on(cut)[0][0] is cut[0]  # off, or no shadows given: as before


def test_the_checks_height_table_is_the_centres_height(scene):
    # the check's floor test reads a per-voxel table instead of computing the centres of its candidates
    _, carver, _ = scene
    lut = carver.lut
    for h in (0.0, 0.4, 0.41, 1.0, 5.0):
        tab = lut.z_at_least(h)
        assert tab.shape == (lut.n_ids,)
        ids = np.flatnonzero((lut.pix != lut.sentinel).any(axis=0))
        _, cen = lut.ijk_and_centres(ids.astype(np.int64))
        assert np.array_equal(tab[ids], cen[:, 2] >= h)
        sx, sy, sz = GRID.shape  # padding voxels (outside the grid) are never high
        zs = GRID.lo[2] + (np.arange(sz) + 0.5) * GRID.voxel_m
        assert tab.sum() == sx * sy * int((zs >= h).sum())
