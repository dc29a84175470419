"""Scenarios: what happens in the world besides the player's motion.

Selected by ``World(scenario=(...))``, each entry ``"name"`` or ``"name:value"``:

- ``empty_start[:s]`` — the scene is empty for the first ``s`` seconds
  (default 2.0) so a background model can learn; without it the player is
  there from frame 0.
- ``leave_return`` — about 45 % into the script the player walks out of the
  play area (away through the widest gap between cameras), is gone for 3 s,
  and walks back.
- ``lighting_step[:t]`` — at ``t`` seconds (default: half-way) the room's
  light drops suddenly to 72 % and stays there.
- ``bystander[:t]`` — from ``t`` seconds (default: 30 % in) a second person
  walks for 4.5 s through the edge of the view, 2 m from the centre, outside
  the play volume (not in the player masks).
- ``camera_dark[:k]`` — camera ``k`` (0-based, default 1) goes dark (lens
  covered: 4 % of the light) for 3 s from 65 % in.
- ``intruder[:t]`` — from ``t`` seconds (default: 40 % in) a second person
  walks *through the play volume* for 5 s, along a straight line 0.75 m from
  the centre (on the side away from the exit), entering and leaving through
  the volume's walls; not in the player masks. ``Truth`` events
  ``intruder_entered`` / ``intruder_left`` mark the frames their body is
  wholly inside the volume (they overlap the player's view, never the player).

Every frame also has the slow illumination flicker: gain 1 + 0.055·sin(2πt /
4.3 s + φ_seed). Events (in ``Truth.events``, on the frame where they happen):
``player_appeared``, ``player_disappeared``, ``player_entered_volume``,
``player_left_volume``, ``lighting_step``, ``bystander_entered``,
``bystander_left``, ``intruder_appeared``, ``intruder_entered``,
``intruder_left``, ``intruder_disappeared``, ``camera_dark:<name>``,
``camera_restored:<name>``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from bodypad.errors import BodypadInputError
from bodypad.synthetic.actor import Actor, ActorGeometry
from bodypad.synthetic.motion import P, forward_kinematics, key_pose_params
from bodypad.synthetic.subjects import get_subject
from bodypad.synthetic.timeline import add_gait

if TYPE_CHECKING:
    from bodypad.synthetic.world import World

__all__ = ["Scenario", "parse_scenario", "SCENARIO_NAMES", "FLICKER_AMPLITUDE", "LIGHTING_STEP_FACTOR",
           "DARK_FACTOR"]

SCENARIO_NAMES: tuple[str, ...] = ("empty_start", "leave_return", "lighting_step", "bystander", "camera_dark",
                                   "intruder")
FLICKER_AMPLITUDE = 0.055
FLICKER_PERIOD_S = 4.3
LIGHTING_STEP_FACTOR = 0.72
DARK_FACTOR = 0.04
DARK_S = 3.0
BYSTANDER_S = 4.5
INTRUDER_S = 5.0
INTRUDER_OFFSET_M = 0.75
"""The intruder's path passes this far from the centre of the play volume, metres."""
INTRUDER_PATH_M = 3.4
"""Length of the intruder's straight walk (it starts and ends outside the 2.2 m volume), metres."""


@dataclass(frozen=True)
class Scenario:
    """Parsed scenario options (times in world seconds; None = default chosen from the world's length)."""

    empty_s: float = 0.0
    leave_return: bool = False
    lighting_step_t: float | None = None
    lighting_step: bool = False
    bystander: bool = False
    bystander_t: float | None = None
    camera_dark: bool = False
    dark_camera: int = 1
    intruder: bool = False
    intruder_t: float | None = None

    def compile(self, world: "World", *, present: np.ndarray, in_volume: np.ndarray) -> "ScenarioTrack":
        return ScenarioTrack(self, world, present, in_volume)


