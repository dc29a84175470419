"""The motion file (CONVENTIONS §4): input to the synthetic actor.

An interchange file: unknown keys are ignored (``"units"``, ``"up"``,
``"note"`` …); every frame must hold all 15 points as [x, y, z] metres,
world frame (z up). :func:`bodypad.io.motion.load_motion` reads it (and BVH).
"""

from __future__ import annotations

from pydantic import Field, field_validator

from bodypad.models.base import LenientModel, check_finite
from bodypad.models.skeleton import JOINT_NAMES

__all__ = ["MotionFile"]


class MotionFile(LenientModel):
    """``{"fps": <number>, "frames": [{<point name>: [x, y, z], …}, …]}``, metres, world (z up)."""

    fps: float = Field(gt=0, description="Frame rate of the motion, frames per second.")
    frames: list[dict[str, tuple[float, float, float]]] = Field(
        min_length=1, description="One object per frame: each of the 15 point names → [x, y, z] metres, world (z up)."
    )

    @field_validator("frames")
    @classmethod
    def _all_points(cls, v: list[dict[str, tuple[float, float, float]]]) -> list[dict[str, tuple[float, float, float]]]:
        for i, fr in enumerate(v):
            missing = [n for n in JOINT_NAMES if n not in fr]
            if missing:
                raise ValueError(f"frame {i} lacks {missing[0]!r} (every frame holds all 15 points)")
            check_finite([list(p) for p in fr.values()], f"frame {i}")
        return v
