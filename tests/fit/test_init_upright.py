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
