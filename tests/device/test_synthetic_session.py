"""Acceptance: a scripted session played through ``bodypad.open("synthetic://…")`` says "yes" then "exit".

The pad sees only the rendered images (the synthetic backend); the commands
come from the whole pipeline (silhouettes → hull → fitted skeleton → pose →
grammar). The world's truth is read beside it, only to know when each
command's pose really began.
"""

from __future__ import annotations

import numpy as np

import bodypad
from bodypad.harness.command_metrics import MATCH_SLACK_S, true_commands
from bodypad.synthetic import World

# the "commands" script for seed 0: T-pose, rest, a Y-pose, rest, a bow (then more, cut at 12 s)
URI = "synthetic://?subject=man&motion=commands&seed=0&seconds=12"


def test_a_scripted_session_says_yes_then_exit_on_time():
    world = World("man", motion="commands", seed=0, seconds=12.0)
    truth = true_commands(world.truth_poses(), np.arange(world.n_frames) / world.fps)
    assert [c.name for c in truth] == ["yes", "exit"]

    with bodypad.open(URI) as pad:
        hold = pad.config.interpret.hold_s
        fired = [ev for ev in pad if isinstance(ev, bodypad.CommandEvent)]
        assert pad.state.frames_processed == world.n_frames  # lock-step: nothing dropped

    assert [ev.name for ev in fired] == ["yes", "exit"]
    for ev, tc in zip(fired, truth):
        assert tc.onset <= ev.t <= tc.onset + hold + MATCH_SLACK_S, (ev, tc)
        assert ev.grammar == "default" and ev.pose == (bodypad.Y_POSE if ev.name == "yes" else bodypad.BOW)
