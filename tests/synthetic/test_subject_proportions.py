"""The synthetic subjects are not the fitter's prior: their limbs depart from the table the body model starts from.

A world built from the very fractions of the stature the fitter assumes flatters it (docs/fitting.md, fifth
session: a 3-4 % mismatch cost the man's session ~4 mm and a quarter of the legs' good frames).
"""

import numpy as np
import pytest

from bodypad.models.skeleton import JOINT_INDEX as J
from bodypad.pipeline.fit.model import PROPORTIONS
from bodypad.synthetic import World
from bodypad.synthetic.subjects import SUBJECTS

TABLE = PROPORTIONS["anthropometric"]


@pytest.mark.parametrize("name", sorted(SUBJECTS))
def test_each_subjects_limbs_depart_from_the_fitters_table(name):
    s = SUBJECTS[name]
    off = {"upper_arm": s.upper_arm_m / (TABLE["upper_arm"] * s.H), "forearm": s.forearm_m / (TABLE["forearm"] * s.H),
           "thigh": s.thigh_m / (TABLE["thigh"] * s.H), "calf": s.shank_m / (TABLE["calf"] * s.H)}
    assert max(abs(v - 1) for v in off.values()) >= 0.02, off      # a real person is not the table
    assert all(abs(v - 1) <= 0.06 for v in off.values()), off        # nor a caricature
    assert s.thigh_m + s.shank_m == pytest.approx((TABLE["thigh"] + TABLE["calf"]) * s.H)  # the hip height stays


def test_the_subjects_differ_from_each_other():
    ratios = {n: (s.upper_arm_f, s.forearm_f, s.knee_f) for n, s in SUBJECTS.items()}
    assert len(set(ratios.values())) == len(ratios), ratios


@pytest.mark.parametrize("name", ["woman", "man"])
def test_the_true_skeleton_has_the_subjects_bone_lengths(name):
    w = World(name, motion="session", cameras=4, size=(160, 120), seconds=6.0)
    s = w.subject
    j = np.asarray(w.truth_joints())
    j = j[np.all(np.isfinite(j), axis=(1, 2))]  # the frames the player is in
    assert len(j) > 25

    def bone(a, b):
        return np.linalg.norm(j[:, J[b]] - j[:, J[a]], axis=1)

    for side in ("left", "right"):
        np.testing.assert_allclose(bone(f"{side}_shoulder", f"{side}_elbow"), s.upper_arm_m, atol=1e-6)
        np.testing.assert_allclose(bone(f"{side}_elbow", f"{side}_hand"), s.forearm_m, atol=1e-6)
        np.testing.assert_allclose(bone(f"{side}_hip", f"{side}_knee"), s.thigh_m, atol=1e-6)
        np.testing.assert_allclose(bone(f"{side}_knee", f"{side}_foot"), s.shank_m, atol=1e-6)
