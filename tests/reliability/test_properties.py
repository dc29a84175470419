"""Property tests: every file parser and the grammar matcher take arbitrary input without crashing.

Each either returns its model or raises its typed :class:`BodypadInputError`
subclass (RigError, ConfigError, GrammarError, MotionError) — never another
exception.
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import numpy as np
import tomli_w
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from bodypad.errors import ConfigError, GrammarError, MotionError, RigError
from bodypad.io.motion import load_motion
from bodypad.io.rigfile import load_rig
from bodypad.models.camera import Rig
from bodypad.models.config import PadConfig, load_config
from bodypad.models.grammar import GrammarSpec
from bodypad.models.pose import POSE_KEYS, Pose
from bodypad.models.skeleton import JOINT_NAMES
from bodypad.pipeline.grammars import Observation, PatternGrammar, load_grammar_spec
from bodypad.pipeline.interpret import Interpreter

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12))
json_values = st.recursive(scalars, lambda ch: st.one_of(st.lists(ch, max_size=5),
                                                        st.dictionaries(st.text(max_size=8), ch, max_size=5)),
                           max_leaves=25)


def _write(data: bytes, suffix: str) -> Path:
    d = Path(tempfile.mkdtemp(prefix="bodypad-prop-"))
    p = d / f"f{suffix}"
    p.write_bytes(data)
    return p


# --- rig files, all formats -------------------------------------------------------------------

RIG_HEADS = [b"", b"[cam_01]\n", b"<calibration>", b"<?xml version='1.0'?><opencv_storage>", b"%YAML:1.0\n---\n",
             b"\xef\xbb\xbf[cam_01]\nname = 'a'\n"]


@SETTINGS
@given(head=st.sampled_from(RIG_HEADS), body=st.binary(max_size=400),
       suffix=st.sampled_from([".toml", ".qca.txt", ".xml", ".yml", ".yaml", ""]))
def test_rig_loader_takes_any_bytes(head, body, suffix):
    path = _write(head + body, suffix)
    try:
        assert isinstance(load_rig(path), Rig)
    except RigError as exc:
        assert exc.file == str(path)


camera_values = st.fixed_dictionaries(
    {},
    optional={
        "name": st.one_of(st.text(max_size=6), st.integers()),
        "size": st.one_of(st.lists(st.one_of(st.integers(-5, 5000), st.floats()), max_size=3), scalars),
        "matrix": st.one_of(st.lists(st.lists(st.floats(-1e4, 1e4) | st.just(float("nan")), max_size=4), max_size=4),
                            scalars),
        "distortions": st.one_of(st.lists(st.floats(allow_nan=True), max_size=6), scalars),
        "rotation": st.one_of(st.lists(st.floats(-4, 4), max_size=4),
                              st.lists(st.lists(st.floats(-2, 2), min_size=3, max_size=3), min_size=3, max_size=3)),
        "translation": st.one_of(st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4), scalars),
        "fisheye": st.one_of(st.booleans(), scalars),
        "extra": scalars,
    },
)


def _tomlable(v):
    if isinstance(v, dict):
        return {str(k): _tomlable(x) for k, x in v.items() if x is not None}
    if isinstance(v, list):
        return [_tomlable(x) for x in v if x is not None]
    return v


@SETTINGS
@given(cams=st.dictionaries(st.sampled_from(["cam_01", "cam_02", "metadata", "x"]), camera_values, max_size=3))
def test_rig_loader_takes_any_toml_structure(cams):
    try:
        text = tomli_w.dumps(_tomlable(cams))
    except (TypeError, ValueError):
        assume(False)
    path = _write(text.encode(), ".toml")
    try:
        rig = load_rig(path)
    except RigError:
        return
    for cam in rig.cameras:  # what loads is a usable camera
        assert np.all(np.isfinite(np.asarray(cam.matrix, float)))


# --- pad config ---------------------------------------------------------------------------------


@SETTINGS
@given(body=st.binary(max_size=300), suffix=st.sampled_from([".toml", ".json"]))
def test_config_loader_takes_any_bytes(body, suffix):
    path = _write(body, suffix)
    try:
        assert isinstance(load_config(path), PadConfig)
    except ConfigError as exc:
        assert exc.file == str(path)


config_like = st.dictionaries(
    st.sampled_from(["capture", "segment", "carve", "fit", "interpret", "event_queue_size", "frame_queue_size", "x"]),
    st.one_of(json_values, st.dictionaries(st.sampled_from(["voxel_m", "hold_s", "tolerance", "method", "fps", "y"]),
                                           scalars, max_size=3)),
    max_size=4)


@SETTINGS
@given(data=config_like)
def test_config_loader_takes_any_structure(data):
    path = _write(json.dumps(data, allow_nan=True).encode(), ".json")
    try:
        cfg = load_config(path)
    except ConfigError:
        return
    assert math.isfinite(cfg.carve.voxel_m) and math.isfinite(cfg.interpret.hold_s)
    try:
        load_config(data)
    except ConfigError:
        raise AssertionError("the same data loads from a file but not from a dict")


# --- grammar files --------------------------------------------------------------------------------

values = st.sampled_from(["up", "side", "down", "forward", "*", "UP", "", "left"])
pattern_like = st.one_of(st.dictionaries(st.sampled_from(list(POSE_KEYS) + ["head"]), values, max_size=5),
                         st.lists(values, max_size=6), scalars)
rule_like = st.fixed_dictionaries({}, optional={
    "name": st.one_of(st.sampled_from(["yes", "exit", "jump-left", "Jump", "a--b", ""]), st.text(max_size=5)),
    "pattern": pattern_like,
    "hold_s": st.one_of(st.floats(allow_nan=True, allow_infinity=True), scalars),
    "cooldown_s": scalars,
    "description": scalars,
    "when": scalars,
})
grammar_like = st.fixed_dictionaries({}, optional={
    "name": st.one_of(st.sampled_from(["g", "my-game", "My Game"]), st.text(max_size=5)),
    "description": scalars,
    "commands": st.one_of(st.lists(rule_like, max_size=4), scalars),
    "code": scalars,
})


@SETTINGS
@given(body=st.binary(max_size=300), suffix=st.sampled_from([".toml", ".json"]))
def test_grammar_loader_takes_any_bytes(body, suffix):
    path = _write(body, suffix)
    try:
        assert isinstance(load_grammar_spec(path), GrammarSpec)
    except GrammarError as exc:
        assert exc.file == str(path)


@SETTINGS
@given(data=grammar_like, fmt=st.sampled_from(["json", "toml"]))
def test_grammar_loader_takes_any_structure(data, fmt):
    if fmt == "json":
        raw = json.dumps(data, allow_nan=True).encode()
    else:
        try:
            raw = tomli_w.dumps(_tomlable(data)).encode()
        except (TypeError, ValueError):
            assume(False)
    path = _write(raw, "." + fmt)
    try:
        spec = load_grammar_spec(path)
    except GrammarError:
        return
    assert spec.commands and all(r.name for r in spec.commands)


# --- motion files ---------------------------------------------------------------------------------

BVH_HEAD = b"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"


@SETTINGS
@given(head=st.sampled_from([b"", b'{"fps": 25, "frames": [', BVH_HEAD, b"HIERARCHY\n"]), body=st.binary(max_size=300),
       suffix=st.sampled_from([".json", ".bvh"]))
def test_motion_loader_takes_any_bytes(head, body, suffix):
    path = _write(head + body, suffix)
    try:
        fps, joints = load_motion(path)
    except MotionError:
        return
    assert fps > 0 and joints.shape[1:] == (15, 3) and np.all(np.isfinite(joints))


point = st.one_of(st.lists(st.floats(-5, 5) | st.just(float("nan")), min_size=0, max_size=4), scalars)


@SETTINGS
@given(fps=scalars, frames=st.one_of(scalars, st.lists(
    st.one_of(scalars, st.dictionaries(st.sampled_from(JOINT_NAMES), point, max_size=15),
              st.fixed_dictionaries({n: st.lists(st.floats(-3, 3), min_size=3, max_size=3) for n in JOINT_NAMES})),
    max_size=3)))
def test_motion_loader_takes_any_json_structure(fps, frames):
    path = _write(json.dumps({"fps": fps, "frames": frames}, allow_nan=True).encode(), ".json")
    try:
        out_fps, joints = load_motion(path)
    except MotionError:
        return
    assert out_fps > 0 and len(joints) == len(frames) and np.all(np.isfinite(joints))


# --- the grammar matcher ------------------------------------------------------------------------

poses = st.builds(lambda ll, rl, la, ra, t: Pose(left_leg=ll, right_leg=rl, left_arm=la, right_arm=ra, torso=t),
                  *[st.sampled_from(["up", "side", "down"])] * 4, st.sampled_from(["up", "forward"]))
good_rules = st.lists(st.fixed_dictionaries({
    "pattern": st.dictionaries(st.sampled_from(POSE_KEYS[:4]), st.sampled_from(["up", "side", "down"]), min_size=1),
    "hold_s": st.floats(0, 2), "cooldown_s": st.floats(0, 3)}), min_size=1, max_size=3)


@SETTINGS
@given(rules=good_rules, seq=st.lists(st.one_of(st.none(), poses), max_size=60),
       dts=st.lists(st.floats(0.0, 0.5), min_size=60, max_size=60))
def test_pattern_grammar_never_crashes_and_fires_only_on_its_pattern(rules, seq, dts):
    spec = GrammarSpec(name="prop", commands=[{"name": f"c{i}", **r} for i, r in enumerate(rules)])
    g = PatternGrammar(spec)
    t = 0.0
    for i, pose in enumerate(seq):
        t += dts[i]
        fired = g.update(Observation(frame=i, t=t, tracked=pose is not None, joints=None, pose=pose))
        for ev in fired:
            rule = spec.commands[int(ev.name[1:])]
            assert rule.pattern.matches(pose)


@SETTINGS
@given(joints=st.lists(st.one_of(st.none(), st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32),
                                                      min_size=45, max_size=45)), max_size=20))
def test_interpreter_takes_any_joints(joints):
    from bodypad.pipeline.grammars import paper_grammar_spec

    interp = Interpreter(None, [PatternGrammar(paper_grammar_spec())])
    for i, j in enumerate(joints):
        arr = None if j is None else np.asarray(j, float).reshape(15, 3)
        pose, events = interp.step(i, i / 25.0, arr, tracked=arr is not None)
        assert pose is None or isinstance(pose, Pose)
