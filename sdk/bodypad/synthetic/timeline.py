"""A script (list of :class:`~bodypad.synthetic.motion.Phase`) compiled into motion over time.

:class:`Timeline` turns phases into segments (a transition, then a hold per
phase) and evaluates the pose parameters, the joints, the phase name and the
true label at any time. Dynamic holds move: ``walk`` walks a small loop
(about 0.6 m across) and comes back facing a full turn later, ``turn`` turns
in place by ±90° or ±180° while stepping, ``idle`` sways. A transition that
moves the root more than 0.25 m or turns more than 45° steps while it
moves; ``absent`` walks out of the play area and leaves the scene.
Built-in scripts have their transitions stretched where needed so that no
joint peaks above 4 m/s (a brisk human arm movement); phases given by a
caller keep their exact timing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bodypad.models.pose import Pose
from bodypad.synthetic.motion import P, Phase, forward_kinematics, key_pose_label, key_pose_params, min_jerk
from bodypad.synthetic.subjects import Subject

__all__ = ["Timeline", "Segment", "add_gait"]

_STRIDE_S = 1.1          # one gait cycle (two steps), seconds
_WALK_RADIUS_M = 0.3
_ABSENT_DISTANCE_M = 2.7
_MAX_SPEED_M_S = 4.0     # peak joint speed in a transition


@dataclass(frozen=True)
class Segment:
    """A stretch of the timeline: a ``transition`` into phase ``index`` or its ``hold``."""

    kind: str
    start: float
    end: float
    index: int
    phase: Phase
    q0: np.ndarray
    q1: np.ndarray
    label: Pose | None
    name: str
    present: bool
    turn_sign: float = 1.0


def add_gait(q: np.ndarray, cycle: float, env: float, amp_deg: float = 20.0) -> np.ndarray:
    """Add a stepping gait to ``q`` (a copy): ``cycle`` in radians, ``env`` in [0, 1] its strength."""
    q = q.copy()
    if env <= 0:
        return q
    a = math.radians(amp_deg) * env
    for s, sign in (("l", 1.0), ("r", -1.0)):
        sw = sign * math.sin(cycle)
        # the forward-swinging leg bends its knee; the thigh swings in the sagittal plane
        th_e = a * sw
        knee = math.radians(30.0) * env * max(0.0, sign * math.cos(cycle))
        q[P[f"{s}th_e"]] = (1 - env) * q[P[f"{s}th_e"]] + th_e
        q[P[f"{s}th_a"]] = (1 - env) * q[P[f"{s}th_a"]] + env * math.pi / 2
        q[P[f"{s}sh_e"]] = (1 - env) * q[P[f"{s}sh_e"]] + th_e - knee
        q[P[f"{s}sh_a"]] = (1 - env) * q[P[f"{s}sh_a"]] + env * math.pi / 2
        # arms swing against the legs, in the sagittal plane
        q[P[f"{s}ua_e"]] += -0.6 * th_e
        q[P[f"{s}ua_a"]] = (1 - env) * q[P[f"{s}ua_a"]] + env * math.pi / 2
        q[P[f"{s}fa_e"]] += -0.6 * th_e + math.radians(8) * env
        q[P[f"{s}fa_a"]] = (1 - env) * q[P[f"{s}fa_a"]] + env * math.pi / 2
    return q


def _left(yaw: float) -> np.ndarray:
    return np.array([-math.sin(yaw), math.cos(yaw)])


class Timeline:
    """Phases → motion over time for one subject.

    Parameters
    ----------
    phases:
        The script; the first phase starts in its pose.
    subject:
        Whose bone lengths the skeleton gets.
    home:
        (x, y) metres, world: where the player stands.
    exit_direction:
        Azimuth (radians, world) in which an ``absent`` phase walks out.
    seed:
        Chooses turn directions.
    pace:
        Stretch transitions so no joint peaks above 4 m/s (the built-in
        scripts); off, every transition takes exactly its ``transition_s``
        (phases given by a caller, whose timing is theirs).
    """

    def __init__(self, phases: list[Phase], subject: Subject, *, home: tuple[float, float] = (0.0, 0.0),
                 yaw: float = 0.0, exit_direction: float = math.pi, seed: int = 0, pace: bool = True) -> None:
        if not phases:
            raise ValueError("a script needs at least one phase")
        self.subject = subject
        self.phases = list(phases)
        rng = np.random.default_rng([seed, 7])
        segs: list[Segment] = []
        t = 0.0
        root = np.array(home, float)
        cur_yaw = float(yaw)
        prev_end: np.ndarray | None = None
        prev_name = ""
        for i, ph in enumerate(self.phases):
            q = key_pose_params(ph.name)
            present = True
            if ph.name == "absent":
                d = np.array([math.cos(exit_direction), math.sin(exit_direction)])
                q[P["root_x"]], q[P["root_y"]] = root + _ABSENT_DISTANCE_M * d
                q[P["yaw"]] = exit_direction
                present = False
            else:
                q[P["root_x"]], q[P["root_y"]] = root
                q[P["yaw"]] = cur_yaw
            if prev_end is not None and ph.transition_s > 0:
                # human pace: a minimum-jerk move peaks at 1.875 × its mean speed; keep joints under _MAX_SPEED
                dur = ph.transition_s
                if pace:
                    d = float(np.max(np.linalg.norm(forward_kinematics(q, subject)
                                                    - forward_kinematics(prev_end, subject), axis=1)))
                    dur = max(dur, 1.875 * 1.3 * d / _MAX_SPEED_M_S)
                segs.append(Segment("transition", t, t + dur, i, ph, prev_end, q, None,
                                    f"{prev_name}->{ph.name}", True))
                t += dur
            sign = float(rng.choice([-1.0, 1.0]))
            hold = Segment("hold", t, t + ph.hold_s, i, ph, q, q, key_pose_label(ph.name), ph.name, present, sign)
            q_end = self._hold_params(hold, ph.hold_s)
            hold = Segment("hold", t, t + ph.hold_s, i, ph, q, q_end, hold.label, ph.name, present, sign)
            segs.append(hold)
            t += ph.hold_s
            prev_end, prev_name = q_end, ph.name
            if ph.name != "absent":
                cur_yaw = float(q_end[P["yaw"]])
                root = np.array([q_end[P["root_x"]], q_end[P["root_y"]]]) if ph.name != "walk" else root
        self.segments = segs
        self._starts = np.array([s.start for s in segs])
        self.duration = t

    # --- evaluation ---------------------------------------------------------------------
    def _hold_params(self, seg: Segment, tau: float) -> np.ndarray:
        q = seg.q0.copy()
        hold = max(seg.end - seg.start, 1e-6)
        name = seg.phase.name
        if name == "walk":
            theta = seg.turn_sign * 2 * math.pi * float(min_jerk(tau / hold))
            yaw0 = seg.q0[P["yaw"]]
            start = seg.q0[[P["root_x"], P["root_y"]]]
            centre = start + seg.turn_sign * _WALK_RADIUS_M * _left(yaw0)
            pos = centre - seg.turn_sign * _WALK_RADIUS_M * _left(yaw0 + theta)
            q[P["root_x"]], q[P["root_y"]] = pos
            q[P["yaw"]] = yaw0 + theta
            env = min(1.0, tau / 0.5, max(hold - tau, 0.0) / 0.5)
            q = add_gait(q, 2 * math.pi * tau / _STRIDE_S, env)
        elif name == "turn":
            turn = seg.turn_sign * (math.pi if hold >= 2.5 else math.pi / 2)
            q[P["yaw"]] = seg.q0[P["yaw"]] + turn * float(min_jerk(tau / hold))
            env = min(1.0, tau / 0.4, max(hold - tau, 0.0) / 0.4)
            q = add_gait(q, 2 * math.pi * tau / _STRIDE_S, env, amp_deg=10.0)
        elif name == "idle":
            q[P["root_x"]] += 0.02 * math.sin(2 * math.pi * tau / 3.7)
            q[P["root_y"]] += 0.015 * math.sin(2 * math.pi * tau / 5.3)
            q[P["roll"]] += math.radians(2.0) * math.sin(2 * math.pi * tau / 4.1)
            q[P["pitch"]] += math.radians(2.0) * math.sin(2 * math.pi * tau / 6.1)
            q[P["head_pitch"]] += math.radians(4.0) * math.sin(2 * math.pi * tau / 5.0)
            for k in ("lua_e", "rua_e"):
                q[P[k]] += math.radians(3.0) * math.sin(2 * math.pi * tau / 3.1)
        return q

    def segment_at(self, t: float) -> Segment:
        i = int(np.searchsorted(self._starts, t, side="right")) - 1
        return self.segments[min(max(i, 0), len(self.segments) - 1)]

    def params(self, t: float) -> np.ndarray:
        """(len(PARAMS),) pose parameters at motion time ``t`` seconds (clamped to the script)."""
        seg = self.segment_at(t)
        tau = min(max(t - seg.start, 0.0), seg.end - seg.start)
        if seg.kind == "hold":
            return self._hold_params(seg, tau)
        s = tau / max(seg.end - seg.start, 1e-6)
        w = float(min_jerk(s))
        q = (1 - w) * seg.q0 + w * seg.q1
        moved = np.linalg.norm(seg.q1[:2] - seg.q0[:2])
        turned = abs(seg.q1[P["yaw"]] - seg.q0[P["yaw"]])
        if moved > 0.25 or turned > math.radians(45):
            dur = seg.end - seg.start
            cycles = max(1, round(dur / _STRIDE_S))
            q = add_gait(q, 2 * math.pi * cycles * s, math.sin(math.pi * s))
        return q

    def joints(self, t: float) -> np.ndarray:
        """(15, 3) joints, metres, world, at motion time ``t``."""
        return forward_kinematics(self.params(t), self.subject)

    def state(self, t: float) -> tuple[str, Pose | None, bool]:
        """(phase name, true label or None, player present) at motion time ``t``."""
        seg = self.segment_at(t)
        return seg.name, seg.label, seg.present
