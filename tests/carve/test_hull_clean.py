"""Hull cleanup for recordings: the player's connected part is kept, leftovers apart from it dropped."""

from __future__ import annotations

import numpy as np

from bodypad.camera import Camera
from bodypad.models.camera import CameraSpec
from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.hull_clean import BodySelector, consistent_masks, project_hull, select_body
from bodypad.pipeline.types import Hull

GRID = VoxelGridSpec(lo=(-1.0, -1.0, 0.0), hi=(1.0, 1.0, 2.0), voxel_m=0.02)


def _hull(boxes: list[tuple[tuple[int, int, int], tuple[int, int, int]]]) -> Hull:
    ijk = np.concatenate([np.stack(np.meshgrid(*[np.arange(a, b) for a, b in zip(lo, hi)], indexing="ij"),
                                   axis=-1).reshape(-1, 3) for lo, hi in boxes]).astype(np.int32)
    centres = np.asarray(GRID.lo) + (ijk + 0.5) * GRID.voxel_m
    return Hull(indices=ijk, centres=centres, views=np.full(len(ijk), 4, np.uint8), n_views=4, voxel_m=GRID.voxel_m)


def test_the_largest_part_is_kept_and_a_far_leftover_dropped():
    body = ((40, 40, 0), (55, 50, 85))
    leftover = ((80, 80, 40), (95, 95, 55))        # a box a metre away, smaller
    out, c = select_body(_hull([body, leftover]), GRID.shape)
    assert len(out) == 15 * 10 * 85
    assert np.all(out.indices[:, 0] < 60)
    assert np.linalg.norm(c[:2] - out.centres[:, :2].mean(axis=0)) < 1e-9


def test_a_cut_off_hand_next_to_the_body_is_kept():
    body = ((40, 40, 0), (55, 50, 85))
    hand = ((58, 44, 60), (62, 48, 64))            # 3 voxels (6 cm) away, 64 voxels
    out, _ = select_body(_hull([body, hand]), GRID.shape)
    assert len(out) == 15 * 10 * 85 + 64


def test_the_selector_follows_the_body_it_kept_rather_than_a_bigger_newcomer():
    sel = BodySelector(GRID.shape)
    first = sel(_hull([((40, 40, 0), (50, 50, 85))]))
    big_other = ((75, 75, 0), (95, 95, 85))         # bigger, 60 cm away
    out = sel(_hull([((41, 40, 0), (51, 50, 85)), big_other]))
    assert len(out) == len(first) and np.all(out.indices[:, 0] < 60)


def _camera() -> Camera:
    return Camera.from_spec(CameraSpec(name="c", size=(200, 150), matrix=[[150, 0, 99.5], [0, 150, 74.5], [0, 0, 1]],
                                       distortions=[0, 0, 0, 0], rotation=[0, 0, 0], translation=[0, 0, 3]))


def test_a_mask_pixel_no_voxel_projects_to_is_dropped():
    cam = _camera()
    hull = _hull([((45, 45, 0), (55, 55, 10))])      # a 20 cm cube around the z axis, 3 m in front of the camera
    m = np.zeros((150, 200), bool)
    m[60:90, 85:115] = True                         # where the cube is
    m[10:20, 10:20] = True                          # a leftover no voxel explains
    proj = project_hull(hull.centres, hull.voxel_m, [cam], [(200, 150)])[0]
    assert proj[75, 100] and not proj[15, 15]
    out = consistent_masks([m, None], hull, [cam, cam])
    assert out[1] is None
    assert out[0][75, 100] and not out[0][10:20, 10:20].any()
    assert out[0].sum() <= m.sum()
