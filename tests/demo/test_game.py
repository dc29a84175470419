"""The rules of "Pose Says", played with fake command events (no pipeline)."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from bodypad_demo.game import PoseSays, Rules, schedule
from bodypad_demo.targets import TARGETS


@dataclass(frozen=True)
class Cmd:
    name: str
    t: float
    type: str = "command"


RULES = Rules(rounds=5, countdown_s=2.0, window_s=3.0, gap_s=1.0)


def started(seed: int = 0, t0: float = 10.0) -> PoseSays:
    g = PoseSays(RULES, seed=seed)
    g.feed(Cmd("yes", t0))
    return g


def call_time(g: PoseSays, k: int) -> float:
    return g.started_at + g.rounds[k].start


def test_schedule_is_deterministic_per_seed_and_never_repeats_back_to_back() -> None:
    a, b, c = schedule(RULES, 3), schedule(RULES, 3), schedule(RULES, 4)
    assert [r.target for r in a] == [r.target for r in b]
    assert [r.target for r in schedule(Rules(rounds=30), 3)] != [r.target for r in schedule(Rules(rounds=30), 4)]
    long_rules = Rules(rounds=50, window_s=2.0, gap_s=0.5)
    for rules, rounds in ((RULES, a), (RULES, c), (long_rules, schedule(long_rules, 9))):
        assert rounds[0].target.command != "yes"
        assert all(x.target != y.target for x, y in zip(rounds, rounds[1:]))
        assert all(y.start - x.start == pytest.approx(rules.period_s) for x, y in zip(rounds, rounds[1:]))
        assert all(r.end - r.start == pytest.approx(rules.window_s) for r in rounds)
    # every target once before any twice
    deal = [r.target.command for r in schedule(Rules(rounds=len(TARGETS)), 5)]
    assert len(set(deal)) >= len(TARGETS) - 1


def test_waits_for_yes_and_ignores_other_commands_before() -> None:
    g = PoseSays(RULES, seed=0)
    assert g.feed(Cmd("t-pose", 1.0)) == [] and g.phase == "waiting"
    g.advance(100.0)
    assert g.phase == "waiting"
    out = g.feed(Cmd("yes", 101.0))
    assert [e.kind for e in out] == ["started"] and g.phase == "countdown"


def test_a_prompt_match_scores_more_than_a_late_one_and_streaks_add_up() -> None:
    g = started()
    first = g.rounds[0].target.command
    g.advance(call_time(g, 0))
    assert g.phase == "round" and g.hud().target == g.rounds[0].target.label
    quick = g.feed(Cmd(first, call_time(g, 0) + 0.5))
    assert quick[-1].kind == "match"
    second = g.rounds[1].target.command
    late = g.feed(Cmd(second, call_time(g, 1) + 2.9))
    assert late[0].kind == "called" and late[-1].kind == "match"
    assert g.streak == 2
    # the late one has a smaller speed bonus but a streak bonus on top
    assert late[-1].points - RULES.streak_points < quick[-1].points
    assert g.score == quick[-1].points + late[-1].points


def test_wrong_pose_breaks_the_streak_but_the_round_goes_on() -> None:
    g = started()
    g.feed(Cmd(g.rounds[0].target.command, call_time(g, 0) + 0.5))
    target = g.rounds[1].target.command
    wrong = next(t.command for t in TARGETS if t.command != target)
    out = g.feed(Cmd(wrong, call_time(g, 1) + 0.5))
    assert out[-1].kind == "wrong" and g.streak == 0
    out = g.feed(Cmd(target, call_time(g, 1) + 1.5))
    assert out[-1].kind == "match" and g.streak == 1
    assert g.summary()["mistakes"] == 1


def test_timeout_is_a_miss_and_a_command_in_the_gap_counts_for_nothing() -> None:
    g = started()
    target = g.rounds[0].target.command
    out = g.feed(Cmd(target, call_time(g, 0) + RULES.window_s + 0.2))  # in the gap: too late
    assert [e.kind for e in out] == ["called", "miss"]
    assert g.score == 0 and g.phase == "gap"


def test_a_long_silence_closes_every_round_in_order_then_waits_for_the_bow() -> None:
    g = started()
    out = g.advance(g.started_at + 1000.0)
    kinds = [e.kind for e in out]
    assert kinds == ["called", "miss"] * RULES.rounds + ["finished"]
    assert [e.round for e in out if e.kind == "called"] == list(range(1, RULES.rounds + 1))
    assert g.phase == "finished" and not g.done
    g.feed(Cmd("exit", g.started_at + 1001.0))
    assert g.done
    s = g.summary()
    assert s["rounds_played"] == RULES.rounds and s["rounds_missed"] == RULES.rounds
    assert s["started_on"] == "yes" and s["ended_on"] == "exit"


def test_bow_quits_from_any_phase() -> None:
    for when in (0.5, 2.5, 5.5):  # countdown, first round, gap
        g = started(t0=0.0)
        out = g.feed(Cmd("exit", when))
        assert out[-1].kind == "quit" and g.done
    g = PoseSays(RULES)
    g.feed(Cmd("exit", 1.0))
    assert g.done and g.summary()["started_on"] is None


def test_only_command_events_count() -> None:
    g = started()

    @dataclass(frozen=True)
    class PoseChanged:
        t: float
        type: str = "pose_changed"
        name: str = "yes"

    g.feed(PoseChanged(call_time(g, 0) + 0.5))
    assert g.score == 0 and g.commands == ["yes"]


def test_rules_reject_nonsense() -> None:
    with pytest.raises(ValueError, match="rounds"):
        Rules(rounds=0)
    with pytest.raises(ValueError, match="window_s"):
        Rules(window_s=0)
