"""The pose 5-tuple (CONVENTIONS §3)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from bodypad.models.base import FrozenModel

__all__ = ["LimbValue", "TorsoValue", "Pose", "POSE_KEYS", "Y_POSE", "BOW"]

LimbValue = Literal["up", "side", "down"]
TorsoValue = Literal["up", "forward"]
POSE_KEYS: tuple[str, ...] = ("left_leg", "right_leg", "left_arm", "right_arm", "torso")


class Pose(FrozenModel):
    """BodyPose = {left leg, right leg, left arm, right arm, torso}, judged relative to the body."""

    left_leg: LimbValue = Field(description="up: knee raised forward; side: leg swung out; down: standing on it.")
    right_leg: LimbValue = Field(description="As left_leg.")
    left_arm: LimbValue = Field(description="up: raised above the shoulders; side: held out ~horizontally; down: otherwise.")
    right_arm: LimbValue = Field(description="As left_arm.")
    torso: TorsoValue = Field(description="forward: trunk bent forward well away from vertical.")

    def as_dict(self) -> dict[str, str]:
        return {k: getattr(self, k) for k in POSE_KEYS}

    def as_tuple(self) -> tuple[str, str, str, str, str]:
        return tuple(getattr(self, k) for k in POSE_KEYS)  # type: ignore[return-value]


Y_POSE = Pose(left_leg="down", right_leg="down", left_arm="up", right_arm="up", torso="up")
BOW = Pose(left_leg="down", right_leg="down", left_arm="down", right_arm="down", torso="forward")
