"""Configuration of pose semantics and commands (METHOD §6, CONVENTIONS §3).

Every angle is in degrees and judged **relative to the body**, in a frame
built from the fitted skeleton each frame (see docs/grammars.md for
pictures):

- *lateral* axis: from the right shoulder/hip to the left shoulder/hip
  (the mean of the two lines);
- *trunk up*: pelvis → neck (the spine);
- *forward*: lateral × up, the way the chest faces.

Arms are judged in the trunk frame (so a raised arm stays "up" when the
player leans), with a gravity fallback for "down" (arms hanging in a bow are
"down"). Legs and torso are judged against gravity (world z) with the body's
own facing direction: "standing on a leg" and "bending forward from
vertical" are statements about gravity, and a bow would otherwise read as
both knees raised.

Optionally (``leg_lift_m``), a leg counts as up or side only when its foot
is lifted above the other foot: "down" then means standing on it, so a
crouch keeps both legs down.

Each boundary has a hysteresis margin: to leave the current value the
angle must cross the boundary by ``hysteresis_deg`` (lifts by
``hysteresis_lift_m``), so a limb held near a boundary does not flicker.
"""

from __future__ import annotations

from pydantic import Field, model_validator

from bodypad.models.base import StrictModel

__all__ = ["InterpretConfig"]


class InterpretConfig(StrictModel):
    """Thresholds of the pose classifier and timing of the command engine."""

    hold_s: float = Field(default=0.3, ge=0, le=5, description="A pose must hold this long to fire, seconds.")
    cooldown_s: float = Field(default=0.0, ge=0, le=60, description="Minimum time between two firings of one command, seconds.")
    release_s: float = Field(
        default=0.0, ge=0, le=5,
        description="After firing, the pattern must be left at least this long before it can fire again, seconds "
                    "(a brief misreading inside a long hold does not repeat the command).",
    )
    gap_s: float = Field(
        default=0.0, ge=0, le=1,
        description="A hold survives the pattern being left (or the pose missing) for at most this long, seconds.",
    )
    settle_s: float = Field(
        default=0.2, ge=0, le=5,
        description="After tracking is (re)acquired, and after a camera drops out or comes back, commands are held "
                    "for this long (the fit settles on the new hull first), seconds; the pose is still reported.",
    )
    grammar: str = Field(
        default="default",
        description="Grammar used when bodypad.open() is given none: a registered grammar name or a grammar file path.",
    )

    arm_up_deg: float = Field(
        default=35.0, ge=0, le=89,
        description="Arm up: the shoulder→hand line rises more than this above the trunk's horizontal plane.",
    )
    arm_side_deg: float = Field(
        default=-35.0, ge=-89, le=0,
        description="Arm side: elevation above this (and not up), held out sideways (see arm_side_azimuth_deg).",
    )
    arm_side_azimuth_deg: float = Field(
        default=60.0, ge=10, le=90,
        description="Arm side: the arm's horizontal direction within this of straight out sideways (else it reads down).",
    )
    arm_down_gravity_deg: float = Field(
        default=-50.0, ge=-89, le=0,
        description="Arm down regardless of the trunk: the arm points below this elevation against gravity (arms hanging in a bow).",
    )
    leg_up_deg: float = Field(
        default=40.0, ge=5, le=89,
        description="Leg up: the thigh (hip→knee) is swung forward of vertical by more than this (knee raised).",
    )
    leg_side_deg: float = Field(
        default=22.0, ge=5, le=89,
        description="Leg side: the thigh is swung out sideways from vertical by more than this.",
    )
    leg_lift_m: float | None = Field(
        default=None, ge=0, le=1,
        description="If set: a leg is up or side only when its foot is this much higher than the other foot, "
                    "metres (else the player stands on it: a crouch or a wide stance keeps the legs down). "
                    "Off by default: on real motion (BVH) it turns walking bent over into many short bows.",
    )
    hysteresis_lift_m: float = Field(
        default=0.03, ge=0, le=0.5, description="Hysteresis margin of leg_lift_m, metres.",
    )
    torso_forward_deg: float = Field(
        default=35.0, ge=5, le=89,
        description="Torso forward: the spine (pelvis→neck) leans forward of vertical by more than this.",
    )
    hysteresis_deg: float = Field(
        default=7.0, ge=0, le=30,
        description="Margin an angle must cross a boundary by to leave the current value, degrees.",
    )
    history_s: float = Field(
        default=3.0, gt=0, le=60,
        description="Skeleton history kept for code grammars (temporal gestures), seconds.",
    )

    @model_validator(mode="after")
    def _ordered(self) -> "InterpretConfig":
        if self.arm_side_deg >= self.arm_up_deg:
            raise ValueError(f"arm_side_deg ({self.arm_side_deg}) must be below arm_up_deg ({self.arm_up_deg})")
        return self
