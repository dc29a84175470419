""""Pose Says": the game's rules as a pure state machine over pad events.

The game never touches cameras or the pipeline: it is fed events (anything
with ``type``, ``name`` and ``t`` attributes, such as the
:class:`bodypad.models.events.CommandEvent` a pad delivers) and the current
time, and it answers with :class:`GameEvent` records. That makes every rule
testable with a handful of fake events.

How a game goes::

    waiting  --"yes"-->  countdown  -->  round 1 (target called, clock runs)
             -->  gap  -->  round 2 ... round N  -->  finished  --"exit"-->  over

A bow ("exit") quits from any phase. During a round the target's command
scores (base points + a speed bonus for a quick match + a streak bonus);
any other target's command is a mistake (the streak breaks, the round goes
on); a round whose clock runs out is a miss. The rounds' targets and times
(relative to the start) depend only on the seed, so a scripted player can
play a believable session against them (see :mod:`bodypad_demo.player`).
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from typing import Any

from bodypad_demo.targets import QUIT, START, TARGETS, Target

__all__ = ["Rules", "Round", "GameEvent", "Hud", "PoseSays", "schedule"]


@dataclass(frozen=True)
class Rules:
    """The game's knobs. Times in seconds, points as integers."""

    rounds: int = 5
    countdown_s: float = 2.0
    window_s: float = 3.2
    gap_s: float = 1.2
    base_points: int = 100
    speed_points: int = 100
    streak_points: int = 50

    def __post_init__(self) -> None:
        if self.rounds < 1:
            raise ValueError(f"rules.rounds: expected at least 1, got {self.rounds}")
        for name in ("countdown_s", "window_s", "gap_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"rules.{name}: expected a positive number of seconds, got {getattr(self, name)}")

    @property
    def period_s(self) -> float:
        """From one round's call to the next one's, seconds."""
        return self.window_s + self.gap_s

    @property
    def length_s(self) -> float:
        """From the start ("yes") to the end of the last round, seconds."""
        return self.countdown_s + self.rounds * self.period_s - self.gap_s


@dataclass(frozen=True)
class Round:
    """One called target: open from ``start`` to ``end`` (seconds after the game's start)."""

    number: int
    target: Target
    start: float
    end: float


def schedule(rules: Rules, seed: int) -> list[Round]:
    """The rounds of a game for ``seed``: targets dealt from a shuffled deck, no immediate repeats.

    Every target comes up once before any comes up again. Times are relative
    to the start command. The first round never calls "yes" again (the
    player has just made it).
    """
    rng = random.Random(seed)
    rounds: list[Round] = []
    deck: list[Target] = []
    previous = START
    for k in range(rules.rounds):
        if not deck:
            deck = list(TARGETS)
            rng.shuffle(deck)
        pick = next(i for i, t in enumerate(deck) if t.command != previous or len(deck) == 1)
        target = deck.pop(pick)
        if target.command == previous:  # only possible with a one-target deck: draw afresh
            target = rng.choice([t for t in TARGETS if t.command != previous])
        start = rules.countdown_s + k * rules.period_s
        rounds.append(Round(k + 1, target, start, start + rules.window_s))
        previous = target.command
    return rounds


@dataclass(frozen=True)
class GameEvent:
    """Something that happened in the game.

    ``kind`` is one of ``"started"``, ``"called"`` (a round opened),
    ``"match"``, ``"wrong"``, ``"miss"``, ``"finished"`` (all rounds played)
    and ``"quit"``. ``t`` is the pad's clock (seconds). ``points`` is what a
    match earned; ``text`` is a line fit for the HUD's log.
    """

    kind: str
    t: float
    round: int = 0
    target: str = ""
    points: int = 0
    text: str = ""


@dataclass(frozen=True)
class Hud:
    """What the screen shows at one moment (see :meth:`PoseSays.hud`)."""

    phase: str
    score: int
    streak: int
    best_streak: int
    round: int
    rounds: int
    target: str
    time_left_s: float
    message: str


@dataclass
class _Outcome:
    matched: bool = False
    points: int = 0
    reaction_s: float | None = None
    mistakes: int = 0


@dataclass
class PoseSays:
    """One game of "Pose Says".

    Feed it the pad's events with :meth:`feed` and the clock with
    :meth:`advance`; both return the :class:`GameEvent` records they caused,
    in order. ``t`` is the pad's clock in seconds (frame time for recorded
    and synthetic sources).
    """

    rules: Rules = field(default_factory=Rules)
    seed: int = 0
    phase: str = "waiting"
    score: int = 0
    streak: int = 0
    best_streak: int = 0
    started_at: float | None = None
    commands: list[str] = field(default_factory=list)
    log: list[GameEvent] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.rounds: list[Round] = schedule(self.rules, self.seed)
        self.outcomes: list[_Outcome] = [_Outcome() for _ in self.rounds]
        self._current = -1  # index of the open round, or of the last one opened
        self._now = float("-inf")

    # --- the two inputs ----------------------------------------------------------------

    def feed(self, event: Any) -> list[GameEvent]:
        """React to one pad event; only ``type == "command"`` events matter to the rules."""
        t = float(getattr(event, "t", self._now))
        out = self.advance(t)
        if getattr(event, "type", None) != "command":
            return out
        name = str(event.name)
        self.commands.append(name)
        if name == QUIT and self.phase != "over":
            self.phase = "over"
            out.append(self._emit("quit", t, text="bow: bye!"))
        elif self.phase == "waiting" and name == START:
            self.phase = "countdown"
            self.started_at = t
            out.append(self._emit("started", t, text="yes! get ready"))
            out += self.advance(t)
        elif self.phase == "round":
            out += self._judge(name, t)
        return out

    def advance(self, t: float) -> list[GameEvent]:
        """Move the clock to ``t`` seconds: open rounds, close them as misses when time runs out."""
        out: list[GameEvent] = []
        self._now = max(self._now, t)
        if self.started_at is None or self.phase in ("waiting", "finished", "over"):
            return out
        rel = self._now - self.started_at
        while True:
            if self.phase == "round":
                rnd = self.rounds[self._current]
                if rel < rnd.end:
                    break
                if not self.outcomes[self._current].matched:
                    self.streak = 0
                    out.append(self._emit("miss", self.started_at + rnd.end, rnd.number, rnd.target.command,
                                          text=f"too slow: {rnd.target.label}"))
                self.phase = "gap"
            elif self.phase in ("countdown", "gap"):
                nxt = self._current + 1
                if nxt >= len(self.rounds):
                    self.phase = "finished"
                    out.append(self._emit("finished", self._now, text=f"done! score {self.score} - bow to quit"))
                    break
                if rel < self.rounds[nxt].start:
                    break
                self._current = nxt
                self.phase = "round"
                rnd = self.rounds[nxt]
                out.append(self._emit("called", self.started_at + rnd.start, rnd.number, rnd.target.command,
                                      text=f"pose says: {rnd.target.label}"))
            else:  # pragma: no cover - every phase is handled above
                break
        return out

    # --- rules -------------------------------------------------------------------------

    def _judge(self, name: str, t: float) -> list[GameEvent]:
        rnd = self.rounds[self._current]
        outcome = self.outcomes[self._current]
        if outcome.matched:
            return []
        if name == rnd.target.command:
            start = (self.started_at or 0.0) + rnd.start
            elapsed = min(max(t - start, 0.0), self.rules.window_s)
            self.streak += 1
            self.best_streak = max(self.best_streak, self.streak)
            speed = round(self.rules.speed_points * (1.0 - elapsed / self.rules.window_s))
            points = self.rules.base_points + speed + self.rules.streak_points * (self.streak - 1)
            self.score += points
            outcome.matched, outcome.points, outcome.reaction_s = True, points, elapsed
            text = f"+{points} {rnd.target.label} in {elapsed:.1f} s" + (f" (streak {self.streak})" if self.streak > 1 else "")
            return [self._emit("match", t, rnd.number, name, points, text)]
        if any(tg.command == name for tg in TARGETS):
            outcome.mistakes += 1
            self.streak = 0
            return [self._emit("wrong", t, rnd.number, name, text=f"wrong pose: {name}")]
        return []

    def _emit(self, kind: str, t: float, round: int = 0, target: str = "", points: int = 0,
              text: str = "") -> GameEvent:
        ev = GameEvent(kind, t, round, target, points, text)
        self.log.append(ev)
        return ev

    # --- what to show ------------------------------------------------------------------

    @property
    def done(self) -> bool:
        """True once the player has quit."""
        return self.phase == "over"

    def hud(self, t: float | None = None) -> Hud:
        """The HUD's contents at ``t`` (default: the latest time seen)."""
        now = self._now if t is None else t
        target, left = "", 0.0
        if self.phase == "round" and self.started_at is not None:
            rnd = self.rounds[self._current]
            target = rnd.target.label
            left = max(0.0, self.started_at + rnd.end - now)
        elif self.phase == "countdown" and self.started_at is not None:
            left = max(0.0, self.started_at + self.rules.countdown_s - now)
        message = {
            "waiting": 'make a Y (both arms up) to start',
            "countdown": "get ready...",
            "finished": "bow to quit",
            "over": "game over",
        }.get(self.phase, self.log[-1].text if self.log else "")
        if self.phase in ("round", "gap") and self.log:
            message = self.log[-1].text
        return Hud(self.phase, self.score, self.streak, self.best_streak, max(self._current + 1, 0),
                   len(self.rounds), target, left, message)

    def summary(self) -> dict[str, Any]:
        """The game's result as plain data (JSON-ready)."""
        played = [o for r, o in zip(self.rounds, self.outcomes) if r.number <= self._current + 1]
        reactions = [o.reaction_s for o in played if o.reaction_s is not None]
        return {
            "started_on": START if self.started_at is not None else None,
            "ended_on": QUIT if self.phase == "over" else None,
            "score": self.score,
            "rounds_played": len(played),
            "rounds_matched": sum(o.matched for o in played),
            "rounds_missed": sum(not o.matched for o in played),
            "mistakes": sum(o.mistakes for o in played),
            "best_streak": self.best_streak,
            "mean_reaction_s": round(sum(reactions) / len(reactions), 2) if reactions else None,
            "commands": list(self.commands),
        }
