"""The fitter alone on the synthetic world: true silhouettes → Carver → Tracker (no segmentation).

A short sequence (T-pose, arms down, Y-pose, bow) at 320×240, 12.5 fps, 20 mm
voxels, with bounds the fitter of 2026-12-13 meets with a margin (MPJPE
28.6 mm, hands' 90th percentile 61 mm): a broken stage (lost track, swapped
sides, a forearm folded back onto the shoulder) breaks them.
docs/fitting.md has the long-sequence numbers.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from bodypad.models.config import PadConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.models.skeleton import JOINT_INDEX as J
from bodypad.pipeline.carve import Carver
from bodypad.pipeline.fit import Tracker


@lru_cache(maxsize=None)
def _hulls(subject: str) -> tuple:
    from bodypad.synthetic import World
    from bodypad.synthetic.motion import Phase

    phases = [Phase("tpose", 1.6), Phase("arms_down", 0.8), Phase("ypose", 1.2), Phase("arms_down", 0.8),
              Phase("bow", 1.2)]
    world = World(subject=subject, motion=phases, scenario=("empty_start:0.2",), size=(320, 240), fps=12.5)
    lo, hi = world.play_volume
    grid = VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=0.02)
    carver = Carver(world.cameras, grid, PadConfig().carve)
    frames = []
    for i in range(world.n_frames):
        tr = world.truth(i)
        if tr.player_present and tr.in_volume:
            frames.append((tr.t, carver.carve(tr.player_masks), tr.joints))
    return grid, tuple(frames)


def _track(subject: str, **fit):
    grid, frames = _hulls(subject)
    tracker = Tracker(PadConfig.model_validate({"fit": fit}).fit, grid)
    return tracker, [(tracker.update(h, t), j) for t, h, j in frames]


def test_man_true_masks_mpjpe_and_no_folded_forearms() -> None:
    _, res = _track("man")
    assert all(r.tracked for r, _ in res)
    err = np.array([np.linalg.norm(r.joints - j, axis=1) for r, j in res])
    assert err.mean() < 0.04, err.mean(0)
    # hands: the forearm must not fold back (a hand at the shoulder is ~0.3 m off an outstretched hand)
    hands = err[:, [J["left_hand"], J["right_hand"]]]
    assert np.percentile(hands, 90) < 0.09, np.percentile(hands, 90, axis=0)
