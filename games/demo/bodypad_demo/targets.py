"""The poses "Pose Says" can call, as patterns over bodypad's pose 5-tuple.

Each target is a command name (lowercase kebab-case, as every bodypad
command) and the :class:`bodypad.Pose` that fires it. ``"yes"`` (the
Y-pose, both arms up) starts the game and doubles as the target "arms up";
``"exit"`` (the bow) quits. The game's grammar plugin
(:mod:`bodypad_demo.grammar`) turns this table into a grammar.
"""

from __future__ import annotations

from dataclasses import dataclass

import bodypad

__all__ = ["Target", "TARGETS", "START", "QUIT", "target_named"]

START = "yes"
QUIT = "exit"


def _pose(left_leg: str = "down", right_leg: str = "down", left_arm: str = "down",
          right_arm: str = "down", torso: str = "up") -> bodypad.Pose:
    return bodypad.Pose(left_leg=left_leg, right_leg=right_leg, left_arm=left_arm,
                        right_arm=right_arm, torso=torso)


@dataclass(frozen=True)
class Target:
    """One pose the game can call.

    ``command`` is what the grammar fires when the player holds ``pose``;
    ``label`` is what the HUD shows.
    """

    command: str
    label: str
    pose: bodypad.Pose


TARGETS: tuple[Target, ...] = (
    Target("t-pose", "T-POSE", _pose(left_arm="side", right_arm="side")),
    Target(START, "BOTH ARMS UP", bodypad.Y_POSE),
    Target("left-arm-up", "LEFT ARM UP", _pose(left_arm="up")),
    Target("right-arm-up", "RIGHT ARM UP", _pose(right_arm="up")),
    Target("left-knee-up", "LEFT KNEE UP", _pose(left_leg="up")),
    Target("right-knee-up", "RIGHT KNEE UP", _pose(right_leg="up")),
    Target("left-leg-out", "LEFT LEG OUT", _pose(left_leg="side")),
    Target("right-leg-out", "RIGHT LEG OUT", _pose(right_leg="side")),
)
"""Every callable target, in a fixed order (the game draws from it with a seeded RNG)."""


def target_named(command: str) -> Target:
    """The target whose command is ``command`` (``KeyError`` if none)."""
    for t in TARGETS:
        if t.command == command:
            return t
    raise KeyError(command)
