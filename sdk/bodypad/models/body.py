"""Body dimensions of the fitter's model (METHOD §4)."""

from __future__ import annotations

from pydantic import Field

from bodypad.models.base import StrictModel

__all__ = ["BodyDimensions"]


class BodyDimensions(StrictModel):
    """Lengths and radii of the stick-figure-with-cylinders body model, metres.

    :meth:`from_stature` gives the paper's proportions; the fitter then
    refines the radii from the voxels.
    """

    stature_m: float = Field(gt=0.5, lt=2.5, description="Standing height, metres.")
    head_radius_m: float = Field(gt=0, description="Head sphere radius R_head ≈ L/16, metres.")
    torso_length_m: float = Field(gt=0, description="Neck–pelvis length L_torso ≈ 3L/8, metres.")
    torso_radius_m: float = Field(gt=0, description="Torso cylinder radius, metres (measured).")
    upper_arm_length_m: float = Field(gt=0, description="Shoulder–elbow L_arm ≈ L/6, metres.")
    forearm_length_m: float = Field(gt=0, description="Elbow–hand L_farm ≈ L/6, metres.")
    arm_radius_m: float = Field(gt=0, description="Upper-arm cylinder radius, metres.")
    forearm_radius_m: float = Field(gt=0, description="Forearm cylinder radius, metres.")
    thigh_length_m: float = Field(gt=0, description="Hip–knee L_thigh ≈ L/4, metres.")
    calf_length_m: float = Field(gt=0, description="Knee–foot L_calf ≈ L/4, metres.")
    thigh_radius_m: float = Field(gt=0, description="Thigh cylinder radius, metres.")
    calf_radius_m: float = Field(gt=0, description="Calf cylinder radius, metres.")

    @classmethod
    def from_stature(cls, stature_m: float) -> "BodyDimensions":
        """The paper's proportions of stature L; radii not given by the paper are estimates."""
        L = float(stature_m)
        return cls(
            stature_m=L,
            head_radius_m=L / 16,
            torso_length_m=3 * L / 8,
            torso_radius_m=L / 11,
            upper_arm_length_m=L / 6,
            forearm_length_m=L / 6,
            arm_radius_m=L / 36,
            forearm_radius_m=L / 45,
            thigh_length_m=L / 4,
            calf_length_m=L / 4,
            thigh_radius_m=L / 22,
            calf_radius_m=L / 32,
        )
