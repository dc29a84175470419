"""Cleanup and the paper's region merging: overlap, x-distance, summed area; specks and distractors dropped."""

from __future__ import annotations

import numpy as np

from bodypad.models.config.segment import RegionConfig
from bodypad.pipeline.segment_regions import Region, fill_small_holes, merge_regions, player_mask, regions

from .scenes import player_mask as stick


def _mask(*boxes: tuple[int, int, int, int], size=(640, 480)) -> np.ndarray:
    m = np.zeros(size[::-1], np.uint8)
    for x0, y0, x1, y1 in boxes:
        m[y0:y1, x0:x1] = 255
    return m


CFG = RegionConfig(open_px=0, close_px=0, grow_px=0)
BODY = (300, 100, 340, 400)  # 40 × 300 = 12 000 px²


def test_piece_overlapping_horizontally_merges():
    hand = (310, 60, 330, 90)  # above the head, gap 10 px, x-range inside the body's
    out = player_mask(_mask(BODY, hand), CFG)
    assert out[70, 320] and out[200, 320]


def test_piece_within_x_distance_merges_far_one_does_not():
    near = (360, 150, 380, 170)   # 20 px right of the body
    far = (500, 150, 540, 190)    # 160 px away: a second person / distractor
    out = player_mask(_mask(BODY, near, far), CFG)
    assert out[160, 370]
    assert not out[170, 520]


def test_large_distractor_is_dropped_and_player_kept():
    bystander = (40, 80, 85, 330)   # a bit smaller than the player, far to the left
    out = player_mask(_mask(BODY, bystander), CFG)
    assert out[200, 320] and not out[200, 60]


def test_a_larger_person_seeds_but_a_region_continuing_the_last_mask_is_kept_too():
    # issue 11: two people in one view; the one nearer the camera (larger) walks away from the player.
    # One view cannot tell which is the player: the region that was the player a frame ago stays.
    other = (40, 60, 110, 470)      # 70 × 410: larger than the player, far to the left
    m = _mask(BODY, other)
    assert not player_mask(m, CFG)[200, 320]                       # alone, the larger region seeds
    last = _mask((300, 102, 340, 402))                             # the player a frame ago (moved 2 px)
    out = player_mask(m, CFG, previous=last)
    assert out[200, 320] and out[200, 60]                          # both people; 3D selection decides
    # a region that merely appears where nothing was (a new bystander, a reflection) gets no such pass
    out = player_mask(_mask(BODY, (40, 80, 85, 330)), CFG, previous=_mask(BODY))
    assert out[200, 320] and not out[200, 60]


def test_a_continuing_region_too_small_to_seed_does_not_come_back_on_its_own():
    speck = (500, 200, 515, 215)   # 225 px² < seed_min_area_px2, 160 px away: not a piece of the player
    out = player_mask(_mask(BODY, speck), CFG, previous=_mask(BODY, speck))
    assert out[200, 320] and not out[207, 507]


def test_nothing_below_the_feet():
    glare = (300, 420, 340, 440)   # floor reflection 20 px under the feet
    out = player_mask(_mask(BODY, glare), CFG)
    assert not out[430, 320]
    touching = (300, 404, 340, 410)  # within max_gap_below_px: a foot cut off by a crack
    out = player_mask(_mask(BODY, touching), CFG)
    assert out[407, 320]


def test_specks_dropped_and_small_seed_means_no_player():
    speck = (100, 100, 104, 104)
    out = player_mask(_mask(BODY, speck), CFG)
    assert not out[102, 102]
    assert not player_mask(_mask((10, 10, 20, 20)), CFG).any()


def test_summed_area_limits_merging():
    seed = Region(1, 300, 100, 340, 400, 12000)
    big_neighbour = Region(2, 345, 100, 400, 400, 11000)
    small_neighbour = Region(3, 345, 100, 350, 120, 100)
    kept = merge_regions([seed, big_neighbour, small_neighbour], RegionConfig(max_merged_area_frac=1.5))
    assert [r.label for r in kept] == [1, 3]
    kept = merge_regions([seed, big_neighbour], RegionConfig(max_merged_area_frac=2.0))
    assert [r.label for r in kept] == [1, 2]


def test_small_holes_filled_large_kept():
    m = _mask((100, 100, 300, 300))
    m[150:155, 150:155] = 0      # 25 px² crack: fill
    m[200:260, 200:260] = 0      # 3600 px²: real background (between arm and torso)
    out = fill_small_holes(m, 150)
    assert out[152, 152] == 255 and out[230, 230] == 0


def test_sizes_scale_with_the_image():
    m = _mask((130, 20, 190, 230), (250, 30, 270, 50), size=(320, 240))   # a piece 60 px right of the body
    # max_x_gap_px = 30 (at 640×480) is 15 px at scale 0.5 (the piece stays out) and 90 px at scale 3 (it merges)
    assert not player_mask(m, CFG, 0.5)[40, 260]
    assert player_mask(m, CFG, 3.0)[40, 260]


def test_regions_sorted_largest_first():
    _, found = regions(_mask(BODY, (10, 10, 30, 30), (500, 10, 560, 60)))
    assert [r.area for r in found] == sorted((r.area for r in found), reverse=True)


def test_stick_player_with_cleanup_keeps_thin_limbs():
    m = stick((320, 240)).astype(np.uint8) * 255
    out = player_mask(m, RegionConfig(grow_px=0), 0.5)
    inter = np.count_nonzero((out > 0) & (m > 0))
    assert inter / np.count_nonzero(m) > 0.85


def _holes_by_labelling(mask: np.ndarray, max_area: float) -> np.ndarray:
    """Reference: label the background (4-connected); fill components under max_area not touching the border."""
    import cv2

    n, labels, stats, _ = cv2.connectedComponentsWithStats(cv2.bitwise_not(mask), connectivity=4)
    h, w = mask.shape
    x, y, bw, bh = stats[:, 0], stats[:, 1], stats[:, 2], stats[:, 3]
    fill = (stats[:, 4] < max_area) & ~((x == 0) | (y == 0) | (x + bw == w) | (y + bh == h))
    fill[0] = False
    out = mask.copy()
    out[fill[labels]] = 255
    return out


def test_hole_filling_by_contours_equals_labelling_the_background():
    import cv2

    rng = np.random.default_rng(5)
    filled = 0
    for _ in range(60):
        blobs = cv2.resize(rng.random((12, 12)).astype(np.float32), (90, 80), interpolation=cv2.INTER_CUBIC)
        m = np.pad((blobs > 0.45).astype(np.uint8) * 255, 3)
        for area in (10.0, 40.0, 150.0):
            want = _holes_by_labelling(m, area)
            filled += int(np.count_nonzero(want != m))
            np.testing.assert_array_equal(fill_small_holes(m, area), want)
    assert filled > 0                                        # the random blobs did have small holes


def test_regions_label_as_opencvs_default_algorithm():
    """regions() uses Grana's algorithm for speed: labels and stats must be those of OpenCV's default."""
    import cv2

    rng = np.random.default_rng(7)
    for _ in range(20):
        m = (cv2.GaussianBlur(rng.random((240, 180)).astype(np.float32), (0, 0), 3) > 0.5).astype(np.uint8) * 255
        n, want, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
        labels, found = regions(m)
        assert np.array_equal(labels, want) and n > 5
        assert sorted((r.label, r.x0, r.y0, r.x1 - r.x0, r.y1 - r.y0, r.area) for r in found) == [
            (i, *map(int, s)) for i, s in enumerate(stats) if i > 0]
