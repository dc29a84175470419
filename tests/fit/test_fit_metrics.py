"""Fit metrics of ``bodypad eval`` (CONVENTIONS §6) on hand-made records."""

from __future__ import annotations

from types import SimpleNamespace as NS

import numpy as np

from bodypad.harness import fit_metrics as fm
from bodypad.models.skeleton import BONES, JOINT_INDEX as J

from .body import radii, skeleton

TRUTH = skeleton()
R = radii()


def test_exact_fit_is_good_everywhere_and_untracked_is_poor() -> None:
    assert np.all(fm.bone_grades(TRUTH, TRUTH, R) == fm.GOOD)
    assert np.all(fm.bone_grades(None, TRUTH, R) == fm.POOR)


def test_grade_uses_the_true_radius_floored_at_4cm() -> None:
    names = list(BONES)
    p = TRUTH.copy()
    p[J["left_hand"], 0] += 0.05  # hand radius is < 4 cm: r = 4 cm, so 5 cm is fair
    g = fm.bone_grades(p, TRUTH, R)
    assert g[names.index("left_lower_arm")] == fm.FAIR
    assert g[names.index("left_upper_arm")] == fm.GOOD
    p[J["left_hand"], 0] += 0.04  # 9 cm > 2r: poor
    assert fm.bone_grades(p, TRUTH, R)[names.index("left_lower_arm")] == fm.POOR
    q = TRUTH.copy()
    q[J["head"], 2] += 0.08  # the head's radius (~10 cm) makes 8 cm good
    assert fm.bone_grades(q, TRUTH, R)[names.index("head")] == fm.GOOD


def _record(n: int, tracked: list[bool], counted: list[bool], offset: float = 0.0, dark: list[bool] | None = None):
    truths = [NS(joints=TRUTH, radii=R, t=i / 25, in_volume=c, player_present=c,
                 camera_dark=(bool(dark and dark[i]),) * 4) for i, c in enumerate(counted)]
    joints = [TRUTH + offset if tr else None for tr in tracked]
    return NS(truths=truths, joints=joints, tracked=tracked), counted


def test_summary_counts_untracked_frames_as_poor_and_leaves_them_out_of_mpjpe() -> None:
    rec, counted = _record(10, [True] * 8 + [False] * 2, [True] * 10, offset=0.01)
    s = fm.summarise([rec], [counted])
    assert abs(s["tracked_fraction"] - 0.8) < 1e-12
    assert abs(s["mpjpe_m"] - np.sqrt(3) * 0.01) < 1e-9
    assert abs(s["fit_table"]["torso"]["poor"] - 0.2) < 1e-12
    assert set(s["fit_table"]) == {"head", "torso", "upper_arms", "lower_arms", "upper_legs", "lower_legs"}
    assert set(s["per_joint_m"]) == set(J)


def test_frames_not_counted_are_ignored() -> None:
    rec, counted = _record(6, [False, False, True, True, True, True], [False, False, True, True, True, True])
    s = fm.summarise([rec], [counted])
    assert s["tracked_fraction"] == 1.0


def test_reacquisition_time_after_leaving_and_after_dark_frames() -> None:
    counted = [True] * 5 + [False] * 5 + [True] * 10
    tracked = [True] * 5 + [False] * 8 + [True] * 7  # back 3 frames after re-entry
    rec, _ = _record(20, tracked, counted)
    assert fm.reacquisition(rec.truths, rec.joints, rec.tracked, counted) == [3 / 25]
    dark = [False] * 5 + [True] * 3 + [False] * 12
    rec, counted = _record(20, [True] * 5 + [False] * 3 + [True] * 12, [True] * 20, dark=dark)
    assert fm.reacquisition(rec.truths, rec.joints, rec.tracked, counted) == [0.0]
    rec, counted = _record(20, [True] * 5 + [False] * 15, [True] * 5 + [False] * 2 + [True] * 13)
    assert fm.reacquisition(rec.truths, rec.joints, rec.tracked, counted) == [float("inf")]
