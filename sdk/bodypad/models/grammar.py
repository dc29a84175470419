"""Declarative pose grammars: a command fires when a pose pattern holds.

A grammar file (TOML or JSON) is one of bodypad's own files: strict, an
unknown key is an error. It is data, never executed::

    name = "my-game"
    description = "jump and duck"

    [[commands]]
    name = "yes"                      # lowercase kebab-case
    pattern = { left_arm = "up", right_arm = "up", torso = "up" }   # missing keys are "*"
    hold_s = 0.3                      # optional: default InterpretConfig.hold_s
    cooldown_s = 1.0                  # optional: default InterpretConfig.cooldown_s

A pattern names a value per limb (``left_leg``, ``right_leg``, ``left_arm``,
``right_arm`` ∈ up/side/down, ``torso`` ∈ up/forward) or ``"*"`` (any);
it may also be written as a list of five values in that order.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from bodypad.models.base import StrictModel
from bodypad.models.pose import POSE_KEYS, Pose

__all__ = ["PosePattern", "CommandRule", "GrammarSpec", "COMMAND_NAME_PATTERN"]

COMMAND_NAME_PATTERN = r"^[a-z0-9]+(-[a-z0-9]+)*$"

LimbPattern = Literal["up", "side", "down", "*"]
TorsoPattern = Literal["up", "forward", "*"]


class PosePattern(StrictModel):
    """A pattern over the pose 5-tuple; ``"*"`` matches any value."""

    left_leg: LimbPattern = "*"
    right_leg: LimbPattern = "*"
    left_arm: LimbPattern = "*"
    right_arm: LimbPattern = "*"
    torso: TorsoPattern = "*"

    @model_validator(mode="before")
    @classmethod
    def _from_list(cls, v: Any) -> Any:
        if isinstance(v, (list, tuple)):
            if len(v) != len(POSE_KEYS):
                raise ValueError(f"a pattern list needs {len(POSE_KEYS)} values ({', '.join(POSE_KEYS)}), got {len(v)}")
            return dict(zip(POSE_KEYS, v))
        return v

    @model_validator(mode="after")
    def _not_everything(self) -> "PosePattern":
        if all(getattr(self, k) == "*" for k in POSE_KEYS):
            raise ValueError("a pattern of only '*' would fire all the time; name at least one limb")
        return self

    def matches(self, pose: Pose | None) -> bool:
        """Whether ``pose`` fits the pattern (``None`` — no pose — never does)."""
        if pose is None:
            return False
        return all(getattr(self, k) in ("*", getattr(pose, k)) for k in POSE_KEYS)

    @classmethod
    def of(cls, pose: Pose) -> "PosePattern":
        """The pattern matching exactly ``pose``."""
        return cls(**pose.as_dict())


class CommandRule(StrictModel):
    """One command: its name, the pattern that fires it, and its timing."""

    name: str = Field(pattern=COMMAND_NAME_PATTERN, description="Lowercase kebab-case command name, e.g. 'yes', 'jump-left'.")
    pattern: PosePattern = Field(description="Pose pattern (per limb a value or '*'), or a list of 5 values.")
    hold_s: float | None = Field(default=None, ge=0, le=5, description="Hold time, seconds; default InterpretConfig.hold_s.")
    cooldown_s: float | None = Field(default=None, ge=0, le=60, description="Minimum time between firings, seconds; default InterpretConfig.cooldown_s.")
    release_s: float | None = Field(default=None, ge=0, le=5, description="The pattern must be left this long before it can fire again, seconds; default InterpretConfig.release_s.")
    description: str = ""


class GrammarSpec(StrictModel):
    """A declarative grammar: a named list of pose commands."""

    name: str = Field(pattern=r"^[a-z0-9]+([-_][a-z0-9]+)*$", description="Grammar name (lowercase; '-' or '_' between words).")
    description: str = ""
    commands: list[CommandRule] = Field(min_length=1, description="The commands, tried in order each frame.")

    @field_validator("commands")
    @classmethod
    def _unique(cls, v: list[CommandRule]) -> list[CommandRule]:
        seen: set[str] = set()
        for rule in v:
            if rule.name in seen:
                raise ValueError(f"command {rule.name!r} is defined twice")
            seen.add(rule.name)
        return v
