"""Voxel labelling by the fitted model: each voxel to the nearest body part it lies in.

Used for hulls fitted on a subsample (the fit's own per-step marking labels
the voxels it used); labels index :data:`bodypad.pipeline.fit.model.PART_NAMES`.
"""

from __future__ import annotations

import numpy as np

from bodypad.models.skeleton import BONES, JOINT_INDEX
from bodypad.pipeline.fit.limbs import segment_dist2
from bodypad.pipeline.fit.model import BodyModel

__all__ = ["label_voxels", "part_radii"]


def part_radii(model: BodyModel | None) -> np.ndarray:
    """(10,) radius of each part of PART_NAMES (BONES order), metres."""
    if model is None:
        return np.full(len(BONES), 0.08)
    d = model.dims
    r = {"head": d.head_radius_m, "torso": 0.5 * (model.half_width.value + model.half_depth.value)}
    out = []
    for name in BONES:
        if name in r:
            out.append(r[name])
        elif "upper_arm" in name:
            out.append(d.arm_radius_m)
        elif "lower_arm" in name:
            out.append(d.forearm_radius_m)
        elif "upper_leg" in name:
            out.append(d.thigh_radius_m)
        else:
            out.append(d.calf_radius_m)
    return np.asarray(out)


def label_voxels(pts: np.ndarray, joints: np.ndarray, model: BodyModel | None, *,
                 max_gap_m: float = 0.08) -> np.ndarray:
    """(M,) int8 part label per voxel: the bone whose cylinder surface is nearest, −1 if none within ``max_gap_m``.

    ``pts`` (M, 3) voxel centres, ``joints`` (15, 3) fitted points (metres, world).
    """
    m = len(pts)
    if m == 0 or not np.all(np.isfinite(joints)):
        return np.full(m, -1, np.int8)
    rad = part_radii(model)
    best = np.full(m, np.inf)
    lab = np.full(m, -1, np.int8)
    for k, (a, b) in enumerate(BONES.values()):
        d = np.sqrt(np.maximum(segment_dist2(pts, joints[JOINT_INDEX[a]], joints[JOINT_INDEX[b]]), 0.0)) - rad[k]
        better = d < best
        best[better] = d[better]
        lab[better] = k
    lab[best > max_gap_m] = -1
    return lab
