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
