"""Configuration of the body-model fitting stage (METHOD §4–5)."""

from __future__ import annotations

from pydantic import Field

from bodypad.models.base import StrictModel

__all__ = ["FitConfig"]


class FitConfig(StrictModel):
    min_voxels: int = Field(default=200, ge=1, description="Fewer occupied voxels than this: no player.")
