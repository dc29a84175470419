"""Hull-level player selection (bodypad.pipeline.select) on hand-made hulls: no rendering, fast.

The scenario runs (test_two_people, test_scenarios) show the same rules on
the full pipeline; these pin each rule down on its own.
"""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.select import MERGE_GROWTH, REACQUIRE_GROWTH, PlayerSelector
from bodypad.pipeline.types import FitResult, Hull

GRID = VoxelGridSpec(lo=(-1.1, -1.1, 0.0), hi=(1.1, 1.1, 2.3), voxel_m=0.05)  # 44 × 44 × 46


def body(x: float, y: float, *, half: float = 0.15, top: float = 1.7) -> np.ndarray:
    """Voxel indices of a box 'person' centred at (x, y) metres (clipped to the grid)."""
    sx, sy, sz = GRID.shape
    lo = np.floor((np.array([x - half, y - half]) - GRID.lo[:2]) / GRID.voxel_m).astype(int)
    hi = np.ceil((np.array([x + half, y + half]) - GRID.lo[:2]) / GRID.voxel_m).astype(int)
    lo, hi = np.clip(lo, 0, [sx, sy]), np.clip(hi, 0, [sx, sy])
    ii, jj, kk = np.meshgrid(np.arange(lo[0], hi[0]), np.arange(lo[1], hi[1]), np.arange(int(top / GRID.voxel_m)),
                             indexing="ij")
    return np.stack([ii.ravel(), jj.ravel(), kk.ravel()], axis=1)


def hull(*parts: np.ndarray, n_views: int = 4) -> Hull:
    idx = np.unique(np.concatenate(parts), axis=0).astype(np.int32)
    return Hull(indices=idx, centres=GRID.index_to_centre(idx), views=np.full(len(idx), n_views, np.uint8),
                n_views=n_views, voxel_m=GRID.voxel_m)


class FakeTracker:
    """Tracks whatever it is given: the pelvis is the mean of the voxels (records what it saw)."""

    def __init__(self) -> None:
        self.seen: list[int] = []
        self.resets = 0

    def update(self, h: Hull, t: float) -> FitResult:
        self.seen.append(len(h))
        if len(h) < 50:
            return FitResult(False, np.full((15, 3), np.nan), np.zeros(15), np.full(len(h), -1, np.int8), "empty")
        j = np.repeat(h.centres.mean(axis=0)[None], 15, axis=0)
        return FitResult(True, j, np.ones(15), np.zeros(len(h), np.int8), "tracked")

    def reset(self) -> None:
        self.resets += 1


def selector() -> PlayerSelector:
    return PlayerSelector(GRID, min_voxels=50)


def test_one_person_goes_to_the_fitter_untouched():
    h = hull(body(0.1, -0.2))
    tr = FakeTracker()
    fit = selector().track(tr, h, 0.0)
    assert fit.state == "tracked" and tr.seen == [len(h)] and len(fit.labels) == len(h)


def test_with_nobody_tracked_the_person_nearest_the_centre_is_the_player():
    h = hull(body(0.1, 0.0), body(-0.8, 0.6))
    fit = selector().track(FakeTracker(), h, 0.0)
    assert fit.state == "tracked"
    assert np.linalg.norm(fit.joints[0, :2] - [0.1, 0.0]) < 0.05
    assert len(fit.labels) == len(h) and (fit.labels == -1).sum() == len(body(-0.8, 0.6))


def test_two_people_equally_near_the_centre_are_ambiguous():
    h = hull(body(0.5, 0.0), body(-0.5, 0.05))
    tr = FakeTracker()
    fit = selector().track(tr, h, 0.0)
    assert fit.state == "ambiguous" and not fit.tracked and np.isnan(fit.joints).all()
    assert tr.seen == [0]  # nothing handed to the fitter


