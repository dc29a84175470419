"""Configuration of the visual-hull stage (METHOD §3)."""

from __future__ import annotations

from pydantic import Field

from bodypad.models.base import StrictModel

__all__ = ["CarveConfig"]


class CarveConfig(StrictModel):
    voxel_m: float = Field(default=0.02, ge=0.01, le=0.04, description="Voxel edge, metres (10–40 mm).")
    bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None = Field(
        default=None, description="Play volume [[xlo, ylo, zlo], [xhi, yhi, zhi]], metres; None = derive from the rig."
    )
    tolerance: int = Field(default=0, ge=0, le=2, description="k: a voxel stays if at least n−k views see it.")
    max_memory_mb: float = Field(default=2048, gt=0, description="Refuse grids whose tables would need more, MB.")
