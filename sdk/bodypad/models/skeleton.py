"""The 15 skeleton points (CONVENTIONS §2) and a skeleton frame."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from bodypad.models.base import FrozenModel

__all__ = ["JOINT_NAMES", "JOINT_INDEX", "BONES", "BONE_GROUPS", "SkeletonFrame"]

JOINT_NAMES: tuple[str, ...] = (
    "head", "neck", "pelvis",
    "left_shoulder", "left_elbow", "left_hand",
    "right_shoulder", "right_elbow", "right_hand",
    "left_hip", "left_knee", "left_foot",
    "right_hip", "right_knee", "right_foot",
)
"""The 15 points, in this order wherever an array of shape (15, 3) is used."""

JOINT_INDEX: dict[str, int] = {n: i for i, n in enumerate(JOINT_NAMES)}

BONES: dict[str, tuple[str, str]] = {
    "head": ("head", "neck"),
    "torso": ("neck", "pelvis"),
    "left_upper_arm": ("left_shoulder", "left_elbow"),
    "right_upper_arm": ("right_shoulder", "right_elbow"),
    "left_lower_arm": ("left_elbow", "left_hand"),
    "right_lower_arm": ("right_elbow", "right_hand"),
    "left_upper_leg": ("left_hip", "left_knee"),
    "right_upper_leg": ("right_hip", "right_knee"),
    "left_lower_leg": ("left_knee", "left_foot"),
    "right_lower_leg": ("right_knee", "right_foot"),
}
"""Bones used for evaluation, each as (joint, joint)."""

BONE_GROUPS: dict[str, tuple[str, ...]] = {
    "head": ("head",),
    "torso": ("torso",),
    "upper_arms": ("left_upper_arm", "right_upper_arm"),
    "lower_arms": ("left_lower_arm", "right_lower_arm"),
    "upper_legs": ("left_upper_leg", "right_upper_leg"),
    "lower_legs": ("left_lower_leg", "right_lower_leg"),
}
"""The fit table's rows (CONVENTIONS §6)."""


class SkeletonFrame(FrozenModel):
    """One frame of fitted skeleton.

    ``joints`` maps point name → [x, y, z] metres, world frame; empty when not tracked.
    ``confidence`` maps point name → [0, 1].
    """

    frame: int = Field(ge=0, description="0-based frame index.")
    t: float = Field(description="Time, seconds.")
    tracked: bool = Field(description="Whether the player is tracked in this frame.")
    joints: dict[str, tuple[float, float, float]] = Field(
        default_factory=dict, description="Point name → [x, y, z], metres, world."
    )
    confidence: dict[str, float] = Field(default_factory=dict, description="Point name → [0, 1].")

    def array(self) -> np.ndarray:
        """(15, 3) float64 joints in JOINT_NAMES order, metres, world; NaN where missing."""
        out = np.full((15, 3), np.nan)
        for n, p in self.joints.items():
            out[JOINT_INDEX[n]] = p
        return out

    @classmethod
    def from_array(
        cls,
        frame: int,
        t: float,
        joints: np.ndarray | None,
        confidence: np.ndarray | None = None,
        *,
        tracked: bool = True,
    ) -> "SkeletonFrame":
        """Build from a (15, 3) array (metres, world) and optional (15,) confidences."""
        if joints is None or not tracked:
            return cls(frame=frame, t=t, tracked=False)
        j = {n: (float(joints[i, 0]), float(joints[i, 1]), float(joints[i, 2])) for i, n in enumerate(JOINT_NAMES)}
        c = {} if confidence is None else {n: float(confidence[i]) for i, n in enumerate(JOINT_NAMES)}
        return cls(frame=frame, t=t, tracked=True, joints=j, confidence=c)
