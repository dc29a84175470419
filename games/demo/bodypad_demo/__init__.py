""""Pose Says": bodypad's demo game.

Make a Y (both arms up) to start; the game calls target poses against a
clock — T-pose, one arm up, a knee up, a leg out, both arms up — and scores
each match, with a bonus for speed and for a streak; bow to quit.

The game uses only bodypad's public API: it registers its own grammar
(:mod:`bodypad_demo.grammar`) and reads commands from a pad. Its rules are a
pure state machine (:mod:`bodypad_demo.game`); :mod:`bodypad_demo.player`
scripts a synthetic player for ``bodypad demo``; :mod:`bodypad_demo.app`
runs a session.
"""

from bodypad_demo.game import GameEvent, PoseSays, Rules, schedule
from bodypad_demo.targets import TARGETS, Target

__all__ = ["PoseSays", "Rules", "GameEvent", "schedule", "TARGETS", "Target"]
