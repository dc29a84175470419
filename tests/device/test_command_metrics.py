"""Command matching exactly as CONVENTIONS §6 defines it."""

from __future__ import annotations

import pytest

from bodypad.harness.command_metrics import (
    TrueCommand, match_commands, pose_agreement, summarise, true_commands,
)
from bodypad.models.events import CommandEvent
from bodypad.models.pose import BOW, Y_POSE, Pose

REST = Pose(left_leg="down", right_leg="down", left_arm="down", right_arm="down", torso="up")


def test_true_commands_come_from_the_grammar_with_their_onsets():
    poses = [REST] * 10 + [Y_POSE] * 20 + [None] * 5 + [BOW] * 5 + [REST] + [BOW] * 10
    times = [i / 25 for i in range(len(poses))]
    tc = true_commands(poses, times)
    assert [(c.name, c.onset) for c in tc] == [("yes", pytest.approx(0.4)), ("exit", pytest.approx(41 / 25))]
    assert tc[0].fired == pytest.approx(tc[0].onset + 0.32) and tc[0].hold_s == 0.3  # 5 frames of bow: too short


@pytest.mark.parametrize("t, ok", [(1.0, True), (1.0 + 0.8, True), (0.99, False), (1.81, False)])
def test_a_fired_command_matches_between_onset_and_onset_plus_hold_plus_half_a_second(t, ok):
    m = match_commands([("yes", t)], [TrueCommand("yes", 1.0, 0.3, 1.3)])
    assert (m["matched"], m["false"], m["missed"]) == ((1, 0, 0) if ok else (0, 1, 1))
    if ok:
        assert m["latencies_s"] == [pytest.approx(t - 1.0)]


def test_names_must_agree_and_each_true_command_matches_once():
    truth = [TrueCommand("yes", 1.0, 0.3, 1.3), TrueCommand("exit", 5.0, 0.3, 5.3)]
    m = match_commands([("exit", 1.3), ("yes", 1.3), ("yes", 1.4), ("exit", 5.3)], truth)
    assert (m["matched"], m["false"], m["missed"]) == (2, 2, 0)


def test_pose_agreement_leaves_out_transitions_and_uncounted_frames():
    pred = [REST, Y_POSE, None, BOW, Y_POSE]
    true = [REST, None, REST, BOW, REST]
    assert pose_agreement(pred, true) == (2, 4)
    assert pose_agreement(pred, true, counted=[True, True, True, True, False]) == (2, 3)


class Rec:  # the shape of bodypad.harness.eval.SequenceRecord that summarise reads
    def __init__(self, truth_poses, poses, events, fps=25.0):
        class T:
            def __init__(self, i, p):
                self.t, self.pose, self.joints, self.player_present = i / fps, p, None, True
        self.truths = [T(i, p) for i, p in enumerate(truth_poses)]
        self.poses, self.events, self.fps = poses, events, fps


def test_summarise_gives_the_conventions_keys():
    truth = [REST] * 10 + [Y_POSE] * 20 + [REST] * 1470  # one minute at 25 fps
    events = [[] for _ in truth]
    events[10 + 9] = [CommandEvent(t=19 / 25, frame=19, name="yes")]
    events[700] = [CommandEvent(t=28.0, frame=700, name="exit")]
    out = summarise([Rec(truth, truth, events)], [[True] * len(truth)])
    c = out["commands"]
    assert out["pose_agreement"] == 1.0
    assert (c["precision"], c["recall"], c["false_per_min"]) == (0.5, 1.0, pytest.approx(1.0))
    assert c["latency_s_median"] == pytest.approx(9 / 25)


def _t_pose() -> "np.ndarray":
    import numpy as np

    from bodypad.models.skeleton import JOINT_INDEX as J

    p = np.zeros((15, 3))
    p[J["pelvis"]], p[J["neck"]], p[J["head"]] = (0, 0, 1.0), (0, 0, 1.55), (0, 0, 1.75)
    for name, y in (("left", 1.0), ("right", -1.0)):  # facing +x: the player's left is +y
        p[J[f"{name}_shoulder"]] = (0, 0.18 * y, 1.5)
        p[J[f"{name}_elbow"]] = (0, 0.48 * y, 1.5)
        p[J[f"{name}_hand"]] = (0, 0.73 * y, 1.5)
        p[J[f"{name}_hip"]] = (0, 0.1 * y, 1.0)
        p[J[f"{name}_knee"]] = (0, 0.1 * y, 0.55)
        p[J[f"{name}_foot"]] = (0, 0.1 * y, 0.1)
    return p


def test_pose_angle_errors_are_the_fitted_angles_minus_the_true_ones():
    import numpy as np

    from bodypad.harness.command_metrics import POSE_ANGLE_KEYS, pose_angle_errors
    from bodypad.models.skeleton import JOINT_INDEX as J

    true = _t_pose()
    fitted = true.copy()
    a = np.radians(10.0)  # the left arm raised 10 degrees about its shoulder, in the body's coronal plane
    sh = true[J["left_shoulder"]]
    for k in ("left_elbow", "left_hand"):
        d = true[J[k]] - sh
        fitted[J[k]] = sh + np.array([0.0, d[1] * np.cos(a), d[1] * np.sin(a)])

    class T:
        def __init__(self, j, i):
            self.joints, self.t, self.pose, self.player_present = j, i / 25.0, None, True

    class R:
        truths = [T(true, i) for i in range(4)]
        joints = [fitted, fitted, None, true]     # frame 2 not tracked, frame 3 exact
        tracked = [True, True, False, True]

    out = pose_angle_errors([R()], [[True, True, True, False]])  # frame 3 not counted
    assert out["frames"] == 2
    assert out["left_arm_elev"]["bias"] == pytest.approx(10.0) and out["left_arm_elev_world"]["mae"] == pytest.approx(10.0)
    for k in POSE_ANGLE_KEYS:
        if not k.startswith("left_arm_elev"):
            assert out[k]["mae"] == pytest.approx(0.0, abs=1e-9), k
    # summarise reports them for records that carry fitted joints, and not for pose-only records
    R.poses, R.events, R.fps = [None] * 4, [[]] * 4, 25.0
    assert summarise([R()], [[True, True, True, False]])["pose_angles_deg"]["frames"] == 2


def test_an_arm_hanging_down_has_no_azimuth_error():
    import numpy as np

    from bodypad.harness.command_metrics import pose_angle_errors
    from bodypad.models.skeleton import JOINT_INDEX as J

    true = _t_pose()
    for name, y in (("left", 1.0), ("right", -1.0)):
        true[J[f"{name}_elbow"]] = (0, 0.18 * y, 1.2)
        true[J[f"{name}_hand"]] = (0, 0.18 * y, 0.95)
    fitted = true.copy()
    fitted[J["left_hand"]] = (0.02, 0.18, 0.95)  # a small swing forward turns the azimuth by 90 degrees

    class T:
        joints = true

    class R:
        truths, joints, tracked = [T()], [fitted], [True]

    out = pose_angle_errors([R()], [[True]])
    assert "left_arm_azimuth" not in out and "right_arm_azimuth" not in out
    assert out["left_arm_elev_world"]["mae"] < 5.0
