"""Camera and rig models (CONVENTIONS §1, §7): the in-memory form of a rig file.

Rig files are interchange files: lenient about unknown keys and number types
(``size = [1088.0, 1920.0]`` is fine), strict about what makes them wrong
(missing fields, shapes, non-finite numbers, non-rotations, duplicate names).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field, field_validator, model_validator

from bodypad.models.base import LenientModel, check_finite

__all__ = ["CameraSpec", "Rig"]

_DIST_LENGTHS = (4, 5, 8, 12, 14)


class CameraSpec(LenientModel):
    """One calibrated camera.

    Pixel convention: OpenCV (x right, y down, pixel (0, 0) is the top-left
    pixel's centre). Extrinsics map world → camera: ``x_cam = R @ X + t``.
    """

    name: str = Field(min_length=1, description="Camera name, unique in the rig.")
    size: tuple[int, int] = Field(description="Image size [width, height] in pixels.")
    matrix: list[list[float]] = Field(description="3×3 camera matrix K, pixels.")
    distortions: list[float] = Field(
        default_factory=lambda: [0.0, 0.0, 0.0, 0.0],
        description="OpenCV distortion coefficients k1, k2, p1, p2[, k3[, k4, k5, k6 …]].",
    )
    rotation: list[float] | None = Field(
        default=None, description="Rodrigues rotation vector, world → camera (radians)."
    )
    translation: list[float] | None = Field(
        default=None, description="Translation world → camera, metres."
    )
    fisheye: bool = Field(default=False, description="Fisheye model (not supported for projection).")
    device_id: str | None = Field(
        default=None, description="bodypad's stable device identity (USB serial or port path)."
    )

    @field_validator("size", mode="before")
    @classmethod
    def _size_integral(cls, v: object) -> object:
        if isinstance(v, (list, tuple)) and len(v) == 2:
            out = []
            for x in v:
                if isinstance(x, float):
                    if not math.isfinite(x) or x != int(x):
                        raise ValueError(f"size must be whole pixels, got {x}")
                    x = int(x)
                out.append(x)
            if any(isinstance(x, int) and x <= 0 for x in out):
                raise ValueError(f"size must be positive, got {list(v)}")
            return tuple(out)
        return v

    @field_validator("matrix")
    @classmethod
    def _matrix_shape(cls, v: list[list[float]]) -> list[list[float]]:
        check_finite(v, "matrix")
        if len(v) != 3 or any(len(r) != 3 for r in v):
            raise ValueError(f"matrix must be 3×3, got shape {[len(r) for r in v]}")
        k = np.asarray(v)
        if k[0, 0] <= 0 or k[1, 1] <= 0:
            raise ValueError("matrix focal lengths (fx, fy) must be positive")
        if abs(k[2, 0]) > 1e-9 or abs(k[2, 1]) > 1e-9 or abs(k[2, 2] - 1.0) > 1e-6:
            raise ValueError(f"matrix last row must be [0, 0, 1], got {v[2]}")
        return v

    @field_validator("distortions")
    @classmethod
    def _dist_len(cls, v: list[float]) -> list[float]:
        check_finite(v, "distortions")
        if len(v) not in _DIST_LENGTHS:
            raise ValueError(f"distortions must have one of {_DIST_LENGTHS} entries, got {len(v)}")
        return v

    @field_validator("rotation", "translation")
    @classmethod
    def _vec3(cls, v: list[float] | None) -> list[float] | None:
        if v is None:
            return v
        check_finite(v, "vector")
        if len(v) != 3:
            raise ValueError(f"must have 3 entries, got {len(v)}")
        return v

    @model_validator(mode="after")
    def _both_or_neither(self) -> "CameraSpec":
        if (self.rotation is None) != (self.translation is None):
            raise ValueError("rotation and translation must be given together")
        return self

    @property
    def has_extrinsics(self) -> bool:
        return self.rotation is not None

    @property
    def K(self) -> np.ndarray:
        """(3, 3) float64 camera matrix."""
        return np.asarray(self.matrix, dtype=np.float64)

    @property
    def dist(self) -> np.ndarray:
        """(n,) float64 OpenCV distortion coefficients."""
        return np.asarray(self.distortions, dtype=np.float64)

    @property
    def rvec(self) -> np.ndarray:
        """(3,) Rodrigues vector world → camera (zeros if intrinsics only)."""
        return np.asarray(self.rotation if self.rotation is not None else [0, 0, 0], dtype=np.float64)

    @property
    def tvec(self) -> np.ndarray:
        """(3,) translation world → camera, metres (zeros if intrinsics only)."""
        return np.asarray(self.translation if self.translation is not None else [0, 0, 0], dtype=np.float64)


class Rig(LenientModel):
    """A set of named cameras sharing one world frame (z up, metres)."""

    cameras: list[CameraSpec] = Field(min_length=1, description="Cameras in order.")
    metadata: dict[str, object] = Field(default_factory=dict, description="Free-form metadata.")

    @model_validator(mode="after")
    def _unique_names(self) -> "Rig":
        seen: set[str] = set()
        for c in self.cameras:
            if c.name in seen:
                raise ValueError(f"camera name {c.name!r} is duplicated")
            seen.add(c.name)
        return self

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.cameras]

    def __len__(self) -> int:
        return len(self.cameras)
