"""The synthetic world: a rig, a room, a subject moving through a script or real motion, and its truth.

>>> w = World(subject="man", motion="commands", seconds=3.0)   # doctest: +SKIP
>>> images = w.frame(60)            # list of (480, 640, 3) uint8 BGR, one per camera: no truth
>>> truth = w.truth(60)             # masks, joints, pose … for eval and tests only

The pipeline-facing output (:meth:`World.frame`, the ``synthetic://``
backend) is images only; the truth is a separate channel (:meth:`World.truth`).
World time ``t = i / fps``; an empty-scene phase (default 2 s) comes first,
then the motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bodypad.camera import CameraGroup
from bodypad.errors import BodypadInputError
from bodypad.models.pose import Pose
from bodypad.models.skeleton import JOINT_INDEX
from bodypad.synthetic.actor import Actor
from bodypad.synthetic.motion import Phase
from bodypad.synthetic.render import Renderer
from bodypad.synthetic.rig import PLAY_VOLUME, camera_azimuths, make_rig
from bodypad.synthetic.scenarios import Scenario, parse_scenario
from bodypad.synthetic.scripts import make_script
from bodypad.synthetic.subjects import Subject, get_subject
from bodypad.synthetic.timeline import Timeline

__all__ = ["World", "Truth", "PLAY_VOLUME"]

"""Default carve volume (lo, hi), metres, world: 2.2 × 2.2 m of floor (a tall player's T-pose span),
2.3 m high (a tall player's raised hands)."""


@dataclass(frozen=True)
class Truth:
    """Ground truth of one frame set (never seen by the pipeline).

    ``joints`` (15, 3) metres, world, JOINT_NAMES order (NaN when the player is
    not in the scene); ``radii`` (15,) metres, the true body-part radius at each
    joint; per camera ``player_masks`` (H, W) bool (the visible player),
    ``shadow_masks`` (H, W) bool (floor darkened by the player's shadow by ≥ 8 %),
    ``part_labels`` (H, W) int8 (index into ``PART_NAMES``, −1 background);
    ``pose`` the script's label (None in transitions, with no player, and for
    real motion); ``phase`` the key pose held or ``"a->b"`` in a transition
    (``"empty"`` before the player appears, ``"mocap"`` for real motion);
    ``in_volume`` the player wholly inside the play volume; ``camera_dark``
    per camera; ``events`` what the scenario did at this frame.
    """

    index: int
    t: float
    joints: np.ndarray
    radii: np.ndarray
    player_masks: list
    shadow_masks: list
    part_labels: list
    pose: Pose | None
    phase: str
    in_volume: bool
    player_present: bool
    camera_dark: tuple[bool, ...]
    events: tuple[str, ...]


def _extremes(joints: np.ndarray, subject: Subject) -> np.ndarray:
    """(F, P, 3) points the body reaches beyond its joints: hand tips, head top, toes (approximate)."""
    J = joints
    H = subject.H
    extra = []
    for side in ("left", "right"):
        e, h = J[:, JOINT_INDEX[f"{side}_elbow"]], J[:, JOINT_INDEX[f"{side}_hand"]]
        d = h - e
        d /= np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-9)
        extra.append(h + subject.hand_m * d)
    hd, nk = J[:, JOINT_INDEX["head"]], J[:, JOINT_INDEX["neck"]]
    u = hd - nk
    u /= np.maximum(np.linalg.norm(u, axis=-1, keepdims=True), 1e-9)
    extra.append(hd + 0.065 * H * u)
    return np.concatenate([J, np.stack(extra, axis=1)], axis=1)


class World:
    """The synthetic ground-truth world (see the module docstring and docs/synthetic.md).

    Parameters (keyword-only after ``subject``)
    -------------------------------------------
    subject: ``"woman"`` (1.60 m, long hair), ``"man"`` (1.72 m) or ``"broad_man"`` (1.85 m, loose clothes).
    motion: a built-in script name (``"session"``, ``"poses"``, ``"commands"``, ``"locomotion"``),
        a list of :class:`Phase`, or a path to a motion ``.json`` (CONVENTIONS §4) or ``.bvh`` file.
    cameras: 2–8. size: (width, height) pixels. seed: noise, script variation, flicker phase.
    fps: camera rate. seconds: cut the world (empty start included) to this length.
    scenario: tuple of ``"empty_start[:s]"``, ``"leave_return"``, ``"lighting_step[:t]"``,
        ``"bystander[:t]"``, ``"intruder[:t]"``, ``"camera_dark[:k]"`` (see :mod:`bodypad.synthetic.scenarios`).
    """

    def __init__(self, subject: str | Subject = "man", *, motion: str | list[Phase] | Path = "session",
                 cameras: int = 4, size: tuple[int, int] = (640, 480), seed: int = 0, fps: float = 25.0,
                 seconds: float | None = None, scenario: tuple[str, ...] = ("empty_start",)) -> None:
        if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 1.0 <= fps <= 240.0):
            raise BodypadInputError("fps out of range", field="fps", expected="1..240", got=repr(fps))
        if seconds is not None and not (math.isfinite(seconds) and seconds > 0):
            raise BodypadInputError("seconds must be positive", field="seconds", expected="> 0", got=repr(seconds))
        self.subject = get_subject(subject)
        self.fps = float(fps)
        self.seed = int(seed)
        self.rig = make_rig(cameras, tuple(size))
        self.cameras = CameraGroup.from_rig(self.rig)
        self.play_volume = (PLAY_VOLUME[0].copy(), PLAY_VOLUME[1].copy())
        self.actor = Actor(self.subject)
        self.radii = self.actor.radii()
        self.scenario: Scenario = parse_scenario(scenario)
        az = camera_azimuths(len(self.cameras))
        gaps = np.diff(np.concatenate([az, az[:1] + 2 * math.pi]))
        k = int(np.argmax(gaps))
        self.exit_direction = float(az[k] + gaps[k] / 2)

        empty = self.scenario.empty_s
        if isinstance(motion, (str, Path)) and (isinstance(motion, Path) or motion.endswith((".json", ".bvh"))):
            from bodypad.io.motion import load_motion, prepare_motion

            src_fps, src = load_motion(Path(motion))
            self.motion_joints = prepare_motion(src, src_fps, self.fps, centre=(0.0, 0.0))
            self.timeline = None
            motion_s = len(self.motion_joints) / self.fps
            self.motion_name = Path(motion).stem
            if self.scenario.leave_return:
                raise BodypadInputError("leave_return needs a scripted motion", field="scenario",
                                        expected="a script name or phases", got=str(motion))
        else:
            if isinstance(motion, str):
                phases = make_script(motion, subject=self.subject.name, seed=self.seed)
                self.motion_name = motion
            else:
                phases = list(motion)
                if not phases or not all(isinstance(p, Phase) for p in phases):
                    raise BodypadInputError("motion must be a script name, phases or a motion file",
                                            field="motion", expected="non-empty list[Phase]", got=repr(motion)[:60])
                self.motion_name = "phases"
            if self.scenario.leave_return:
                at = max(1, int(len(phases) * 0.45))
                phases = phases[:at] + [Phase("absent", 3.0, 2.4), Phase("arms_down", 1.0, 2.4)] + phases[at:]
            self.timeline = Timeline(phases, self.subject, exit_direction=self.exit_direction, seed=self.seed,
                                     pace=isinstance(motion, str))
            self.motion_joints = None
            motion_s = self.timeline.duration
        total = empty + motion_s
        if seconds is not None:
            total = min(total, float(seconds))
        self.n_frames = max(1, int(math.floor(total * self.fps + 1e-9)))
        self.duration = self.n_frames / self.fps
        self._precompute()
        self._renderer: Renderer | None = None
        self._cache: tuple[int, object] | None = None

    # --- per-frame state (cheap, precomputed) --------------------------------------------
    def _precompute(self) -> None:
        F = self.n_frames
        empty = self.scenario.empty_s
        J = np.full((F, 15, 3), np.nan)
        phases: list[str] = []
        poses: list[Pose | None] = []
        present = np.zeros(F, bool)
        for i in range(F):
            tau = i / self.fps - empty
            if tau < 0:
                phases.append("empty")
                poses.append(None)
                continue
            if self.timeline is not None:
                name, label, pres = self.timeline.state(tau)
                phases.append(name)
                poses.append(label if pres else None)
                present[i] = pres
                if pres:
                    J[i] = self.timeline.joints(tau)
            else:
                k = min(int(round(tau * self.fps)), len(self.motion_joints) - 1)
                J[i] = self.motion_joints[k]
                phases.append("mocap")
                poses.append(None)
                present[i] = True
        lo, hi = self.play_volume
        ext = _extremes(np.nan_to_num(J), self.subject)
        inside = np.all((ext >= lo) & (ext <= hi), axis=(1, 2))
        # the joints plus the body's girth must be inside too
        inside &= np.all((J - self.radii[None, :, None] >= lo) & (J + self.radii[None, :, None] <= hi), axis=(1, 2))
        self._joints = J
        self._phases = phases
        self._poses = poses
        self._present = present
        self._in_volume = inside & present
        self._scn = self.scenario.compile(self, present=present, in_volume=self._in_volume)

    def truth_joints(self) -> np.ndarray:
        """(F, 15, 3) true joints of every frame, metres, world (NaN where the player is not in the scene)."""
        return self._joints.copy()

    def truth_poses(self) -> list[Pose | None]:
        """The true pose of every frame (None in transitions, with no player, and for real motion)."""
        return list(self._poses)

    def truth_phases(self) -> list[str]:
        """The phase name of every frame."""
        return list(self._phases)

    def truth_present(self) -> np.ndarray:
        """(F,) bool: the player is in the scene (cheap, no rendering)."""
        return self._present.copy()

    def truth_in_volume(self) -> np.ndarray:
        """(F,) bool: the player is wholly inside the play volume (cheap, no rendering)."""
        return self._in_volume.copy()

    def truth_camera_dark(self) -> np.ndarray:
        """(F, C) bool: which cameras are dark in each frame (cheap, no rendering)."""
        return np.array([self._scn.dark(i) for i in range(self.n_frames)], bool).reshape(self.n_frames, -1)

    def intruder_joints(self, i: int) -> np.ndarray | None:
        """(15, 3) true joints of the second person (scenario ``intruder``) at frame ``i``, or None when absent."""
        return self._scn.intruder_joints(self._check(i))

    def truth_events(self) -> list[tuple[str, ...]]:
        """The scenario's events of every frame (cheap, no rendering)."""
        return [self._scn.events(i) for i in range(self.n_frames)]

    # --- rendering ------------------------------------------------------------------------
    @property
    def renderer(self) -> Renderer:
        if self._renderer is None:
            self._renderer = Renderer(list(self.cameras), seed=self.seed)
        return self._renderer

    def _check(self, i: int) -> int:
        if not isinstance(i, (int, np.integer)) or not 0 <= int(i) < self.n_frames:
            raise IndexError(f"frame {i!r} out of range 0..{self.n_frames - 1}")
        return int(i)

    def _render(self, i: int, images: bool):
        i = self._check(i)
        if self._cache is not None and self._cache[0] == i and (not images or self._cache[2]):
            return self._cache[1]
        player = self.actor.geometry(self._joints[i]) if self._present[i] else None
        others = self._scn.others(i)
        rng = np.random.default_rng([self.seed, i, 1])
        out = self.renderer.render(player=player, bystander=others, gains=self._scn.gains(i), rng=rng, images=images)
        self._cache = (i, out, images)
        return out

    def frame(self, i: int) -> list[np.ndarray]:
        """The images of frame set ``i``: one (H, W, 3) uint8 BGR array per camera (no truth).

        The arrays are the caller's: drawing on them changes no later frame.
        """
        return [im.copy() for im in self._render(i, True).images]

    def truth(self, i: int) -> Truth:
        """The truth of frame set ``i`` (draws the masks; no images)."""
        return self._truth(i, self._render(i, False))

    def render(self, i: int) -> tuple[list[np.ndarray], Truth]:
        """(images, truth) of frame set ``i``."""
        out = self._render(i, True)
        return [im.copy() for im in out.images], self._truth(i, out)

    def _truth(self, i: int, out) -> Truth:
        i = self._check(i)
        return Truth(
            index=i, t=i / self.fps, joints=self._joints[i].copy(), radii=self.radii.copy(),
            player_masks=[lab >= 0 for lab in out.labels], shadow_masks=list(out.shadows),
            part_labels=list(out.labels), pose=self._poses[i], phase=self._phases[i],
            in_volume=bool(self._in_volume[i]), player_present=bool(self._present[i]),
            camera_dark=self._scn.dark(i), events=self._scn.events(i),
        )
