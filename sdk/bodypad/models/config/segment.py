"""Configuration of the silhouette stage (METHOD §2)."""

from __future__ import annotations

from pydantic import Field

from bodypad.models.base import StrictModel

__all__ = ["SegmentConfig"]


class SegmentConfig(StrictModel):
    method: str = Field(default="mog2", description="Foreground extractor name (a registered plugin).")
