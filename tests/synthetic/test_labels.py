"""True pose labels agree with CONVENTIONS §3 judged on the true joints; the session script's make-up."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.models.pose import BOW, Y_POSE, Pose
from bodypad.models.skeleton import JOINT_INDEX as J
from bodypad.synthetic import World, make_script


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def judge(joints: np.ndarray) -> Pose:
    """CONVENTIONS §3 on a skeleton, relative to the body (a reference for the test, with wide margins).

    arm: up when the hand is raised above the shoulder (shoulder→hand more than 120° from the trunk's down
    direction); side when held out roughly horizontally (60–120°, mostly sideways); down otherwise.
    leg: up when the knee is raised forward (hip→knee > 45° from vertical, mostly forward); side when the leg
    is swung out (hip→foot > 20° out of vertical in the frontal plane); down otherwise.
    torso: forward when pelvis→neck leans > 35° from vertical.
    """
    Z = np.array([0.0, 0.0, 1.0])
    u = _unit(joints[J["neck"]] - joints[J["pelvis"]])
    lat = joints[J["left_shoulder"]] - joints[J["right_shoulder"]] + joints[J["left_hip"]] - joints[J["right_hip"]]
    l = _unit(lat - (lat @ u) * u)
    f = np.cross(l, u)
    L = _unit(np.array([l[0], l[1], 0.0]))
    F = np.cross(L, Z)
    out = {"torso": "forward" if np.degrees(np.arccos(u @ Z)) > 35 else "up"}
    for side, s in (("left", 1.0), ("right", -1.0)):
        v = joints[J[f"{side}_hand"]] - joints[J[f"{side}_shoulder"]]
        e = np.degrees(np.arccos(np.clip(_unit(v) @ -u, -1, 1)))
        if e > 120:
            out[f"{side}_arm"] = "up"
        elif e > 60 and abs(v @ (s * l)) > abs(v @ f):
            out[f"{side}_arm"] = "side"
        else:
            out[f"{side}_arm"] = "down"
        th = joints[J[f"{side}_knee"]] - joints[J[f"{side}_hip"]]
        leg = joints[J[f"{side}_foot"]] - joints[J[f"{side}_hip"]]
        lift = np.degrees(np.arccos(np.clip(_unit(th) @ -Z, -1, 1)))
        out_ang = np.degrees(np.arctan2(leg @ (s * L), -(leg @ Z)))
        if lift > 45 and th @ F > abs(th @ L):
            out[f"{side}_leg"] = "up"
        elif out_ang > 20:
            out[f"{side}_leg"] = "side"
        else:
            out[f"{side}_leg"] = "down"
    return Pose(**out)


@pytest.mark.parametrize("subject", ["woman", "man", "broad_man"])
@pytest.mark.parametrize("script", ["poses", "session"])
def test_true_labels_agree_with_the_pose_semantics(subject: str, script: str) -> None:
    w = World(subject, motion=script, seed=2, size=(64, 48))
    joints, poses = w.truth_joints(), w.truth_poses()
    labelled = [i for i, p in enumerate(poses) if p is not None]
    assert len(labelled) > 0.5 * w.n_frames
    bad = [(i, w.truth_phases()[i]) for i in labelled if judge(joints[i]) != poses[i]]
    assert not bad, f"{len(bad)} frames disagree, e.g. {bad[:3]}"
    # transitions carry no label
    assert all(poses[i] is None for i, ph in enumerate(w.truth_phases()) if "->" in ph)


def _holds(poses: list, target: Pose, fps: float) -> list[float]:
    runs, n = [], 0
    for p in poses + [None]:
        if p == target:
            n += 1
        elif n:
            runs.append(n / fps)
            n = 0
    return runs


@pytest.mark.parametrize("subject", ["woman", "man", "broad_man"])
def test_session_has_enough_commands_interleaved_with_other_movement(subject: str) -> None:
    w = World(subject, motion="session", size=(64, 48))
    assert w.duration >= 120.0
    phases = w.truth_phases()
    yes = [h for h in _holds(w.truth_poses(), Y_POSE, w.fps) if h >= 0.8]
    exit_ = [h for h in _holds(w.truth_poses(), BOW, w.fps) if h >= 0.8]
    assert len(yes) >= 25 and len(exit_) >= 25
    held = [p for i, p in enumerate(phases) if "->" not in p and (i == 0 or p != phases[i - 1])]
    others = {p for p in held} - {"ypose", "bow", "arms_down", "empty"}
    assert {"walk", "turn", "idle", "sticky_arms", "left_arm_up", "left_leg_side", "arms_side"} <= others
    # interleaved: commands are not all in one block
    order = [p for p in held if p in ("ypose", "bow")]
    switches = sum(a != b for a, b in zip(order, order[1:]))
    assert switches >= 12
    # human pace: no joint moves faster than 6 m/s between frames
    j = w.truth_joints()
    speed = np.linalg.norm(np.diff(j, axis=0), axis=2) * w.fps
    assert np.nanmax(speed) < 6.0


def test_session_varies_per_subject_and_seed() -> None:
    a = [p.name for p in make_script("session", subject="man", seed=0)]
    b = [p.name for p in make_script("session", subject="woman", seed=0)]
    c = [p.name for p in make_script("session", subject="man", seed=1)]
    assert a != b and a != c
    assert a == [p.name for p in make_script("session", subject="man", seed=0)]
