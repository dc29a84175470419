"""Entry point ``default_grammar`` (group ``bodypad``): registers the ``default`` and ``wave`` grammars."""

from __future__ import annotations

from typing import Callable

import numpy as np

import bodypad
from bodypad.models.config.interpret import InterpretConfig
from bodypad.models.skeleton import JOINT_INDEX
from bodypad.pipeline.grammars import Grammar, History, Observation, PatternGrammar, paper_grammar_spec

__all__ = ["bodypad_register_grammars", "WaveGrammar"]


class WaveGrammar(Grammar):
    """A raised hand swung side to side: fires ``"wave"`` (one per gesture).

    Over the last ``window_s`` seconds of history, with the hand above its
    shoulder the whole time, the hand's sideways position (along the
    shoulders' line, relative to the neck) must reverse direction at least
    ``reversals`` times with swings of at least ``amplitude_m`` metres.
    """

    name = "wave"

    def __init__(self, config: InterpretConfig | None = None, *, window_s: float = 1.5,
                 reversals: int = 3, amplitude_m: float = 0.08, refractory_s: float = 1.5) -> None:
        super().__init__(config)
        self.window_s, self.reversals, self.amplitude_m = window_s, reversals, amplitude_m
        self.refractory_s = refractory_s
        self._last_fire = -float("inf")

    def update(self, obs: Observation, history: History) -> list:
        if obs.joints is None or obs.t - self._last_fire < self.refractory_s:
            return []
        recent = [o for o in history if obs.t - o.t <= self.window_s and o.joints is not None]
        if len(recent) < 5:
            return []
        j = np.stack([o.joints for o in recent])  # (N, 15, 3)
        lat = j[:, JOINT_INDEX["left_shoulder"]] - j[:, JOINT_INDEX["right_shoulder"]]
        lat /= np.maximum(np.linalg.norm(lat, axis=1, keepdims=True), 1e-9)
        for side in ("left", "right"):
            hand, sh = j[:, JOINT_INDEX[f"{side}_hand"]], j[:, JOINT_INDEX[f"{side}_shoulder"]]
            if not np.all(hand[:, 2] > sh[:, 2]):
                continue
            x = np.einsum("ij,ij->i", hand - j[:, JOINT_INDEX["neck"]], lat)
            if _swings(x, self.amplitude_m) >= self.reversals:
                self._last_fire = obs.t
                return [self.fire(obs, "wave", pose=obs.pose)]
        return []

    def reset(self) -> None:
        self._last_fire = -float("inf")


def _swings(x: np.ndarray, amplitude: float) -> int:
    """Direction reversals of a 1-D signal, counting only swings of at least ``amplitude``."""
    count, anchor, direction = 0, float(x[0]), 0
    for v in x[1:]:
        d = float(v) - anchor
        if direction >= 0 and d <= -amplitude:
            count += direction > 0
            direction, anchor = -1, float(v)
        elif direction <= 0 and d >= amplitude:
            count += direction < 0
            direction, anchor = 1, float(v)
        elif (direction > 0 and v > anchor) or (direction < 0 and v < anchor):
            anchor = float(v)  # follow the swing to its extreme
    return count


@bodypad.hookimpl
def bodypad_register_grammars(register: Callable[..., None]) -> None:
    register("default", lambda config=None: PatternGrammar(paper_grammar_spec(), config))
    register("wave", lambda config=None: WaveGrammar(config))
