"""Grammars: pose (and skeleton history) → commands.

Two kinds, one interface (:class:`Grammar`):

- **declarative** — a grammar file (TOML/JSON, :class:`bodypad.models.grammar.GrammarSpec`)
  loaded by :func:`load_grammar` into a :class:`PatternGrammar`: a command
  fires when its pose pattern has held for ``hold_s``, then not again until
  the pattern is left (and ``cooldown_s`` has passed). Data, never executed.
- **code** — a :class:`Grammar` subclass registered by a plugin through
  ``bodypad_register_grammars``, for what the 5-tuple cannot say (waving,
  jumping) from the skeleton :class:`History`.

:class:`CallbackGrammar` is the test double (and the quickest code grammar):
it wraps a function and records what it saw.
"""

from __future__ import annotations

import abc
import logging
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from bodypad.errors import GrammarError
from bodypad.models.base import validate_model
from bodypad.models.config.interpret import InterpretConfig
from bodypad.models.events import BaseEvent, CommandEvent, PluginDisabledEvent
from bodypad.models.grammar import CommandRule, GrammarSpec, PosePattern
from bodypad.models.pose import BOW, Y_POSE, Pose

__all__ = [
    "Observation", "History", "Grammar", "PatternGrammar", "CallbackGrammar", "CommandEngine",
    "load_grammar", "load_grammar_spec", "paper_grammar_spec", "resolve_grammars", "GrammarSource", "EPS_S",
]

log = logging.getLogger(__name__)

EPS_S = 1e-6
"""Tolerance on hold/cooldown comparisons, seconds (frame times are sums of floats)."""


@dataclass(frozen=True)
class Observation:
    """What a grammar sees of one frame.

    ``joints``: (15, 3) float64 metres, world, JOINT_NAMES order, or ``None``
    when not tracked; ``pose``: the classified pose or ``None``.
    """

    frame: int
    t: float
    tracked: bool
    joints: np.ndarray | None
    pose: Pose | None


class History:
    """The last ``seconds`` of observations, oldest first (shared by all grammars of a pad)."""

    def __init__(self, seconds: float = 3.0) -> None:
        self.seconds = float(seconds)
        self._obs: deque[Observation] = deque()

    def append(self, obs: Observation) -> None:
        self._obs.append(obs)
        while self._obs and obs.t - self._obs[0].t > self.seconds + EPS_S:
            self._obs.popleft()

    def clear(self) -> None:
        self._obs.clear()

    def __len__(self) -> int:
        return len(self._obs)

    def __iter__(self):
        return iter(self._obs)

    def __getitem__(self, i: int) -> Observation:
        return self._obs[i]

    def times(self) -> np.ndarray:
        """(N,) float64 seconds."""
        return np.array([o.t for o in self._obs], dtype=np.float64)

    def joints(self) -> np.ndarray:
        """(N, 15, 3) float64 metres, world; NaN rows where not tracked."""
        out = np.full((len(self._obs), 15, 3), np.nan)
        for i, o in enumerate(self._obs):
            if o.joints is not None:
                out[i] = o.joints
        return out

    def poses(self) -> list[Pose | None]:
        return [o.pose for o in self._obs]


class Grammar(abc.ABC):
    """Base class of code grammars. Subclass, set :attr:`name`, implement :meth:`update`.

    One grammar object serves one pad; a plugin registers a factory
    ``factory(config: InterpretConfig) -> Grammar`` so every pad gets a fresh one.
    """

    name: str = "grammar"

    def __init__(self, config: InterpretConfig | None = None) -> None:
        self.config = config or InterpretConfig()

    @abc.abstractmethod
    def update(self, obs: Observation, history: History) -> Iterable[CommandEvent]:
        """Called once per frame (``history`` already holds ``obs`` as its last item).

        :return: the commands fired in this frame (use :meth:`fire` to make them).
        """

    def reset(self) -> None:
        """Forget everything (called when tracking restarts)."""

    def fire(self, obs: Observation, name: str, *, confidence: float = 1.0, pose: Pose | None = None) -> CommandEvent:
        """A :class:`CommandEvent` for ``obs``'s frame, naming this grammar."""
        return CommandEvent(t=obs.t, frame=obs.frame, name=name, confidence=confidence, pose=pose, grammar=self.name)


