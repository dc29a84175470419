"""Scripted motion: phases, key poses and the forward kinematics of the actor's skeleton.

A script is a list of :class:`Phase`: move to the named key pose in
``transition_s`` seconds (a minimum-jerk blend), then hold it for ``hold_s``
seconds. Holding frames carry the key pose's true label (a
:class:`~bodypad.models.pose.Pose`); transition frames carry ``None``.
Dynamic key poses (``walk``, ``turn``, ``idle``) move during their hold.

A pose is a parameter vector (:data:`PARAMS`, radians and metres). Limb
directions are (elevation, azimuth) pairs in a body frame: elevation 0 =
pointing down along the body, 90° = horizontal, 180° = up; azimuth 0 =
outward (to that limb's side), 90° = forward, 180° = medial, −90° = back.
Arms use the torso's frame, legs the pelvis's upright, yawed frame.

>>> from bodypad.synthetic.subjects import get_subject
>>> j = forward_kinematics(key_pose_params("tpose"), get_subject("man"))
>>> j.shape
(15, 3)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bodypad.errors import BodypadInputError
from bodypad.models.pose import BOW, Y_POSE, Pose
from bodypad.models.skeleton import JOINT_INDEX
from bodypad.synthetic.subjects import Subject

__all__ = [
    "Phase", "PARAMS", "P", "KEY_POSES", "KEY_POSE_NAMES", "DYNAMIC_POSES", "key_pose_params",
    "key_pose_label", "forward_kinematics", "NEUTRAL", "min_jerk",
]

PARAMS: tuple[str, ...] = (
    "root_x", "root_y", "yaw", "pitch", "roll", "head_pitch",
    "lua_e", "lua_a", "lfa_e", "lfa_a", "rua_e", "rua_a", "rfa_e", "rfa_a",
    "lth_e", "lth_a", "lsh_e", "lsh_a", "rth_e", "rth_a", "rsh_e", "rsh_a",
)
"""Pose parameters: root position (m, world), yaw (facing, rad), torso pitch
(forward bend) and roll (side bend to the left), head pitch, then (elevation,
azimuth) of left/right upper arm (ua), forearm (fa), thigh (th), shank (sh)."""

P: dict[str, int] = {n: i for i, n in enumerate(PARAMS)}

NEUTRAL = Pose(left_leg="down", right_leg="down", left_arm="down", right_arm="down", torso="up")
_T_POSE = Pose(left_leg="down", right_leg="down", left_arm="side", right_arm="side", torso="up")


@dataclass(frozen=True)
class Phase:
    """One step of a script: blend to key pose ``name`` in ``transition_s`` s, then hold ``hold_s`` s.

    ``name`` is one of :data:`KEY_POSE_NAMES`. The first phase of a script
    starts in its pose (its transition is skipped).
    """

    name: str
    hold_s: float
    transition_s: float = 0.6

    def __post_init__(self) -> None:
        if self.name not in KEY_POSES:
            raise BodypadInputError(f"unknown key pose {self.name!r}", field="phase.name",
                                    expected=" | ".join(KEY_POSES), got=repr(self.name))
        if not (math.isfinite(self.hold_s) and self.hold_s >= 0):
            raise BodypadInputError("phase hold must be a finite number of seconds ≥ 0",
                                    field=f"{self.name}.hold_s", expected="≥ 0", got=repr(self.hold_s))
        if not (math.isfinite(self.transition_s) and self.transition_s >= 0):
            raise BodypadInputError("phase transition must be a finite number of seconds ≥ 0",
                                    field=f"{self.name}.transition_s", expected="≥ 0", got=repr(self.transition_s))


# Arms down, hanging slightly away from the body; legs straight, feet a little apart.
_BASE_DEG: dict[str, float] = {
    "lua_e": 9, "lua_a": 0, "lfa_e": 12, "lfa_a": 40, "rua_e": 9, "rua_a": 0, "rfa_e": 12, "rfa_a": 40,
    "lth_e": 3, "lth_a": 0, "lsh_e": 3, "lsh_a": 0, "rth_e": 3, "rth_a": 0, "rsh_e": 3, "rsh_a": 0,
}


def _arms(side: str, ua: tuple[float, float], fa: tuple[float, float]) -> dict[str, float]:
    s = side[0]
    return {f"{s}ua_e": ua[0], f"{s}ua_a": ua[1], f"{s}fa_e": fa[0], f"{s}fa_a": fa[1]}


def _leg(side: str, th: tuple[float, float], sh: tuple[float, float]) -> dict[str, float]:
    s = side[0]
    return {f"{s}th_e": th[0], f"{s}th_a": th[1], f"{s}sh_e": sh[0], f"{s}sh_a": sh[1]}


def _both_arms(ua: tuple[float, float], fa: tuple[float, float]) -> dict[str, float]:
    return {**_arms("left", ua, fa), **_arms("right", ua, fa)}


def _pose(**limbs: str) -> Pose:
    d = NEUTRAL.as_dict()
    d.update(limbs)
    return Pose(**d)


# name → (angles in degrees overriding _BASE_DEG, true label). Labels follow CONVENTIONS §3.
KEY_POSES: dict[str, tuple[dict[str, float], Pose | None]] = {
    "tpose": (_both_arms((90, 0), (90, 0)), _T_POSE),
    "arms_side": (_both_arms((86, 8), (84, 18)), _T_POSE),
    "arms_down": ({}, NEUTRAL),
    "ypose": (_both_arms((145, 12), (152, 12)), Y_POSE),
    "bow": ({"pitch": 55, "head_pitch": 12, **_both_arms((30, 90), (34, 90))}, BOW),
    "left_arm_up": (_arms("left", (165, 8), (170, 8)), _pose(left_arm="up")),
    "right_arm_up": (_arms("right", (165, 8), (170, 8)), _pose(right_arm="up")),
    "left_leg_forward": ({**_leg("left", (82, 90), (4, 90)), **_both_arms((26, 0), (28, 20))}, _pose(left_leg="up")),
    "right_leg_forward": ({**_leg("right", (82, 90), (4, 90)), **_both_arms((26, 0), (28, 20))}, _pose(right_leg="up")),
    "left_leg_side": ({**_leg("left", (40, 0), (40, 0)), "roll": -6}, _pose(left_leg="side")),
    "right_leg_side": ({**_leg("right", (40, 0), (40, 0)), "roll": 6}, _pose(right_leg="side")),
    # the paper's "sticky arms": upper arms against the trunk, forearms in front of the belly
    "sticky_arms": (_both_arms((1, 0), (80, 100)), NEUTRAL),
    # both hands at the head (palms over it), elbows out above the shoulders: arms up by §3
    "hands_head": (_both_arms((134, 20), (124, 190)), Y_POSE),
    "walk": ({}, NEUTRAL),
    "turn": ({}, NEUTRAL),
    "idle": ({}, NEUTRAL),
    "absent": ({}, None),
}
"""Key poses: name → (parameter overrides in degrees, true label)."""

KEY_POSE_NAMES: tuple[str, ...] = tuple(KEY_POSES)
DYNAMIC_POSES: frozenset[str] = frozenset({"walk", "turn", "idle"})


def key_pose_params(name: str) -> np.ndarray:
    """(len(PARAMS),) float64 parameters of key pose ``name`` (root at the origin, yaw 0); radians."""
    vec = np.zeros(len(PARAMS))
    over, _ = KEY_POSES[name]
    for k, v in {**_BASE_DEG, **over}.items():
        vec[P[k]] = math.radians(v)
    return vec


def key_pose_label(name: str) -> Pose | None:
    """The true label of holding key pose ``name`` (None for ``absent``)."""
    return KEY_POSES[name][1]


def min_jerk(s: np.ndarray | float) -> np.ndarray | float:
    """Minimum-jerk blend 10s³ − 15s⁴ + 6s⁵ for s in [0, 1] (zero velocity and acceleration at both ends)."""
    s = np.clip(s, 0.0, 1.0)
    return s * s * s * (10 - 15 * s + 6 * s * s)


def _dir(e: float, a: float, up: np.ndarray, out: np.ndarray, fwd: np.ndarray) -> np.ndarray:
    """(3,) unit direction at elevation ``e`` from −up and azimuth ``a`` from ``out`` toward ``fwd``."""
    se = math.sin(e)
    return -math.cos(e) * up + se * (math.cos(a) * out + math.sin(a) * fwd)


def body_frames(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Yaw frame (F, L, Z) and torso frame (f_t, l_t, u_t) of parameters ``q``: six (3,) unit vectors, world."""
    yaw, pitch, roll = q[P["yaw"]], q[P["pitch"]], q[P["roll"]]
    F = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    L = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    Z = np.array([0.0, 0.0, 1.0])
    u = math.cos(pitch) * math.cos(roll) * Z + math.sin(pitch) * F + math.cos(pitch) * math.sin(roll) * L
    f = F - (F @ u) * u
    f /= np.linalg.norm(f)
    lt = np.cross(u, f)
    return F, L, Z, f, lt, u