def _num(name: str, raw: str) -> float:
    try:
        v = float(raw)
    except ValueError:
        raise BodypadInputError(f"scenario {name!r} takes a number", field="scenario", expected=f"{name}:<number>",
                                got=f"{name}:{raw}") from None
    if not math.isfinite(v) or v < 0:
        raise BodypadInputError(f"scenario {name!r} takes a number ≥ 0", field="scenario", expected="≥ 0", got=raw)
    return v


def parse_scenario(items: tuple[str, ...] | list[str] | str) -> Scenario:
    """Parse ``("empty_start:2", "bystander", …)`` into a :class:`Scenario` (unknown names are input errors)."""
    if isinstance(items, str):
        items = tuple(s for s in items.split(",") if s)
    kw: dict[str, Any] = {}
    for item in items:
        name, _, raw = str(item).strip().partition(":")
        if name not in SCENARIO_NAMES:
            raise BodypadInputError(f"unknown scenario {name!r}", field="scenario",
                                    expected=" | ".join(SCENARIO_NAMES), got=repr(item))
        if name == "empty_start":
            kw["empty_s"] = _num(name, raw) if raw else 2.0
        elif name == "leave_return":
            kw["leave_return"] = True
        elif name == "lighting_step":
            kw["lighting_step"] = True
            kw["lighting_step_t"] = _num(name, raw) if raw else None
        elif name == "bystander":
            kw["bystander"] = True
            kw["bystander_t"] = _num(name, raw) if raw else None
        elif name == "intruder":
            kw["intruder"] = True
            kw["intruder_t"] = _num(name, raw) if raw else None
        elif name == "camera_dark":
            kw["camera_dark"] = True
            kw["dark_camera"] = int(_num(name, raw)) if raw else 1
    return Scenario(**kw)