class _RuleState:
    __slots__ = ("since", "miss_start", "latched", "last_fire")

    def __init__(self) -> None:
        self.since: float | None = None  # time the current hold began
        self.miss_start: float | None = None  # first frame of the current run of non-matching frames
        self.latched = False  # fired during this hold; wait for the pattern to be left
        self.last_fire = -float("inf")


class PatternGrammar(Grammar):
    """A declarative grammar: pose patterns that must hold for a time.

    A rule fires at the first frame where its pattern has held for ``hold_s``
    (measured from the first frame it held), then not again until the
    pattern has been left for at least ``release_s``, and not within
    ``cooldown_s`` of its last firing. Leaving the pattern for at most
    ``gap_s`` does not break a hold (a dropped or misread frame); a longer
    absence — or a frame without a pose beyond the gap — does.
    """

    def __init__(self, spec: GrammarSpec, config: InterpretConfig | None = None) -> None:
        super().__init__(config)
        self.spec = spec
        self.name = spec.name
        c = self.config
        self._rules: list[tuple[CommandRule, float, float, float]] = [
            (r, c.hold_s if r.hold_s is None else r.hold_s,
             c.cooldown_s if r.cooldown_s is None else r.cooldown_s,
             c.release_s if r.release_s is None else r.release_s)
            for r in spec.commands
        ]
        self._state = [_RuleState() for _ in self._rules]

    def update(self, obs: Observation, history: History | None = None) -> list[CommandEvent]:
        out = []
        gap = self.config.gap_s
        t = obs.t
        for (rule, hold, cooldown, release), st in zip(self._rules, self._state):
            if not rule.pattern.matches(obs.pose):
                if st.miss_start is None:
                    st.miss_start = t
                continue
            if st.miss_start is not None:  # back after an absence of t - miss_start
                absent = t - st.miss_start
                if absent > gap + EPS_S:
                    st.since = None
                if absent >= max(release, gap) - EPS_S:
                    st.latched = False
                st.miss_start = None
            if st.since is None:
                st.since = t
            if not st.latched and t - st.since >= hold - EPS_S and t - st.last_fire >= cooldown - EPS_S:
                st.latched, st.last_fire = True, t
                out.append(self.fire(obs, rule.name, pose=obs.pose))
        return out

    def onsets(self) -> dict[str, float | None]:
        """Per command, the time its current hold began (``None`` if its pattern does not hold now)."""
        return {r.name: (st.since if st.miss_start is None else None) for (r, *_), st in zip(self._rules, self._state)}

    def reset(self) -> None:
        self._state = [_RuleState() for _ in self._rules]


class CallbackGrammar(Grammar):
    """A grammar from a function; also the test double of :class:`Grammar`.

    ``fn(obs, history)`` returns command names (str), :class:`CommandEvent`s
    or ``None``. Every observation is recorded in :attr:`seen`.

    >>> g = CallbackGrammar(lambda obs, h: ["jump"] if obs.frame == 3 else None, name="test")
    """

    def __init__(self, fn: Callable[[Observation, History], Any], *, name: str = "callback",
                 config: InterpretConfig | None = None) -> None:
        super().__init__(config)
        self.fn = fn
        self.name = name
        self.seen: list[Observation] = []

    def update(self, obs: Observation, history: History) -> list[CommandEvent]:
        self.seen.append(obs)
        got = self.fn(obs, history)
        if got is None:
            return []
        if isinstance(got, (str, CommandEvent)):
            got = [got]
        return [g if isinstance(g, CommandEvent) else self.fire(obs, g, pose=obs.pose) for g in got]

    def reset(self) -> None:
        self.seen.clear()


class CommandEngine:
    """Runs a pad's grammars each frame, sharing one :class:`History`.

    A grammar that raises is disabled and reported once with a
    :class:`PluginDisabledEvent` naming it; the others keep running.
    """

    def __init__(self, grammars: Sequence[Grammar], *, history_s: float = 3.0) -> None:
        self.grammars = list(grammars)
        self.history = History(history_s)
        self.disabled: dict[str, str] = {}

    def step(self, obs: Observation) -> list[BaseEvent]:
        self.history.append(obs)
        out: list[BaseEvent] = []
        for g in list(self.grammars):
            try:
                fired = list(g.update(obs, self.history) or ())
                for ev in fired:
                    if not isinstance(ev, CommandEvent):
                        raise TypeError(f"update() must return CommandEvents, got {type(ev).__name__}")
            except Exception as exc:  # isolate a misbehaving code grammar
                log.warning("grammar %r raised and is disabled: %s: %s", g.name, type(exc).__name__, exc)
                self.grammars.remove(g)
                self.disabled[g.name] = f"{type(exc).__name__}: {exc}"
                out.append(PluginDisabledEvent(t=obs.t, frame=obs.frame, plugin=g.name,
                                               hook="Grammar.update", error=self.disabled[g.name]))
                continue
            out.extend(fired)
        return out

    def reset(self) -> None:
        self.history.clear()
        for g in self.grammars:
            g.reset()


