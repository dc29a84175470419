"""The voxel grid over the play volume."""

from __future__ import annotations

import numpy as np
from pydantic import Field, model_validator

from bodypad.models.base import StrictModel

__all__ = ["VoxelGridSpec"]


class VoxelGridSpec(StrictModel):
    """An axis-aligned voxel grid in the world frame (z up, metres).

    Voxel ``(i, j, k)`` has its centre at ``lo + (i + 0.5, j + 0.5, k + 0.5) * voxel_m``.
    The grid covers ``[lo, lo + shape * voxel_m)``; ``shape`` is
    ``ceil((hi - lo) / voxel_m)`` per axis.
    """

    lo: tuple[float, float, float] = Field(description="Lower corner (x, y, z), metres, world.")
    hi: tuple[float, float, float] = Field(description="Upper corner (x, y, z), metres, world.")
    voxel_m: float = Field(default=0.02, ge=0.005, le=0.2, description="Voxel edge length, metres.")

    @model_validator(mode="after")
    def _ordered(self) -> "VoxelGridSpec":
        if any(h <= l for l, h in zip(self.lo, self.hi)):
            raise ValueError(f"hi must exceed lo on every axis, got lo={self.lo} hi={self.hi}")
        return self

    @property
    def shape(self) -> tuple[int, int, int]:
        """Number of voxels along (x, y, z)."""
        ext = np.asarray(self.hi) - np.asarray(self.lo)
        n = np.ceil(ext / self.voxel_m - 1e-9).astype(int)
        return int(n[0]), int(n[1]), int(n[2])

    @property
    def count(self) -> int:
        sx, sy, sz = self.shape
        return sx * sy * sz

    def centres(self) -> np.ndarray:
        """(N, 3) float64 voxel centres, metres, world, in C order of (i, j, k)."""
        sx, sy, sz = self.shape
        lo = np.asarray(self.lo)
        ii, jj, kk = np.meshgrid(np.arange(sx), np.arange(sy), np.arange(sz), indexing="ij")
        idx = np.stack([ii.ravel(), jj.ravel(), kk.ravel()], axis=1)
        return lo + (idx + 0.5) * self.voxel_m

    def index_to_centre(self, ijk: np.ndarray) -> np.ndarray:
        """(N, 3) int voxel indices → (N, 3) float64 centres, metres."""
        return np.asarray(self.lo) + (np.asarray(ijk, dtype=np.float64) + 0.5) * self.voxel_m
