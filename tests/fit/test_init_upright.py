"""Initialisation from an upright stance without a T-pose: arms raised for balance, one leg lifted."""

from __future__ import annotations

import numpy as np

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