def paper_grammar_spec() -> GrammarSpec:
    """The paper's grammar (METHOD §6): Y-pose → ``"yes"``, bow → ``"exit"``."""
    return GrammarSpec(
        name="default",
        description="The paper's table: Y-pose means yes, a bow means exit.",
        commands=[
            CommandRule(name="yes", pattern=PosePattern.of(Y_POSE), description="Y-pose: legs down, arms up, torso up."),
            CommandRule(name="exit", pattern=PosePattern.of(BOW), description="Bow: legs down, arms down, torso forward."),
        ],
    )


def load_grammar_spec(source: "str | Path | dict[str, Any] | GrammarSpec") -> GrammarSpec:
    """Validate a grammar file (TOML, or JSON by suffix), a dict or a spec; raises :class:`GrammarError`."""
    if isinstance(source, GrammarSpec):
        return source
    if isinstance(source, dict):
        return validate_model(GrammarSpec, source, error=GrammarError)
    from bodypad.models.config import parse_data_file

    path = Path(source)
    if path.suffix.lower() not in (".toml", ".json"):
        raise GrammarError("a grammar file must be TOML or JSON", file=path, expected=".toml or .json", got=path.suffix or "no suffix")
    return validate_model(GrammarSpec, parse_data_file(path, GrammarError), file=path, error=GrammarError)


def load_grammar(source: "str | Path | dict[str, Any] | GrammarSpec", *,
                 config: InterpretConfig | None = None) -> PatternGrammar:
    """A ready :class:`PatternGrammar` from a grammar file path, a dict or a :class:`GrammarSpec`.

    Raises :class:`bodypad.GrammarError` naming the file, the field, what was
    expected and what came.
    """
    return PatternGrammar(load_grammar_spec(source), config)


GrammarSource = "str | Path | dict[str, Any] | GrammarSpec | Grammar"


def resolve_grammars(grammar: Any, *, registry: Any = None, config: InterpretConfig | None = None) -> list[Grammar]:
    """Grammar objects for one pad from what a game passed to ``bodypad.open(grammar=...)``.

    ``grammar`` may be ``None`` (``config.grammar``, by default the registered
    ``"default"``), a registered grammar name, a grammar file path, a dict or
    :class:`GrammarSpec`, a :class:`Grammar` object, or a list of these.
    """
    cfg = config or InterpretConfig()
    if grammar is None:
        grammar = cfg.grammar
    if isinstance(grammar, (list, tuple)):
        out: list[Grammar] = []
        for g in grammar:
            out.extend(resolve_grammars(g, registry=registry, config=cfg))
        names = [g.name for g in out]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise GrammarError("two grammars share a name", field="grammar", expected="distinct names", got=", ".join(dup))
        return out
    if isinstance(grammar, Grammar):
        return [grammar]
    if isinstance(grammar, (dict, GrammarSpec)):
        return [load_grammar(grammar, config=cfg)]
    if isinstance(grammar, (str, Path)):
        text = str(grammar)
        if registry is not None and text in registry.grammars:
            g = registry.grammar(text)(cfg)
            if not isinstance(g, Grammar):
                raise GrammarError(f"grammar {text!r} from plugin {registry.grammars[text][1]!r} is not a Grammar",
                                   field="grammar", expected="a bodypad Grammar", got=type(g).__name__)
            return [g]
        if Path(text).suffix.lower() in (".toml", ".json") or Path(text).exists():
            return [load_grammar(Path(text), config=cfg)]
        known = ", ".join(sorted(registry.grammars)) if registry is not None else "none (no registry)"
        raise GrammarError(f"no grammar named {text!r}", field="grammar",
                           expected=f"a registered grammar ({known}) or a .toml/.json file", got=text)
    raise GrammarError("cannot make a grammar from this", field="grammar",
                       expected="name, file path, dict, GrammarSpec or Grammar", got=type(grammar).__name__)
