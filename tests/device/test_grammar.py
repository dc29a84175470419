"""Grammars: declarative files (strict data), the hold/latch/cooldown engine, code grammars."""

from __future__ import annotations

import json

import numpy as np
import pytest

import bodypad
from bodypad.errors import GrammarError
from bodypad.models.config.interpret import InterpretConfig
from bodypad.models.pose import BOW, Y_POSE, Pose
from bodypad.pipeline.grammars import (
    CallbackGrammar, CommandEngine, Observation, PatternGrammar, load_grammar, paper_grammar_spec, resolve_grammars,
)

from .skeletons import figure

REST = Pose(left_leg="down", right_leg="down", left_arm="down", right_arm="down", torso="up")
LEFT_UP = REST.model_copy(update={"left_arm": "up"})

TOML = """
name = "jumper"
description = "test grammar"

[[commands]]
name = "left-hand"
pattern = { left_arm = "up" }
hold_s = 0.2

[[commands]]
name = "yes"
pattern = ["down", "down", "up", "up", "up"]
cooldown_s = 2.0
"""


def run(grammar, poses, fps=25.0):
    """Feed a pose sequence; returns [(frame, name)] fired."""
    out = []
    for i, p in enumerate(poses):
        for ev in grammar.update(Observation(frame=i, t=i / fps, tracked=p is not None, joints=None, pose=p), None):
            out.append((i, ev.name))
    return out


def test_toml_and_json_files_load_to_the_same_grammar(tmp_path):
    (tmp_path / "g.toml").write_text(TOML)
    g = load_grammar(tmp_path / "g.toml")
    spec = g.spec.model_dump()
    (tmp_path / "g.json").write_text(json.dumps(spec))
    assert load_grammar(tmp_path / "g.json").spec == g.spec
    assert g.name == "jumper" and [r.name for r in g.spec.commands] == ["left-hand", "yes"]
    assert g.spec.commands[0].pattern.right_arm == "*"


@pytest.mark.parametrize("text, field, word", [
    (TOML.replace("left_arm =", "left_am ="), "commands.0.pattern.left_am", "unknown key"),
    (TOML.replace('"up" }', '"sideways" }'), "commands.0.pattern.left_arm", "sideways"),
    (TOML.replace('name = "left-hand"', 'name = "Left Hand"'), "commands.0.name", "Left Hand"),
    (TOML.replace("{ left_arm = \"up\" }", "{ torso = \"*\" }"), "commands.0.pattern", "only '*'"),
    (TOML.replace('name = "left-hand"', 'name = "yes"'), "commands", "defined twice"),
    (TOML.replace("hold_s = 0.2", "hold_s = -1"), "commands.0.hold_s", "-1"),
    (TOML.replace("cooldown_s = 2.0", "colldown_s = 2.0"), "commands.1.colldown_s", "unknown key"),
])
def test_bad_grammar_files_name_file_field_and_problem(tmp_path, text, field, word):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(GrammarError) as ei:
        load_grammar(path)
    msg = str(ei.value)
    assert str(path) in msg and field in msg and word in msg, msg


def test_unreadable_grammar_files_are_grammar_errors(tmp_path):
    for name, text in (("empty.toml", ""), ("broken.json", "{"), ("list.json", "[1]"), ("g.yaml", "x: 1")):
        (tmp_path / name).write_text(text)
        with pytest.raises(GrammarError) as ei:
            load_grammar(tmp_path / name)
        assert name in str(ei.value)
    with pytest.raises(GrammarError):
        load_grammar(tmp_path / "missing.toml")


def test_a_command_fires_once_after_its_hold_then_again_only_after_the_pose_is_left():
    g = PatternGrammar(paper_grammar_spec(), InterpretConfig(hold_s=0.3))
    poses = [REST] * 5 + [Y_POSE] * 30 + [REST] * 3 + [Y_POSE] * 10 + [BOW] * 9
    fired = run(g, poses)
    # 0.3 s at 25 fps: the 8th frame after onset (t - onset = 0.32 >= 0.3)
    assert fired == [(5 + 8, "yes"), (38 + 8, "yes"), (48 + 8, "exit")]


