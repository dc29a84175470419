"""A scripted player for the synthetic world: plays a believable game of "Pose Says".

The player knows the game's rules and seed, so it knows which targets will be
called and when (relative to its "yes"), and it plans a motion script of key
poses for the synthetic actor: a T-pose to be picked up by the tracker, the
Y-pose to start, then for each round a human reaction — mostly prompt, a few
mistakes (the wrong pose first, then the right one), one late reaction, one
round missed altogether — and a bow to quit.

The plan is only the actor's script. The game itself never sees it: what the
game reacts to are the commands the pipeline reads from the rendered camera
images, so a plan that the pipeline misreads shows up as a lower score.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from typing import Any

from bodypad_demo.game import Rules, schedule

__all__ = ["Step", "Plan", "KEY_POSE", "plan_session", "to_phases"]

KEY_POSE: dict[str, str] = {
    "t-pose": "tpose",
    "yes": "ypose",
    "exit": "bow",
    "left-arm-up": "left_arm_up",
    "right-arm-up": "right_arm_up",
    "left-knee-up": "left_leg_forward",
    "right-knee-up": "right_leg_forward",
    "left-leg-out": "left_leg_side",
    "right-leg-out": "right_leg_side",
}
"""Target command → the synthetic actor's key-pose name that shows it."""

NEUTRAL = "arms_down"
WRONG_FOR: dict[str, str] = {
    "t-pose": "yes",
    "yes": "t-pose",
    "left-arm-up": "right-arm-up",
    "right-arm-up": "left-arm-up",
    "left-knee-up": "right-knee-up",
    "right-knee-up": "left-knee-up",
    "left-leg-out": "right-leg-out",
    "right-leg-out": "left-leg-out",
}
"""The mix-up a hurried player makes: mostly the mirror image."""


@dataclass(frozen=True)
class Step:
    """One key pose of the script: move into ``pose`` over ``transition_s``, hold ``hold_s`` (seconds)."""

    pose: str
    hold_s: float
    transition_s: float = 0.6


@dataclass(frozen=True)
class Plan:
    """The script and what the player meant by it (for tests and the summary).

    ``behaviour[k]`` is how round k+1 is played: ``"prompt"``, ``"wrong"``
    (wrong pose first), ``"late"`` or ``"miss"``. ``yes_at_s`` is when the
    player expects its "yes" to fire, seconds from the script's start.
    """

    steps: tuple[Step, ...]
    behaviour: tuple[str, ...]
    yes_at_s: float

    @property
    def seconds(self) -> float:
        return sum(s.hold_s + s.transition_s for s in self.steps)


def plan_session(rules: Rules, seed: int, *, hold_s: float = 0.3, latency_s: float = 0.15) -> Plan:
    """Plan a session against the game that ``rules`` and ``seed`` define.

    ``hold_s`` is the grammar's hold time and ``latency_s`` the pipeline's
    expected delay; together they say when the player's poses will fire.
    """
    rng = random.Random(seed * 7919 + 17)
    rounds = schedule(rules, seed)
    steps: list[Step] = []
    now = 0.0

    def add(pose: str, hold: float, transition: float = 0.6) -> float:
        nonlocal now
        steps.append(Step(pose, round(max(hold, 0.0), 3), transition))
        now += max(hold, 0.0) + transition
        return now - max(hold, 0.0)  # when the pose is reached

    def wait_until(t: float) -> None:
        if t - now > 0.05:
            add(NEUTRAL, t - now - 0.4, 0.4)

    def fires_at(reached: float) -> float:
        return reached + hold_s + latency_s

    # a T-pose first, as a game asks for it (the tracker initialises from it); a
    # script's first phase starts in its pose, so it has no transition
    add("tpose", 2.2, 0.0)
    add(NEUTRAL, 0.8)
    yes_at = fires_at(add(KEY_POSE["yes"], 1.0, 0.7))
    add(NEUTRAL, 0.3, 0.5)

    # about half the rounds go to plan (rounding down); the others hold one mistake each (a second one
    # in a long game), a late reaction and a round missed altogether
    specials = ["wrong", "late", "miss", "wrong"][: max(0, min(4, (len(rounds) + 1) // 2))]
    behaviour = ["prompt"] * len(rounds)
    slots = list(range(1, len(rounds)))
    rng.shuffle(slots)
    for k, kind in zip(slots, specials):
        behaviour[k] = kind

    for rnd, how in zip(rounds, behaviour):
        call = yes_at + rnd.start
        pose = KEY_POSE[rnd.target.command]
        if how == "wrong":
            wait_until(call + rng.uniform(0.2, 0.4))
            add(KEY_POSE[WRONG_FOR[rnd.target.command]], 0.7, 0.5)
            add(NEUTRAL, 0.1, 0.4)
            add(pose, 0.9, 0.5)
        elif how == "late":
            wait_until(call + rules.window_s - 1.5)
            add(pose, 0.9, 0.5)
        elif how == "miss":  # reacts only as the clock runs out: the command lands after the window
            wait_until(call + rules.window_s - 0.3)
            add(pose, 0.6, 0.5)
        else:
            wait_until(call + rng.uniform(0.3, 0.8))
            add(pose, 1.0, 0.6)
        add(NEUTRAL, 0.2, 0.5)
    wait_until(yes_at + rules.length_s + 0.8)
    add(KEY_POSE["exit"], 1.2, 0.9)
    add(NEUTRAL, 0.4, 0.8)
    return Plan(tuple(steps), tuple(behaviour), yes_at)


def to_phases(plan: Plan) -> list[Any]:
    """The plan as the synthetic world's ``motion=`` argument (a list of ``Phase``)."""
    from bodypad.synthetic.motion import Phase

    return [Phase(s.pose, s.hold_s, transition_s=s.transition_s) for s in plan.steps]