class ScenarioTrack:
    """The scenario laid out over a world's frames: gains, dark cameras, bystander, events."""

    def __init__(self, sc: Scenario, world: "World", present: np.ndarray, in_volume: np.ndarray) -> None:
        self.sc = sc
        self.fps = world.fps
        F = world.n_frames
        T = world.duration
        names = world.cameras.names
        C = len(names)
        t = np.arange(F) / self.fps
        phi = float(np.random.default_rng([world.seed, 5]).uniform(0, 2 * math.pi))
        gain = 1.0 + FLICKER_AMPLITUDE * np.sin(2 * math.pi * t / FLICKER_PERIOD_S + phi)
        step_t = sc.lighting_step_t if sc.lighting_step_t is not None else 0.5 * T
        stepped = (t >= step_t) if sc.lighting_step else np.zeros(F, bool)
        gain = gain * np.where(stepped, LIGHTING_STEP_FACTOR, 1.0)
        self._gain = np.repeat(gain[:, None], C, axis=1)
        self._dark = np.zeros((F, C), bool)
        if sc.camera_dark:
            if not 0 <= sc.dark_camera < C:
                raise BodypadInputError("camera_dark names a camera the rig lacks", field="scenario",
                                        expected=f"0..{C - 1}", got=str(sc.dark_camera))
            t0 = 0.65 * T
            self._dark[(t >= t0) & (t < t0 + DARK_S), sc.dark_camera] = True
            self._gain[self._dark] *= DARK_FACTOR
        # the bystander walks along a chord 2 m from the centre, across the gap opposite the exit
        self._by_joints: dict[int, np.ndarray] = {}
        self._by_actor: Actor | None = None
        by_on = np.zeros(F, bool)
        if sc.bystander:
            subj = get_subject("man")
            self._by_actor = Actor(subj, colours={"top": (40, 40, 165), "bottom": (35, 35, 35), "hair": (20, 30, 60)})
            t0 = sc.bystander_t if sc.bystander_t is not None else 0.3 * T
            az = world.exit_direction + math.pi * 0.55
            mid = 2.0 * np.array([math.cos(az), math.sin(az)])
            along = np.array([-math.sin(az), math.cos(az)])
            for i in np.flatnonzero((t >= t0) & (t < t0 + BYSTANDER_S)):
                s = (t[i] - t0) / BYSTANDER_S
                q = key_pose_params("arms_down")
                q[P["root_x"]], q[P["root_y"]] = mid + (s - 0.5) * 3.2 * along
                q[P["yaw"]] = math.atan2(along[1], along[0])
                q = add_gait(q, 2 * math.pi * (t[i] - t0) / 1.05, 1.0)
                self._by_joints[int(i)] = forward_kinematics(q, subj)
                by_on[i] = True
        self._in_joints: dict[int, np.ndarray] = {}
        self._in_actor: Actor | None = None
        in_on = np.zeros(F, bool)
        in_inside = np.zeros(F, bool)
        if sc.intruder:
            subj = get_subject("broad_man" if world.subject.name != "broad_man" else "man")
            self._in_actor = Actor(subj, colours={"top": (60, 130, 60), "bottom": (90, 60, 40), "hair": (30, 30, 30)})
            t0 = sc.intruder_t if sc.intruder_t is not None else 0.4 * T
            az = world.exit_direction + math.pi
            mid = INTRUDER_OFFSET_M * np.array([math.cos(az), math.sin(az)])
            along = np.array([-math.sin(az), math.cos(az)])
            lo, hi = world.play_volume
            radii = self._in_actor.radii()
            for i in np.flatnonzero((t >= t0) & (t < t0 + INTRUDER_S)):
                s = (t[i] - t0) / INTRUDER_S
                q = key_pose_params("arms_down")
                q[P["root_x"]], q[P["root_y"]] = mid + (s - 0.5) * INTRUDER_PATH_M * along
                q[P["yaw"]] = math.atan2(along[1], along[0])
                q = add_gait(q, 2 * math.pi * (t[i] - t0) / 1.05, 1.0)
                j = forward_kinematics(q, subj)
                self._in_joints[int(i)] = j
                in_on[i] = True
                in_inside[i] = bool(np.all(j[:, :2] - radii[:, None] >= lo[:2]) and np.all(j[:, :2] + radii[:, None] <= hi[:2]))
        ev: list[list[str]] = [[] for _ in range(F)]

        def edges(flags: np.ndarray, on: str, off: str, start_value: bool = False) -> None:
            prev = start_value
            for i, f in enumerate(flags):
                if f and not prev:
                    ev[i].append(on)
                elif prev and not f:
                    ev[i].append(off)
                prev = bool(f)

        edges(present, "player_appeared", "player_disappeared")
        edges(in_volume, "player_entered_volume", "player_left_volume")
        edges(by_on, "bystander_entered", "bystander_left")
        edges(in_on, "intruder_appeared", "intruder_disappeared")
        edges(in_inside, "intruder_entered", "intruder_left")
        if sc.lighting_step:
            edges(stepped, "lighting_step", "lighting_step_end")
        for c in range(C):
            edges(self._dark[:, c], f"camera_dark:{names[c]}", f"camera_restored:{names[c]}")
        self._events = [tuple(e) for e in ev]

    def gains(self, i: int) -> list[float]:
        return self._gain[i].tolist()

    def dark(self, i: int) -> tuple[bool, ...]:
        return tuple(bool(x) for x in self._dark[i])

    def events(self, i: int) -> tuple[str, ...]:
        return self._events[i]

    def bystander_geometry(self, i: int) -> ActorGeometry | None:
        j = self._by_joints.get(i)
        if j is None or self._by_actor is None:
            return None
        return self._by_actor.geometry(j)

    def others(self, i: int) -> list[ActorGeometry]:
        """Everyone in the scene at frame ``i`` besides the player (bystander, intruder)."""
        out = []
        by = self.bystander_geometry(i)
        if by is not None:
            out.append(by)
        j = self._in_joints.get(i)
        if j is not None and self._in_actor is not None:
            out.append(self._in_actor.geometry(j))
        return out

    def intruder_joints(self, i: int) -> np.ndarray | None:
        """(15, 3) the intruder's true joints at frame ``i`` (None when not in the scene), metres, world."""
        j = self._in_joints.get(i)
        return None if j is None else j.copy()
