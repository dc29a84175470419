"""Pose semantics: body-relative values, hysteresis, degenerate input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bodypad.models.config.interpret import InterpretConfig
from bodypad.models.pose import BOW, Y_POSE
from bodypad.models.skeleton import JOINT_INDEX
from bodypad.pipeline.interpret import PoseClassifier, classify_pose, classify_sequence, pose_angles

from .skeletons import BOW as BOW_KW, T, Y, figure

PLACES = [dict(facing=f, at=a) for f in (0.0, 1.3, math.pi, -2.2) for a in ((0.0, 0.0), (0.7, -0.4))]


@pytest.mark.parametrize("place", PLACES)
def test_paper_poses_read_the_same_wherever_the_player_stands_and_faces(place):
    assert classify_pose(figure(**Y, **place)) == Y_POSE
    assert classify_pose(figure(**BOW_KW, **place)) == BOW
    t = classify_pose(figure(**T, **place))
    assert (t.left_arm, t.right_arm, t.torso) == ("side", "side", "up")
    rest = classify_pose(figure(**place))
    assert rest.as_tuple() == ("down", "down", "down", "down", "up")


@pytest.mark.parametrize("place", PLACES[:3])
def test_each_limb_is_read_on_its_own_side(place):
    p = classify_pose(figure(left_arm=(60, 0), right_arm=(0, 0), left_leg=(70, 0), right_leg=(0, 35), **place))
    assert p.as_tuple() == ("up", "side", "up", "side", "up")
    p = classify_pose(figure(right_arm=(60, 0), left_leg=(0, 35), **place))
    assert p.as_tuple() == ("side", "down", "down", "up", "up")


def test_arms_are_judged_against_the_trunk_not_the_world():
    # leaning 30 degrees forward with the arms raised along the trunk's Y: still up
    assert classify_pose(figure(lean=30, left_arm=(55, 0), right_arm=(55, 0))).left_arm == "up"
    # arms hanging under gravity (a little out sideways) in a deep bow are down, though the
    # tilted trunk alone would call them side
    hanging = figure(lean=75)
    for side, out in (("left", -1.0), ("right", 1.0)):  # the figure's left is -x
        d = np.array([0.7 * out, 0.0, -1.0]) / math.hypot(0.7, 1.0)
        sh = hanging[JOINT_INDEX[f"{side}_shoulder"]]
        hanging[JOINT_INDEX[f"{side}_elbow"]] = sh + 0.3 * d
        hanging[JOINT_INDEX[f"{side}_hand"]] = sh + 0.55 * d
    a = pose_angles(hanging)
    c = InterpretConfig()
    assert a.left_arm_elev > c.arm_side_deg and a.left_arm_azimuth < c.arm_side_azimuth_deg
    assert classify_pose(hanging) == BOW
    assert classify_pose(hanging, c.model_copy(update={"arm_down_gravity_deg": -89})).left_arm == "side"


def test_a_bow_does_not_read_as_raised_knees():
    for lean in (40, 60, 80):
        p = classify_pose(figure(lean=lean))
        assert (p.left_leg, p.right_leg, p.torso) == ("down", "down", "forward"), lean


def test_an_arm_held_forward_is_not_side():
    assert classify_pose(figure(left_arm=(0, 85))).left_arm == "down"
    assert classify_pose(figure(left_arm=(0, 30))).left_arm == "side"


def test_hysteresis_stops_flicker_near_a_boundary():
    c = InterpretConfig()
    rng = np.random.default_rng(0)
    elevs = c.arm_up_deg + rng.uniform(-0.6, 0.6, 200) * c.hysteresis_deg
    seq = np.stack([figure(left_arm=(e, 0), right_arm=(e, 0)) for e in elevs])
    stateless = [classify_pose(j).left_arm for j in seq]
    assert stateless.count("up") not in (0, len(seq))  # the plain threshold flickers
    held = [p.left_arm for p in classify_sequence(seq, c)]
    assert len(set(held)) == 1  # with hysteresis it never changes
    # crossing the boundary by more than the margin does change it
    clf = PoseClassifier(c)
    clf.classify(figure(left_arm=(c.arm_up_deg - 2 * c.hysteresis_deg, 0)))
    assert clf.classify(figure(left_arm=(c.arm_up_deg + 1.5 * c.hysteresis_deg, 0))).left_arm == "up"


def test_missing_or_degenerate_skeletons_have_no_pose():
    j = figure()
    j[3, 0] = np.nan
    assert classify_pose(j) is None
    assert classify_pose(np.zeros((15, 3))) is None
    assert classify_pose(np.zeros((14, 3))) is None
    clf = PoseClassifier()
    assert clf.classify(None) is None


def test_thresholds_come_from_the_config():
    j = figure(left_arm=(20, 0), right_arm=(20, 0))
    assert classify_pose(j).left_arm == "side"
    assert classify_pose(j, InterpretConfig(arm_up_deg=15)).left_arm == "up"
    with pytest.raises(ValueError):
        InterpretConfig(arm_up_deg=10, arm_side_deg=-5 + 20)  # side above up makes no sense


def test_optional_lift_rule_keeps_a_crouch_standing():
    crouch = figure(left_leg=(60, 0), right_leg=(60, 0))  # both thighs forward, feet level
    assert classify_pose(crouch).left_leg == "up"
    lifted = InterpretConfig(leg_lift_m=0.08)
    assert classify_pose(crouch, lifted).as_tuple()[:2] == ("down", "down")
    knee = figure(left_leg=(70, 0))  # one knee raised: that foot is well above the other
    assert classify_pose(knee, lifted).as_tuple()[:2] == ("up", "down")


def test_a_knee_raised_to_horizontal_with_some_toe_out_is_up_not_side():
    j = figure(left_leg=(86, 0))
    # turn the thigh 11 degrees outwards (the fitted skeleton of a knee raise did this)
    hip, knee = j[JOINT_INDEX["left_hip"]], j[JOINT_INDEX["left_knee"]]
    v = knee - hip
    c, s = math.cos(math.radians(11)), math.sin(math.radians(11))
    j[JOINT_INDEX["left_knee"]] = hip + np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])
    assert abs(pose_angles(j).left_leg_abd - 11) < 2
    assert classify_pose(j).left_leg == "up"


# --- command gating: the settle window (issue 11) --------------------------------------------


def _commands(interp, script, *, fps=25.0, views=None):
    """Feed ``script`` (figure kwargs or None = not tracked) → [(frame, name)]; ``views[i]`` cameras carving frame i."""
    out = []
    for i, kw in enumerate(script):
        if views is not None:
            interp.note_views(views[i], 4)
        _, evs = interp.step(i, i / fps, None if kw is None else figure(**kw), tracked=kw is not None)
        out += [(e.frame, e.name) for e in evs if e.type == "command"]
    return out


def _interp(**cfg):
    from bodypad.pipeline.grammars import PatternGrammar, paper_grammar_spec
    from bodypad.pipeline.interpret import Interpreter

    c = InterpretConfig(**cfg)
    return Interpreter(c, [PatternGrammar(paper_grammar_spec(), c)])


def test_no_command_in_the_settle_window_after_tracking_is_acquired():
    # a Y-pose from the very first tracked frame (a fit that starts wrong would look like this)
    script = [None] * 5 + [Y] * 30
    free = _commands(_interp(settle_s=0.0), script)
    held = _commands(_interp(settle_s=0.4), script)
    assert free == [(5 + 8, "yes")]  # hold 0.3 s = 7.5 frames at 25 fps
    assert held == [(5 + 10 + 8, "yes")]  # the hold can start only once the 0.4 s settle is over


def test_a_pose_shorter_than_settle_plus_hold_right_after_acquisition_fires_nothing():
    script = [None] * 5 + [Y] * 12 + [{}] * 20
    assert _commands(_interp(settle_s=0.4), script) == []
    assert _commands(_interp(settle_s=0.0), script) != []


def test_commands_are_held_after_a_camera_drops_out_or_comes_back():
    script = [{}] * 20 + [Y] * 14 + [{}] * 10 + [BOW_KW] * 14 + [{}] * 5
    steady = [4] * len(script)
    assert [n for _, n in _commands(_interp(settle_s=0.4), script, views=steady)] == ["yes", "exit"]
    # a camera goes away as the Y-pose begins and comes back as the bow begins: both holds restart late
    changing = [4] * 20 + [3] * 24 + [4] * 19
    got = _commands(_interp(settle_s=0.4), script, views=changing)
    assert got == [], got  # 14 frames < settle (10) + hold (8) each time


def test_the_pose_is_still_reported_while_commands_settle():
    interp = _interp(settle_s=1.0)
    poses = [interp.step(i, i / 25.0, figure(**Y))[0] for i in range(10)]
    assert all(p == Y_POSE for p in poses)
    assert interp.settling(9 / 25.0)


def test_a_long_gap_forgets_the_old_pose_so_hysteresis_does_not_carry_over():
    interp = _interp(settle_s=0.2)
    interp.step(0, 0.0, figure(**Y))
    assert interp.classifier.pose == Y_POSE
    for i in range(1, 10):  # 0.36 s untracked
        interp.step(i, i / 25.0, None, tracked=False)
    assert interp.classifier.pose is None
