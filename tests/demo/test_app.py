"""The demo's game loop over a real pad, with an oracle in place of the vision pipeline.

The pipeline here returns the synthetic actor's true skeleton for each frame
(a perfect tracker), so these tests check the loop, the game's grammar, the
pad's command engine and the view — fast and independent of how well the
vision stages do today. The real pipeline is exercised by test_demo_cli.py.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from bodypad.capture.memory import MemoryBackend
from bodypad.pipeline.types import FitResult, FrameResult
from bodypad.synthetic import World

from bodypad_demo.app import DemoOptions, format_summary, run_demo
from bodypad_demo.game import Rules
from bodypad_demo.player import plan_session, to_phases


def oracle(seed: int = 0, rules: Rules = Rules()):
    """(backend with tiny frames, pipeline factory giving the true joints, plan)."""
    plan = plan_session(rules, seed)
    world = World("man", motion=to_phases(plan), seed=seed)
    joints = world.truth_joints()
    present = [t is not None for t in world.truth_poses()]
    frames = [[np.full((48, 64, 3), 90, np.uint8) for _ in world.rig.cameras] for _ in range(world.n_frames)]
    backend = MemoryBackend(world.rig, frames, fps=world.fps)

    class Oracle:
        def __init__(self, rig, config, registry, *, interpreter=None):
            self.interpreter = interpreter

        def process(self, fs):
            i = fs.index
            ok = bool(np.all(np.isfinite(joints[i]))) and (present[i] or i > 60)
            fit = FitResult(tracked=ok, joints=joints[i] if ok else np.full((15, 3), np.nan),
                            confidence=np.ones(15), state="tracked" if ok else "empty")
            pose, events = self.interpreter.update(fit, fs.t, i)
            return FrameResult(index=i, t=fs.t, arrival=fs.arrival, masks=[None] * len(fs.images), hull=None,
                               fit=fit, pose=pose, events=events)

    return backend, Oracle, plan


def test_a_perfect_tracker_plays_the_game_the_player_meant() -> None:
    backend, pipe, plan = oracle()
    lines: list[str] = []
    result = run_demo(DemoOptions(), backend=backend, pipeline=pipe, on_event=lines.append)
    s = result.summary
    assert s["started_on"] == "yes" and s["ended_on"] == "exit"
    assert s["rounds_played"] == len(plan.behaviour) == Rules().rounds
    assert s["rounds_matched"] == len(plan.behaviour) - 1
    assert s["rounds_missed"] == plan.behaviour.count("miss") == 1
    assert s["mistakes"] == plan.behaviour.count("wrong") >= 1
    assert s["commands"][-1] == "exit" and "yes" in s["commands"]
    assert result.frames > 0 and lines[0].endswith("yes! get ready")
    text = format_summary(result)
    assert "started on : yes" in text and "ended on   : exit" in text and f"score      : {s['score']}" in text


def test_the_video_has_every_frame_until_the_bow(tmp_path: Path) -> None:
    rules = Rules(rounds=2)
    backend, pipe, _ = oracle(rules=rules)
    still = tmp_path / "still.png"
    result = run_demo(DemoOptions(video=tmp_path / "demo.mp4", stills={200: still}, width=320, rules=rules),
                      backend=backend, pipeline=pipe)
    cap = cv2.VideoCapture(str(tmp_path / "demo.mp4"))
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    ok, first = cap.read()
    cap.release()
    assert ok and first.shape == (180, 320, 3)
    quit_event = result.events[-1]
    assert result.summary["ended_on"] == "exit" and quit_event.kind == "quit"
    assert n == round(quit_event.t * 25) + 1  # every frame from the first to the bow's
    img = cv2.imread(str(still))
    assert img is not None and img.shape == (180, 320, 3)


def test_a_source_that_ends_early_ends_the_session_without_exit() -> None:
    backend, pipe, _ = oracle()
    short = MemoryBackend(backend.rig, backend._frames[:400], fps=25.0)
    result = run_demo(DemoOptions(), backend=short, pipeline=pipe)
    assert result.summary["started_on"] == "yes" and result.summary["ended_on"] is None
    assert result.frames == 400
