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
    return grid, tuple(frames), tuple(c.centre for c in world.cameras)


def _track(subject: str, **fit):
    grid, frames, cams = _hulls(subject)
    tracker = Tracker(PadConfig.model_validate({"fit": fit}).fit, grid, cameras=cams)
    return tracker, [(tracker.update(h, t), j) for t, h, j in frames]


def test_man_true_masks_mpjpe_and_no_folded_forearms() -> None:
    _, res = _track("man")
    assert all(r.tracked for r, _ in res)
    err = np.array([np.linalg.norm(r.joints - j, axis=1) for r, j in res])
    assert err.mean() < 0.04, err.mean(0)
    # hands: the forearm must not fold back (a hand at the shoulder is ~0.3 m off an outstretched hand)
    hands = err[:, [J["left_hand"], J["right_hand"]]]
    assert np.percentile(hands, 90) < 0.09, np.percentile(hands, 90, axis=0)


def _yaw_error_deg(res) -> np.ndarray:
    """Per frame, the angle (about z) between the fitted and the true shoulder lines, degrees."""
    out = []
    for r, j in res:
        a, b = r.joints[J["left_shoulder"]] - r.joints[J["right_shoulder"]], j[J["left_shoulder"]] - j[J["right_shoulder"]]
        out.append(np.degrees(np.arctan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1])))
    return np.array(out)


def test_the_cameras_tangents_take_the_four_view_hulls_turn_out_of_the_torsos_lateral() -> None:
    """A 4-view hull's torso section is the polygon the cameras' grazing rays cut out, and its least-squares
    line turns towards the polygon's corners: the fitted shoulder line is turned several degrees, the same
    way every frame. From the rays themselves (the cameras given to the tracker) the turn is gone."""
    _, line = _track("man", lateral_from="line")
    _, tang = _track("man", lateral_from="tangents")
    up = [k for k, (r, j) in enumerate(line) if abs(j[J["neck"], 2] - j[J["pelvis"], 2]) > 0.9 * np.linalg.norm(j[J["neck"]] - j[J["pelvis"]])]
    e_line, e_tang = np.median(_yaw_error_deg(line)[up]), np.median(_yaw_error_deg(tang)[up])
    assert abs(e_line) > 4.0, e_line
    assert abs(e_tang) < 2.0, e_tang
