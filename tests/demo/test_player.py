"""The scripted player's plan, played against the game through an ideal pipeline (no rendering)."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from bodypad_demo.game import PoseSays, Rules
from bodypad_demo.player import KEY_POSE, plan_session

COMMAND_OF = {pose: cmd for cmd, pose in KEY_POSE.items()}
HOLD, LATENCY = 0.3, 0.15


@dataclass(frozen=True)
class Cmd:
    name: str
    t: float
    type: str = "command"


def ideal_commands(plan, offset: float = 0.0) -> list[Cmd]:
    """The commands a perfect pipeline would fire: each held key pose fires once, HOLD after it is reached."""
    out, now = [], 0.0
    for s in plan.steps:
        reached = now + s.transition_s
        now = reached + s.hold_s
        if s.pose in COMMAND_OF and s.hold_s >= HOLD:
            out.append(Cmd(COMMAND_OF[s.pose], reached + HOLD + LATENCY + offset))
    return out


@pytest.mark.parametrize("seed", [0, 1, 2, 7])
@pytest.mark.parametrize("offset", [-0.25, 0.0, 0.25])  # the pipeline a little faster or slower than planned
@pytest.mark.parametrize("rounds", [6, 8])
def test_plan_plays_as_the_player_meant(seed: int, offset: float, rounds: int) -> None:
    rules = Rules(rounds=rounds)
    plan = plan_session(rules, seed, hold_s=HOLD, latency_s=LATENCY)
    game = PoseSays(rules, seed=seed)
    for c in ideal_commands(plan, offset):
        game.feed(c)
    game.advance(plan.seconds + 5)
    s = game.summary()
    assert s["started_on"] == "yes" and s["ended_on"] == "exit"
    assert s["rounds_played"] == rules.rounds
    by_round = {}
    for e in game.log:
        by_round.setdefault(e.round, []).append(e.kind)
    for k, how in enumerate(plan.behaviour, start=1):
        kinds = by_round[k]
        if how == "miss":
            assert "match" not in kinds and "miss" in kinds, (k, how, kinds)
        else:
            assert "match" in kinds, (k, how, kinds)
        assert ("wrong" in kinds) == (how == "wrong"), (k, how, kinds)
    assert plan.behaviour.count("miss") == 1 and plan.behaviour.count("late") == 1
    assert plan.behaviour.count("wrong") == (2 if rules.rounds >= 8 else 1) and plan.behaviour[0] == "prompt"
    assert plan.behaviour.count("prompt") >= rules.rounds // 2
    late = next(o for o, how in zip(game.outcomes, plan.behaviour) if how == "late")
    prompt = [o.reaction_s for o, how in zip(game.outcomes, plan.behaviour) if how == "prompt"]
    assert late.reaction_s > max(prompt)
    assert 20 < plan.seconds < 60


def test_plan_is_deterministic_and_depends_on_the_seed() -> None:
    a, b, c = (plan_session(Rules(), s) for s in (3, 3, 4))
    assert a == b and a != c
