"""Row 6 at the device level (fast, default suite): empty scene, player leaves and re-enters.

An *oracle* pipeline hands the pad the synthetic world's true skeleton while
the player is inside the play volume and an empty fit otherwise (no
rendering), so this checks the pad and the grammar over a leave/return
session: events once each, commands from the true poses, none while nobody
is there. The vision side is test_scenarios.py (slow).
"""

from __future__ import annotations

import time

import numpy as np

import bodypad
from bodypad.capture.memory import MemoryBackend
from bodypad.pipeline.types import FitResult, FrameResult

from .scenes import phases, tiny_frames


def oracle_pipeline(joints: np.ndarray, inside: np.ndarray):
    class Oracle:
        def __init__(self, rig, config, registry, *, interpreter=None):
            self.interpreter = interpreter

        def process(self, fs):
            i = fs.index
            if inside[i]:
                fit = FitResult(tracked=True, joints=joints[i], confidence=np.ones(15), state="tracked")
            else:
                fit = FitResult(tracked=False, joints=np.full((15, 3), np.nan), confidence=np.zeros(15), state="empty")
            pose, events = self.interpreter.update(fit, fs.t, i)
            return FrameResult(index=i, t=fs.t, arrival=fs.arrival, masks=[], hull=None, fit=fit, pose=pose,
                               events=events)

    return Oracle


def test_leave_and_return_events_once_each_and_commands_only_with_a_player():
    from bodypad.synthetic import World

    world = World("man", motion=phases(("arms_down", 1.0), ("ypose", 1.5), ("arms_down", 1.0), ("arms_side", 0.8),
                                       ("arms_down", 1.0), ("bow", 1.5), ("arms_down", 1.5)),
                  size=(64, 48), seed=1, scenario=("empty_start:60", "leave_return"))  # a minute of empty scene
    J = world.truth_joints()
    lo, hi = world.play_volume
    inside = np.all(np.isfinite(J), axis=(1, 2)) & np.all((J[..., :2] >= lo[:2]) & (J[..., :2] <= hi[:2]), axis=(1, 2))
    rig, frames = tiny_frames(world.n_frames)
    with bodypad.open(MemoryBackend(rig, frames, fps=world.fps), pipeline=oracle_pipeline(J, inside)) as pad:
        events = []
        while not pad.ended:
            events.extend(pad.poll())
            time.sleep(0.02)
        events.extend(pad.poll())
    edges = np.flatnonzero(np.diff(inside.astype(int)))
    assert len(edges) == 3  # in, out, in again
    entered = [e.frame for e in events if e.type == "player_entered"]
    left = [e.frame for e in events if e.type == "player_left"]
    assert len(entered) == 2 and len(left) == 1
    assert entered[0] == edges[0] + 1 and entered[1] == edges[2] + 1  # at once: the player is tracked
    assert edges[1] < left[0] <= edges[1] + 1 + 3  # debounced by a few sets
    assert int(60 * world.fps) <= entered[0]  # nothing before the minute of empty scene ends
    commands = [(e.frame, e.name) for e in events if e.type == "command"]
    assert [n for _, n in commands] == ["yes", "exit"]
    assert all(inside[f] for f, _ in commands)
    acquired = [e.frame for e in events if e.type == "tracking_acquired"]
    assert acquired == entered
