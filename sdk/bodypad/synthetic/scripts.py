"""The built-in scripts: named lists of phases, varied per subject and seed.

- ``session`` — a play session of about 2.6 minutes: a T-pose start, then 26
  "yes" (Y-pose held 0.9–1.3 s) and 26 "exit" (bow held 0.9–1.3 s) commands
  in a shuffled order, interleaved with distractor poses (one arm up, arms
  to the side, legs forward / to the side, sticky arms, hands at the head)
  and non-command movement (walking a loop, turning, idle sway).
- ``poses`` — every key pose once (about 45 s): for per-pose accuracy.
- ``commands`` — a T-pose, then 5 "yes" and 5 "exit" (about 25 s).
- ``locomotion`` — walking, turning and idling (about 20 s).

Every script starts with a T-pose held ≥ 2 s, as a game would ask for it.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from bodypad.errors import BodypadInputError
from bodypad.synthetic.motion import Phase

__all__ = ["SCRIPTS", "SCRIPT_NAMES", "make_script", "COMMAND_POSES"]

COMMAND_POSES: dict[str, str] = {"ypose": "yes", "bow": "exit"}
"""Key pose → the command its hold means (CONVENTIONS §3)."""

_DISTRACTORS: tuple[str, ...] = (
    "arms_side", "left_arm_up", "right_arm_up", "left_leg_forward", "right_leg_forward",
    "left_leg_side", "right_leg_side", "sticky_arms", "hands_head", "tpose",
)
_MOVES: tuple[str, ...] = ("walk", "turn", "idle")


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(np.round(rng.uniform(lo, hi), 2))


def _session(rng: np.random.Generator) -> list[Phase]:
    out = [Phase("tpose", _u(rng, 2.5, 3.0)), Phase("arms_down", _u(rng, 0.6, 1.0), 0.8)]
    commands = ["ypose"] * 26 + ["bow"] * 26
    rng.shuffle(commands)
    extras = list(_DISTRACTORS) + list(_MOVES)
    rng.shuffle(extras)
    # an extra (distractor or movement) after roughly every third command
    slots = sorted(rng.choice(np.arange(1, len(commands)), size=len(extras), replace=False).tolist())
    for i, cmd in enumerate(commands):
        if slots and slots[0] == i:
            slots.pop(0)
            name = extras.pop()
            if name == "walk":
                out.append(Phase("walk", _u(rng, 4.0, 4.8), 0.6))
            elif name == "turn":
                out.append(Phase("turn", _u(rng, 1.8, 2.8), 0.5))
            elif name == "idle":
                out.append(Phase("idle", _u(rng, 1.8, 3.0), 0.6))
            else:
                out.append(Phase(name, _u(rng, 0.9, 1.4), _u(rng, 0.5, 0.8)))
            out.append(Phase("arms_down", _u(rng, 0.3, 0.6), _u(rng, 0.5, 0.7)))
        out.append(Phase(cmd, _u(rng, 0.9, 1.3), _u(rng, 0.5, 0.7)))
        # back to rest between commands (a direct switch now and then)
        nxt = commands[i + 1] if i + 1 < len(commands) else None
        if rng.uniform() < 0.8 or nxt in (None, cmd):
            out.append(Phase("arms_down", _u(rng, 0.3, 0.7), _u(rng, 0.5, 0.65)))
    return out


def _poses(rng: np.random.Generator) -> list[Phase]:
    names = ["ypose", "bow", "arms_side", "left_arm_up", "right_arm_up", "left_leg_forward",
             "right_leg_forward", "left_leg_side", "right_leg_side", "sticky_arms", "hands_head"]
    rng.shuffle(names)
    out = [Phase("tpose", 2.5)]
    for n in names:
        out += [Phase("arms_down", _u(rng, 0.6, 1.0), 0.7), Phase(n, _u(rng, 1.5, 2.0), 0.8)]
    out += [Phase("arms_down", 0.8, 0.7), Phase("walk", 4.5), Phase("turn", 2.6, 0.5), Phase("idle", 3.0)]
    return out


def _commands(rng: np.random.Generator) -> list[Phase]:
    cmds = ["ypose"] * 5 + ["bow"] * 5
    rng.shuffle(cmds)
    out = [Phase("tpose", 2.5), Phase("arms_down", 0.8, 0.8)]
    for c in cmds:
        out += [Phase(c, _u(rng, 1.0, 1.5), 0.7), Phase("arms_down", _u(rng, 0.5, 0.9), 0.6)]
    return out


def _locomotion(rng: np.random.Generator) -> list[Phase]:
    return [Phase("tpose", 2.0), Phase("arms_down", 0.5, 0.7), Phase("walk", _u(rng, 4.5, 5.5)),
            Phase("turn", 2.6, 0.5), Phase("idle", 3.0), Phase("walk", 4.5), Phase("turn", 1.8, 0.5),
            Phase("arms_down", 1.0)]


SCRIPTS: dict[str, Callable[[np.random.Generator], list[Phase]]] = {
    "session": _session, "poses": _poses, "commands": _commands, "locomotion": _locomotion,
}
SCRIPT_NAMES: tuple[str, ...] = tuple(SCRIPTS)


def make_script(name: str, *, subject: str, seed: int) -> list[Phase]:
    """The phases of built-in script ``name`` for ``subject`` and ``seed`` (deterministic)."""
    try:
        fn = SCRIPTS[name]
    except KeyError:
        raise BodypadInputError(f"unknown synthetic script {name!r}", field="motion",
                                expected=" | ".join(SCRIPTS) + " | a .json or .bvh file", got=repr(name)) from None
    sid = sum(ord(c) * (i + 1) for i, c in enumerate(subject))
    return fn(np.random.default_rng([seed, sid, sum(map(ord, name))]))
