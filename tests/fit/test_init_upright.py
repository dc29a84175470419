"""Initialisation from an upright stance without a T-pose: arms raised for balance, one leg lifted."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.models.config.fit import FitConfig
from bodypad.models.skeleton import JOINT_INDEX as J
from bodypad.pipeline.fit.init import initial_guess

from .body import occupancy, skeleton

UP = (0, 0, 1)


def test_arms_raised_above_the_head_are_not_taken_for_the_head():
    j = skeleton(left_arm=((-0.5, 0, 1), (-0.3, 0, 1)), right_arm=((0.5, 0, 1), (0.3, 0, 1)))   # a Y, hands high
    hull = occupancy(j)
    assert hull.centres[:, 2].max() > j[J["head"], 2] + 0.3    # the box's top is the hand
    g = initial_guess(hull.centres, FitConfig())
    assert g is not None
    assert np.linalg.norm(g.head - j[J["head"]]) < 0.08, (g.head, j[J["head"]])
    assert abs(g.stature - 1.75) < 0.1


def test_arms_out_at_head_height_and_one_leg_lifted_still_initialise():
    j = skeleton(left_arm=((-1, 0, 0.6), (-1, 0, 0.6)), right_arm=((1, 0, 0.6), (1, 0, 0.6)),
                 right_leg=((0, 1, -0.3), (0, 0.2, -1)))      # balancing: knee forward, arms up and out
    g = initial_guess(occupancy(j).centres, FitConfig())
    assert g is not None
    assert np.linalg.norm(g.head - j[J["head"]]) < 0.08
    assert np.linalg.norm(g.neck - j[J["neck"]]) < 0.12


def test_a_t_pose_still_initialises_where_the_paper_does():
    j = skeleton(left_arm=((-1, 0, 0), (-1, 0, 0)), right_arm=((1, 0, 0), (1, 0, 0)))
    g = initial_guess(occupancy(j).centres, FitConfig())
    assert g is not None and np.linalg.norm(g.head - j[J["head"]]) < 0.06


def test_a_hull_too_short_for_a_person_gives_none():
    pts = occupancy(skeleton()).centres
    assert initial_guess(pts[pts[:, 2] < 0.8], FitConfig()) is None


def test_arms_held_out_a_little_forward_tell_front_from_back():
    """The fallback facing cue: arms out sideways are carried in front of the body's plane."""
    from bodypad.pipeline.fit.init import facing_from_arms

    fwd_arms = skeleton(left_arm=((-1, 0.3, 0), (-1, 0.3, 0)), right_arm=((1, 0.3, 0), (1, 0.3, 0)))  # faces +y
    pts = occupancy(fwd_arms).centres
    pelvis = fwd_arms[J["pelvis"]]
    left = np.array([-1.0, 0.0, 0.0])          # the player's left: forward = left × up = +y
    assert facing_from_arms(pts, left, pelvis) == 1.0
    assert facing_from_arms(pts, -left, pelvis) == -1.0
    straight = occupancy(skeleton(left_arm=((-1, 0, 0), (-1, 0, 0)), right_arm=((1, 0, 0), (1, 0, 0)))).centres
    assert facing_from_arms(straight, left, pelvis) == 0.0          # a straight T says nothing
    hanging = occupancy(skeleton()).centres
    assert facing_from_arms(hanging, left, pelvis) == 0.0           # no arm held out: nothing to go by


def _feet_trimmed(hull):
    """The hull without the toes: floor voxels only under the shins (the feet then say nothing about facing)."""
    from bodypad.pipeline.types import Hull

    p = hull.centres
    shin = p[(p[:, 2] > 0.1) & (p[:, 2] < 0.3)]
    keep = np.ones(len(p), bool)
    low = np.flatnonzero(p[:, 2] < 0.08)
    for side in (shin[:, 0] < 0, shin[:, 0] >= 0):
        c = shin[side].mean(axis=0)
        far = np.hypot(p[low, 0] - c[0], p[low, 1] - c[1]) > 0.05
        same = (p[low, 0] < 0) == (c[0] < 0)
        keep[low[far & same]] = False
    return Hull(indices=hull.indices[keep], centres=p[keep], views=hull.views[keep], n_views=hull.n_views,
                voxel_m=hull.voxel_m)


