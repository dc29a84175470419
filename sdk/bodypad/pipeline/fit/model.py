"""The fitter's body model: a stick figure with cylinders and a head sphere (METHOD §4).

Dimensions start from the stature by the paper's proportions
(:meth:`bodypad.models.BodyDimensions.from_stature`) and are then refined
from the voxels: the torso's width and depth are measured (METHOD §5.3),
the torso length, the shoulder and hip placement and the limb lengths are
learnt over the first tracked frames and then held constant.

Part labels (``FitResult.labels``): -1 unlabelled, else the index in
:data:`PART_NAMES` — the evaluation bones of CONVENTIONS §2.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bodypad.models.body import BodyDimensions
from bodypad.models.skeleton import BONES, JOINT_INDEX

__all__ = ["BodyModel", "PART_NAMES", "PART_INDEX", "LIMBS", "J", "RunningEstimate", "PROPORTIONS", "JOINT_GIRTH"]

PART_NAMES: tuple[str, ...] = tuple(BONES)
"""Voxel label names; label ``k`` is ``PART_NAMES[k]`` (head, torso, left_upper_arm, …)."""
PART_INDEX: dict[str, int] = {n: i for i, n in enumerate(PART_NAMES)}
J = JOINT_INDEX

LIMBS: dict[str, tuple[str, str, str]] = {
    "left_arm": ("left_shoulder", "left_elbow", "left_hand"),
    "right_arm": ("right_shoulder", "right_elbow", "right_hand"),
    "left_leg": ("left_hip", "left_knee", "left_foot"),
    "right_leg": ("right_hip", "right_knee", "right_foot"),
}
"""Each limb as (root, middle, end) joint names."""


@dataclass
class RunningEstimate:
    """A quantity learnt from per-frame measurements and then held (median of the first ``n`` samples)."""

    value: float
    n: int = 30
    samples: list[float] = field(default_factory=list)

    @property
    def learnt(self) -> bool:
        return len(self.samples) >= self.n

    def add(self, x: float | None) -> None:
        if x is None or not np.isfinite(x) or self.learnt:
            return
        self.samples.append(float(x))
        if len(self.samples) >= max(3, self.n // 5):
            self.value = float(np.median(self.samples))


PROPORTIONS: dict[str, dict[str, float]] = {
    # The paper's fractions of the stature (METHOD §4); what it leaves out is filled from the table below.
    "paper": {"head_offset": 1 / 16, "torso": 3 / 8, "upper_arm": 1 / 6, "forearm": 1 / 6,
              "thigh": 1 / 4, "calf": 1 / 4},
    # Anthropometric table (Drillis & Contini, Winter fig. 4.1): segment lengths and joint placement.
    "anthropometric": {"head_offset": 0.10, "torso": 0.315, "upper_arm": 0.186, "forearm": 0.146,
                       "thigh": 0.235, "calf": 0.246},
}
"""Named sets of length fractions of the stature: the paper's and the anthropometric table's."""

_COMMON = {"shoulder_half": 0.105, "shoulder_drop": 0.035, "hip_half": 0.052, "hand": 0.108,
           "ankle": 0.039, "half_width": 0.11, "half_depth": 0.07}


JOINT_GIRTH = {"elbow": 0.023, "hand": 0.017, "knee": 0.032, "foot": 0.020}
"""Radius of the limb at its middle and end joints (elbow, wrist; knee, ankle), fractions of the stature.

Anthropometric: a 1.75 m man's elbow, wrist, knee and ankle circumferences of about 25, 19, 35 and 22 cm.
They are also, within 0.001 of the stature, the synthetic subjects' own unclothed girths at these joints
(``bodypad.synthetic.actor``): clothes and the subjects' ``girth`` factor are what the fitter does not know.
Used by the limbs' outer-edge placement (:func:`bodypad.pipeline.fit.limbs.outer_edge_shift`)."""


@dataclass
class BodyModel:
    """Current dimensions of the tracked player, metres.

    ``dims`` holds the stature-derived radii; the :class:`RunningEstimate`
    fields start from the chosen proportions and are refined from the data,
    then held constant once learnt.
    """

    dims: BodyDimensions
    head_offset: RunningEstimate
    half_width: RunningEstimate
    half_depth: RunningEstimate
    torso_length: RunningEstimate
    shoulder_lateral: RunningEstimate
    shoulder_drop: RunningEstimate
    hip_lateral: RunningEstimate
    upper_arm: RunningEstimate
    forearm: RunningEstimate
    thigh: RunningEstimate
    calf: RunningEstimate
    hand_length: float
    ankle_height: float
    girth: dict[str, RunningEstimate] = field(default_factory=dict)
    """Radius of the limb at each joint kind of :data:`JOINT_GIRTH` (elbow, hand, knee, foot), metres: starts at
    its fraction of the stature, then measured from the voxels where the joint is clear of the body (the tracker)."""

    @classmethod
    def from_stature(cls, stature_m: float, *, learn_frames: int = 30,
                     proportions: str = "anthropometric") -> "BodyModel":
        """A body of stature ``stature_m`` with the named :data:`PROPORTIONS`."""
        d = BodyDimensions.from_stature(stature_m)
        L = d.stature_m
        f = {**_COMMON, **PROPORTIONS["anthropometric"], **PROPORTIONS[proportions]}
        n = learn_frames

        def est(key: str) -> RunningEstimate:
            return RunningEstimate(f[key] * L, n)

        return cls(
            dims=d, head_offset=est("head_offset"), half_width=est("half_width"), half_depth=est("half_depth"),
            torso_length=est("torso"), shoulder_lateral=est("shoulder_half"), shoulder_drop=est("shoulder_drop"),
            hip_lateral=est("hip_half"), upper_arm=est("upper_arm"), forearm=est("forearm"),
            thigh=est("thigh"), calf=est("calf"), hand_length=f["hand"] * L, ankle_height=f["ankle"] * L,
            girth={k: RunningEstimate(v * L, n) for k, v in JOINT_GIRTH.items()},
        )

    @property
    def stature(self) -> float:
        return self.dims.stature_m

    @property
    def head_r(self) -> float:
        return self.dims.head_radius_m

    @property
    def torso_r(self) -> float:
        """R_torso: the average of the measured half-width and half-depth (METHOD §5.3)."""
        return 0.5 * (self.half_width.value + self.half_depth.value)

    def limb(self, name: str) -> tuple[float, float, float, float]:
        """(L1, L2, R1, R2) of a limb: segment lengths and radii, metres."""
        d = self.dims
        if name.endswith("arm"):
            return self.upper_arm.value, self.forearm.value, d.arm_radius_m, d.forearm_radius_m
        return self.thigh.value, self.calf.value, d.thigh_radius_m, d.calf_radius_m

    def dimensions(self) -> BodyDimensions:
        """The current estimates as a :class:`BodyDimensions` (for display and logs)."""
        d = self.dims
        return BodyDimensions(
            stature_m=d.stature_m, head_radius_m=d.head_radius_m, torso_length_m=self.torso_length.value,
            torso_radius_m=self.torso_r, upper_arm_length_m=self.upper_arm.value,
            forearm_length_m=self.forearm.value, arm_radius_m=d.arm_radius_m,
            forearm_radius_m=d.forearm_radius_m, thigh_length_m=self.thigh.value,
            calf_length_m=self.calf.value, thigh_radius_m=d.thigh_radius_m, calf_radius_m=d.calf_radius_m,
        )
