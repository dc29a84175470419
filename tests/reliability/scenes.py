"""Scenario runs for the reliability tests: a synthetic world played through a real pad.

One run = a :class:`bodypad.synthetic.World` with scenarios, rendered once,
played in lock-step through ``bodypad.open(MemoryBackend(...))`` and the full
pipeline (real segmentation, carving, fitting, grammar). Images can be
withheld (``None``) for a camera over a frame range to simulate a camera that
stops delivering. The result keeps every event and the per-frame truth, so
each test asserts on the segment it is about.

Worlds are small (240×180 images, 30 mm voxels, 4 cameras) to keep the
default suite fast; results are cached per process.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

import bodypad
from bodypad.capture.memory import MemoryBackend

SIZE = (240, 180)
VOXEL_M = 0.03


@dataclass
class Run:
    """What a pad said about a world, beside what the world was."""

    events: list[Any]
    fps: float
    n_frames: int
    present: np.ndarray  # (F,) bool: a player is in the scene
    in_volume: np.ndarray  # (F,) bool: wholly inside the play volume
    poses: list[Any]  # true Pose | None per frame
    truth_events: list[tuple[str, ...]]
    tracking: list[str]  # pad.state.tracking after each frame (sampled by an observer)
    camera_names: list[str]
    pelvis: np.ndarray | None = None  # (F, 3) fitted pelvis after each frame (NaN when not tracked), metres
    truth_pelvis: np.ndarray | None = None  # (F, 3) the player's true pelvis (NaN when absent)
    other_pelvis: np.ndarray | None = None  # (F, 3) the intruder's true pelvis (NaN when not in the scene)

    def of(self, kind: str, *, name: str | None = None) -> list[Any]:
        return [e for e in self.events if e.type == kind and (name is None or getattr(e, "name", None) == name
                                                             or getattr(e, "camera", None) == name)]

    def truth_frame(self, label: str) -> int:
        """First frame whose truth events include ``label``."""
        for i, evs in enumerate(self.truth_events):
            if label in evs:
                return i
        raise KeyError(label)

    def commanded(self, i: int) -> bool:
        """True pose at frame ``i`` is a commanded one (Y-pose or bow)."""
        from bodypad.models.pose import BOW, Y_POSE

        p = self.poses[i]
        return p is not None and (p == Y_POSE or p == BOW)


class _Recorder:
    """An observer plugin: records pad.state.tracking after each frame (hook bodypad_on_frame)."""

    def __init__(self) -> None:
        self.tracking: list[str] = []
        self.pelvis: list[np.ndarray] = []

    @bodypad.hookimpl
    def bodypad_on_frame(self, pad: Any, result: Any) -> None:
        from bodypad.models.skeleton import JOINT_INDEX

        fit = result.fit
        self.tracking.append(str(getattr(fit, "state", "empty")) if fit is not None else "empty")
        tracked = fit is not None and fit.tracked
        self.pelvis.append(np.asarray(fit.joints)[JOINT_INDEX["pelvis"]] if tracked else np.full(3, np.nan))


def play(world: Any, *, missing: tuple[int, int, int] | None = None, config: dict | None = None) -> Run:
    """Render ``world``, withhold camera ``c`` for frames ``[a, b)`` when ``missing=(c, a, b)``, run a pad."""
    from bodypad.models.skeleton import JOINT_INDEX

    frames, present, in_volume, poses, tev, tpel, opel = [], [], [], [], [], [], []
    for i in range(world.n_frames):
        images, truth = world.render(i)
        tpel.append(truth.joints[JOINT_INDEX["pelvis"]])
        other = world.intruder_joints(i)
        opel.append(other[JOINT_INDEX["pelvis"]] if other is not None else np.full(3, np.nan))
        images = list(images)
        if missing is not None and missing[1] <= i < missing[2]:
            images[missing[0]] = None
        frames.append(images)
        present.append(truth.player_present)
        in_volume.append(truth.in_volume)
        poses.append(truth.pose)
        tev.append(tuple(truth.events))
    rec = _Recorder()
    cfg = {"carve": {"voxel_m": VOXEL_M}, **(config or {})}
    events: list[Any] = []
    with bodypad.open(MemoryBackend(world.rig, frames, fps=world.fps), config=cfg, plugins=[rec]) as pad:
        while True:
            ev = pad.wait(timeout=5.0)
            if ev is None:
                if pad.ended:
                    events.extend(pad.poll())
                    break
                continue
            events.append(ev)
        assert pad.state.frames_processed == world.n_frames
    return Run(events=events, fps=world.fps, n_frames=world.n_frames, present=np.array(present),
               in_volume=np.array(in_volume), poses=poses, truth_events=tev, tracking=rec.tracking,
               camera_names=list(world.rig.names), pelvis=np.array(rec.pelvis), truth_pelvis=np.array(tpel),
               other_pelvis=np.array(opel))


def phases(*spec: tuple[str, float]) -> list[Any]:
    from bodypad.synthetic.motion import Phase

    return [Phase(name, hold) for name, hold in spec]


@functools.lru_cache(maxsize=None)
def leave_return_run() -> Run:
    """Empty start, a Y-pose, the player walks out and back (leave_return), a bow; cam 2 drops out for 2 s."""
    from bodypad.synthetic import World

    world = World("man", motion=phases(("arms_down", 1.0), ("ypose", 1.5), ("arms_down", 1.0), ("arms_side", 0.8),
                                       ("arms_down", 1.0), ("bow", 1.5), ("arms_down", 1.5)),
                  size=SIZE, seed=1, scenario=("empty_start:2", "leave_return"))
    # the camera drops out while the player holds the final pose after the bow, then comes back
    last_in = int(np.flatnonzero([world.truth(i).in_volume for i in range(world.n_frames)])[-1])
    a = last_in - int(2.4 * world.fps)
    return play(world, missing=(2, a, a + int(1.6 * world.fps)))


@functools.lru_cache(maxsize=None)
def bystander_lighting_run() -> Run:
    """A player holding still, a bystander walking through the edge of the view, then a sudden light drop."""
    from bodypad.synthetic import World

    world = World("woman", motion=phases(("arms_down", 1.0), ("arms_side", 2.0), ("arms_down", 8.0),
                                         ("ypose", 1.5), ("arms_down", 1.0)),
                  size=SIZE, seed=2, scenario=("empty_start:2", "bystander:3.5", "lighting_step:9"))
    return play(world)


@functools.lru_cache(maxsize=None)
def intruder_run() -> Run:
    """A player standing in the middle while a second person walks through the play volume, then a Y-pose."""
    from bodypad.synthetic import World

    world = World("man", motion=phases(("arms_down", 1.0), ("arms_side", 1.5), ("arms_down", 6.0),
                                       ("ypose", 1.5), ("arms_down", 1.0)),
                  size=SIZE, seed=3, scenario=("empty_start:2", "intruder:3.5"))
    return play(world)


def null_pipeline(*, delay_s: float = 0.0):
    """A ``pipeline=`` factory for bodypad.open that tracks nobody (no images looked at) but runs the grammars.

    For the device-level cases (plugins, queues, threads) where what matters is
    the pad, not vision; ``delay_s`` makes each frame that slow.
    """
    import time

    from bodypad.pipeline.types import FitResult, FrameResult

    class NullPipeline:
        def __init__(self, rig, config, registry, *, interpreter=None):
            self.interpreter = interpreter

        def process(self, fs):
            if delay_s:
                time.sleep(delay_s)
            fit = FitResult(tracked=False, joints=np.full((15, 3), np.nan), confidence=np.zeros(15), state="empty")
            pose, events = self.interpreter.update(fit, fs.t, fs.index)
            return FrameResult(index=fs.index, t=fs.t, arrival=fs.arrival, masks=[], hull=None, fit=fit, pose=pose,
                               events=events)

    return NullPipeline


def tiny_frames(n: int, cameras: int = 2) -> tuple[Any, list[list[np.ndarray]]]:
    """A small synthetic rig (64×48) and ``n`` frame sets sharing one image per camera."""
    from bodypad.synthetic.rig import make_rig

    rig = make_rig(cameras, (64, 48))
    img = [np.full((48, 64, 3), 90 + c, np.uint8) for c in range(cameras)]
    return rig, [img] * n


def bodypad_threads() -> list[str]:
    import threading

    return sorted(t.name for t in threading.enumerate() if t.name.startswith("bodypad"))


def wait_no_bodypad_threads(timeout_s: float = 30.0) -> list[str]:
    """Wait (generously) until no bodypad thread is alive; return the ones still alive."""
    import time

    deadline = time.monotonic() + timeout_s
    while bodypad_threads() and time.monotonic() < deadline:
        time.sleep(0.05)
    return bodypad_threads()
