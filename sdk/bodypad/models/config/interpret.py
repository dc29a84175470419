"""Configuration of pose semantics and commands (METHOD §6)."""

from __future__ import annotations

from pydantic import Field

from bodypad.models.base import StrictModel

__all__ = ["InterpretConfig"]


class InterpretConfig(StrictModel):
    hold_s: float = Field(default=0.3, ge=0, le=5, description="A pose must hold this long to fire, seconds.")
    cooldown_s: float = Field(default=0.0, ge=0, le=60, description="Minimum time between two firings, seconds.")