def test_a_gap_in_the_pose_breaks_the_hold():
    g = PatternGrammar(paper_grammar_spec())
    fired = run(g, [Y_POSE] * 6 + [None] + [Y_POSE] * 6)
    assert fired == []


def test_cooldown_and_wildcards(tmp_path):
    (tmp_path / "g.toml").write_text(TOML)
    g = load_grammar(tmp_path / "g.toml")
    poses = ([Y_POSE] * 10 + [REST] * 2) * 3 + [LEFT_UP] * 10
    fired = run(g, poses)
    yes = [f for f, n in fired if n == "yes"]
    left = [f for f, n in fired if n == "left-hand"]
    assert yes == [8]  # the next two holds fall inside the 2 s cooldown
    assert left == [5, 17, 29, 41]  # left arm up in a Y-pose and alone: pattern ignores the rest


def test_grammars_resolve_by_name_file_object_or_list(tmp_path):
    reg = bodypad.make_plugin_manager()
    (tmp_path / "g.toml").write_text(TOML)
    assert [g.name for g in resolve_grammars(None, registry=reg)] == ["default"]
    gs = resolve_grammars(["default", tmp_path / "g.toml", CallbackGrammar(lambda o, h: None, name="mine")], registry=reg)
    assert [g.name for g in gs] == ["default", "jumper", "mine"]
    with pytest.raises(GrammarError) as ei:
        resolve_grammars("defualt", registry=reg)
    assert "defualt" in str(ei.value) and "default" in str(ei.value)
    with pytest.raises(GrammarError):
        resolve_grammars(["default", "default"], registry=reg)


def test_a_raising_code_grammar_is_disabled_and_reported_once():
    def boom(obs, h):
        if obs.frame >= 2:
            raise RuntimeError("kaput")
        return "ping"

    good = CallbackGrammar(lambda o, h: "pong" if o.frame % 2 else None, name="good")
    engine = CommandEngine([CallbackGrammar(boom, name="boom"), good])
    types = []
    for i in range(6):
        types.append([(e.type, getattr(e, "name", getattr(e, "plugin", ""))) for e in
                      engine.step(Observation(frame=i, t=i / 25, tracked=True, joints=None, pose=REST))])
    flat = [x for f in types for x in f]
    assert flat.count(("plugin_disabled", "boom")) == 1
    assert ("command", "ping") in flat and flat.count(("command", "pong")) == 3
    assert len(good.seen) == 6 and len(engine.history) == 6


def test_wave_is_a_temporal_gesture_from_the_skeleton_history():
    from bodypad_default_grammar.plugin import WaveGrammar

    def hist(elev_fn, n=40):
        engine = CommandEngine([WaveGrammar()])
        fired = []
        for i in range(n):
            j = figure(right_arm=(elev_fn(i), 0))
            fired += [e.name for e in engine.step(Observation(frame=i, t=i / 25, tracked=True, joints=j, pose=None))]
        return fired

    assert hist(lambda i: 60 + 20 * np.sin(i / 25 * 2 * np.pi * 2.0)) == ["wave"]  # 2 Hz swing: one gesture
    assert hist(lambda i: 60.0) == []  # a raised, still hand is no wave


def test_release_stops_a_brief_misreading_from_repeating_a_command():
    poses = [Y_POSE] * 20 + [REST] * 3 + [Y_POSE] * 20 + [REST] * 10 + [Y_POSE] * 10
    plain = run(PatternGrammar(paper_grammar_spec(), InterpretConfig()), poses)
    held = run(PatternGrammar(paper_grammar_spec(), InterpretConfig(release_s=0.2)), poses)
    assert [f for f, _ in plain] == [8, 31, 61]
    assert [f for f, _ in held] == [8, 61]  # 3 frames (0.12 s) away is not leaving; 10 frames is


def test_a_gap_up_to_gap_s_does_not_break_a_hold():
    poses = [Y_POSE] * 5 + [None] * 2 + [Y_POSE] * 10
    assert run(PatternGrammar(paper_grammar_spec(), InterpretConfig()), poses) == [(7 + 8, "yes")]
    assert run(PatternGrammar(paper_grammar_spec(), InterpretConfig(gap_s=0.1)), poses) == [(8, "yes")]
