"""Configuration of capture and synchronisation."""

from __future__ import annotations

from pydantic import Field

from bodypad.models.base import StrictModel

__all__ = ["CaptureConfig"]


class CaptureConfig(StrictModel):
    sync_tolerance_s: float = Field(default=0.02, gt=0, le=1, description="Frames within this of each other form a set, seconds.")
    incomplete: str = Field(default="carve", pattern="^(carve|drop)$", description="A set missing a camera: carve with the others, or drop it.")