def test_the_tracked_player_is_kept_even_when_the_other_person_is_nearer_the_centre():
    sel, tr = selector(), FakeTracker()
    sel.track(tr, hull(body(0.6, 0.3)), 0.0)  # the player, alone, off-centre
    fit = sel.track(tr, hull(body(0.62, 0.3), body(0.0, -0.2)), 0.04)  # someone walks into the middle
    assert fit.state == "tracked"
    assert np.linalg.norm(fit.joints[0, :2] - [0.62, 0.3]) < 0.05


def test_a_body_cut_by_the_volume_edge_is_not_acquired_until_it_is_inside():
    sel, tr = selector(), FakeTracker()
    entering = sel.track(tr, hull(body(1.05, 0.0)), 0.0)  # half outside the side wall
    assert entering.state == "lost" and not entering.tracked
    inside = sel.track(tr, hull(body(0.7, 0.0)), 0.04)
    assert inside.state == "tracked"
    # once tracked, reaching the wall does not drop the player
    assert sel.track(tr, hull(body(1.05, 0.0)), 0.08).state == "tracked"


def test_a_player_hull_that_suddenly_grows_is_two_people_merged():
    sel, tr = selector(), FakeTracker()
    for k in range(5):
        sel.track(tr, hull(body(0.0, 0.0)), k * 0.04)
    merged = hull(body(0.0, 0.0), body(0.0, 0.3, half=0.2))  # touching: one component
    assert len(merged) > MERGE_GROWTH * len(hull(body(0.0, 0.0)))
    fit = sel.track(tr, merged, 0.2)
    assert fit.state == "ambiguous" and tr.resets == 1
    # apart again: the one nearest the centre is re-acquired
    assert sel.track(tr, hull(body(0.0, 0.0), body(0.0, 0.9)), 0.24).state == "tracked"


def test_after_a_merge_the_player_is_reacquired_only_once_the_ghost_between_them_is_gone():
    # scenario intruder: the two hulls come apart while a ghost volume still hangs on the player's; a body
    # model initialised on that gets a limb from the ghost for the rest of the track
    sel, tr = selector(), FakeTracker()
    for k in range(5):
        sel.track(tr, hull(body(0.0, 0.0)), k * 0.04)
    alone = len(hull(body(0.0, 0.0)))
    assert sel.track(tr, hull(body(0.0, 0.0), body(0.0, 0.3, half=0.2)), 0.2).state == "ambiguous"
    ghost = body(0.2, 0.0, half=0.06)                          # still attached to the player's component
    apart = hull(body(0.0, 0.0), ghost, body(0.0, 0.9))
    player = len(hull(body(0.0, 0.0), ghost))
    assert REACQUIRE_GROWTH * alone < player < MERGE_GROWTH * alone
    seen = len(tr.seen)
    assert sel.track(tr, apart, 0.24).state == "ambiguous" and tr.seen[seen:] == [0]
    assert sel.track(tr, hull(body(0.0, 0.0), body(0.0, 0.9)), 0.28).state == "tracked"
    # while tracked the wider band holds: the same ghost does not drop the player
    assert sel.track(tr, apart, 0.32).state == "tracked"


def test_a_fatter_hull_with_fewer_views_is_not_taken_for_a_merge():
    sel, tr = selector(), FakeTracker()
    for k in range(5):
        sel.track(tr, hull(body(0.0, 0.0), n_views=4), k * 0.04)
    fat = hull(body(0.0, 0.0, half=0.25), n_views=3)  # 2.8× the voxels, 3 views
    assert sel.track(tr, fat, 0.2).state == "tracked"


@pytest.mark.parametrize("n", [0, 10])
def test_an_empty_or_tiny_hull_goes_straight_to_the_fitter(n):
    idx = body(0.0, 0.0)[:n]
    h = Hull(indices=idx.astype(np.int32), centres=GRID.index_to_centre(idx), views=np.zeros(n, np.uint8),
             n_views=4, voxel_m=GRID.voxel_m)
    tr = FakeTracker()
    assert selector().track(tr, h, 0.0).state == "empty" and tr.seen == [n]