@pytest.mark.parametrize("from_arms", [True, False])
def test_the_tracker_starts_facing_the_way_the_arms_point_when_the_feet_say_nothing(from_arms):
    from bodypad.pipeline.fit import Tracker
    from bodypad.pipeline.fit.init import facing_from_feet

    from .body import GRID

    right = 0
    for yaw in (0.0, 90.0, 180.0, 270.0):
        j = skeleton(yaw_deg=yaw, left_arm=((-1, 0.3, 0), (-1, 0.3, 0)), right_arm=((1, 0.3, 0), (1, 0.3, 0)))
        hull = _feet_trimmed(occupancy(j))
        left = j[J["left_shoulder"]] - j[J["right_shoulder"]]
        assert facing_from_feet(hull.centres, 0.0, left / np.linalg.norm(left), j[J["pelvis"]]) == 0.0
        res = Tracker(FitConfig(facing_from_arms=from_arms), GRID).update(hull, 0.0)
        assert res.tracked
        right += all(np.linalg.norm(res.joints[J[f"{s}_shoulder"]] - j[J[f"{s}_shoulder"]]) < 0.1 for s in ("left", "right"))
    if from_arms:
        assert right == 4
    else:
        assert right < 4  # without the arms' cue the left-right line's sign is a guess: some starts are backwards


def test_the_top_of_the_head_is_found_within_the_top_voxel_whatever_the_grids_phase():
    """``head_apex``: the highest voxel centre is up to a voxel below the top of a head by the grid's phase
    alone (1-2 cm of stature at 20 mm voxels, and every limb length is a fraction of the stature); the top
    layers' voxel counts place the top within the voxel."""
    from bodypad.pipeline.fit.init import head_apex

    v, R = 0.02, 0.1
    worst_grid = worst_apex = 0.0
    for phase in np.linspace(0.0, 0.95, 12):
        ax = np.arange(-0.2, 0.2, v) + 0.5 * v
        zs = np.arange(1.4, 1.8, v) + phase * v
        X, Y, Z = np.meshgrid(ax, ax, zs, indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1)
        top = 1.75
        pts = pts[np.sum((pts - [0.0, 0.0, top - R]) ** 2, axis=1) <= R * R]  # a head of radius 10 cm, top 1.75
        z = pts[:, 2]
        top_z = float(z.max())
        apex = head_apex(pts, z, top_z, np.ones(len(pts), bool), v)
        worst_grid = max(worst_grid, top - top_z)
        worst_apex = max(worst_apex, abs(apex - top))
    assert worst_grid > 0.015  # the grid's phase alone puts the highest centre this far below the top
    assert worst_apex < 0.006, worst_apex  # (here: 5.5 mm at worst, the highest centre 19.6 mm)


def test_the_stature_to_the_voxel_is_the_floor_to_the_scalp():
    """With ``stature_to_the_voxel`` the stature runs from half a voxel below the lowest centres to the top of
    the head, less the hair; without it, between centres (a voxel short, as the paper's bounding box)."""
    from .body import GRID

    j = skeleton(left_arm=((-1, 0, 0), (-1, 0, 0)), right_arm=((1, 0, 0), (1, 0, 0)))
    pts = occupancy(j).centres
    z = pts[:, 2]
    plain = initial_guess(pts, FitConfig())
    to_voxel = initial_guess(pts, FitConfig(stature_to_the_voxel=True, hair_m=0.0), voxel_m=GRID.voxel_m)
    assert plain is not None and to_voxel is not None
    assert plain.stature == pytest.approx(float(z.max() - z.min()))
    extent = float(z.max() - z.min()) + GRID.voxel_m  # the occupied cells' own extent
    assert extent - 0.5 * GRID.voxel_m - 1e-9 <= to_voxel.stature <= extent + 0.5 * GRID.voxel_m + 1e-9
    hair = initial_guess(pts, FitConfig(stature_to_the_voxel=True, hair_m=0.012), voxel_m=GRID.voxel_m)
    assert hair.stature == pytest.approx(to_voxel.stature - 0.012)