def forward_kinematics(q: np.ndarray, subject: Subject) -> np.ndarray:
    """Pose parameters → (15, 3) float64 joints, metres, world (JOINT_NAMES order).

    The pelvis height is chosen so that the lower ankle is at the subject's
    ankle height (the standing foot on the floor, z = 0).
    """
    S = subject
    F, L, Z, f_t, l_t, u_t = body_frames(q)
    J = np.zeros((15, 3))

    # legs (yaw frame): directions and the pelvis height that puts the lower foot on the floor
    leg = {}
    for s, side in (("l", 1.0), ("r", -1.0)):
        th = _dir(q[P[f"{s}th_e"]], q[P[f"{s}th_a"]], Z, side * L, F)
        sh = _dir(q[P[f"{s}sh_e"]], q[P[f"{s}sh_a"]], Z, side * L, F)
        leg[s] = (th, sh)
    drop = min(S.thigh_m * leg[s][0][2] + S.shank_m * leg[s][1][2] for s in "lr")
    h = S.ankle_height_m - drop
    pelvis = np.array([q[P["root_x"]], q[P["root_y"]], h])
    J[JOINT_INDEX["pelvis"]] = pelvis
    for s, name, side in (("l", "left", 1.0), ("r", "right", -1.0)):
        hip = pelvis + side * S.hip_half_f * S.H * L
        knee = hip + S.thigh_m * leg[s][0]
        J[JOINT_INDEX[f"{name}_hip"]] = hip
        J[JOINT_INDEX[f"{name}_knee"]] = knee
        J[JOINT_INDEX[f"{name}_foot"]] = knee + S.shank_m * leg[s][1]

    neck = pelvis + S.torso_m * u_t
    J[JOINT_INDEX["neck"]] = neck
    hp = q[P["head_pitch"]]
    u_h = math.cos(hp) * u_t + math.sin(hp) * f_t
    J[JOINT_INDEX["head"]] = neck + S.head_offset_m * u_h
    for s, name, side in (("l", "left", 1.0), ("r", "right", -1.0)):
        sh = neck - S.shoulder_drop_m * u_t + side * S.shoulder_half_f * S.H * l_t
        ua = _dir(q[P[f"{s}ua_e"]], q[P[f"{s}ua_a"]], u_t, side * l_t, f_t)
        fa = _dir(q[P[f"{s}fa_e"]], q[P[f"{s}fa_a"]], u_t, side * l_t, f_t)
        elbow = sh + S.upper_arm_m * ua
        J[JOINT_INDEX[f"{name}_shoulder"]] = sh
        J[JOINT_INDEX[f"{name}_elbow"]] = elbow
        J[JOINT_INDEX[f"{name}_hand"]] = elbow + S.forearm_m * fa
    return J
