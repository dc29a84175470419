"""Row 1: malformed rig / calibration / grammar / config files → a typed error naming file, field,
expected vs got; on the command line exit 2 with one line on stderr and no traceback.

Rig files (interchange) ignore unknown keys; pad config and grammar files (bodypad's own) reject them.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

import bodypad
from bodypad.errors import ConfigError, GrammarError, RigError
from bodypad.io.rigfile import load_rig, save_rig
from bodypad.models.config import load_config
from bodypad.pipeline.grammars import load_grammar_spec
from bodypad.synthetic.rig import make_rig
from .helpers import assert_input_error

GOOD_CAM = """
[cam_01]
name = "cam_01"
size = [640, 480]
matrix = [[600.0, 0.0, 319.5], [0.0, 600.0, 239.5], [0.0, 0.0, 1.0]]
distortions = [0.0, 0.0, 0.0, 0.0]
rotation = [0.0, 0.0, 0.0]
translation = [0.0, 0.0, 3.0]
fisheye = false
"""

# (file bytes, words the one-line message must contain besides the file name)
RIG_CASES = {
    "malformed": (b"[cam_01\nname = 'x'\n", ["TOML"]),
    "wrong_type": (GOOD_CAM.replace('size = [640, 480]', 'size = "640x480"').encode(), ["cam_01.size"]),
    "missing_field": (GOOD_CAM.replace("matrix = [[600.0, 0.0, 319.5], [0.0, 600.0, 239.5], [0.0, 0.0, 1.0]]\n", "").encode(),
                      ["cam_01.matrix", "missing"]),
    "non_finite": (GOOD_CAM.replace("translation = [0.0, 0.0, 3.0]", "translation = [0.0, nan, 3.0]").encode(),
                   ["cam_01.translation", "finite"]),
    "not_utf8": (b"\xff\xfe\x00[\x81\x82 = \xc3(\n", []),
    "empty": (b"", []),
    "huge": (b"#" + b"x" * (3 << 20) + b"\n[[[\n", []),
    "not_a_rotation": (GOOD_CAM.replace("rotation = [0.0, 0.0, 0.0]", "rotation = [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 2.0]]").encode(),
                       ["cam_01.rotation"]),
}


@pytest.mark.parametrize("case", sorted(RIG_CASES))
def test_bad_rig_file_is_a_typed_error_and_cli_exit_2(case, tmp_path, cli):
    data, words = RIG_CASES[case]
    path = tmp_path / f"{case}.toml"
    path.write_bytes(data)
    with pytest.raises(RigError) as info:
        load_rig(path)
    assert info.value.file == str(path)
    line = assert_input_error(cli("calibrate", "convert", path, "--out", tmp_path / "out.toml"), str(path), *words)
    assert not (tmp_path / "out.toml").exists()
    # the pad refuses it the same way, before any thread starts
    with pytest.raises(RigError):
        bodypad.open("synthetic://?seconds=1", rig=path)
    assert line.startswith("bodypad calibrate: error:")


def test_rig_file_unknown_keys_are_ignored_interchange(tmp_path):
    path = tmp_path / "rig.toml"
    path.write_text(GOOD_CAM + 'lens_brand = "acme"\n[cam_01.extra]\nfoo = 1\n[metadata]\ntool = "other"\n', encoding="utf-8")
    rig = load_rig(path)
    assert rig.names == ["cam_01"]


def test_wrong_number_of_distortions_names_expected_and_got(tmp_path, cli):
    path = tmp_path / "rig.toml"
    path.write_text(GOOD_CAM.replace("distortions = [0.0, 0.0, 0.0, 0.0]", "distortions = [0.0, 0.0]"), encoding="utf-8")
    line = assert_input_error(cli("calibrate", "convert", path, "--out", tmp_path / "o.toml"), "cam_01.distortions")
    assert "expected" in line and "got" in line


CONFIG_CASES = {
    "malformed": ("bad.toml", b"[carve\nvoxel_m = 0.02\n", ["TOML"]),
    "wrong_type": ("bad.toml", b"[carve]\nvoxel_m = \"fine\"\n", ["carve.voxel_m"]),
    "out_of_range": ("bad.json", json.dumps({"carve": {"voxel_m": 5.0}}).encode(), ["carve.voxel_m"]),
    "non_finite": ("bad.toml", b"[interpret]\nhold_s = inf\n", ["interpret.hold_s"]),
    "unknown_key": ("bad.toml", b"[carve]\nvoxel_mm = 20\n", ["carve.voxel_mm", "unknown key"]),
    "unknown_section": ("bad.json", b'{"carving": {}}', ["carving", "unknown key"]),
    "not_utf8": ("bad.toml", b"[carve]\nvoxel_m = 0.02 # \xff\xfe\n", ["UTF-8"]),
    "empty": ("bad.toml", b"  \n", ["empty"]),
    "huge": ("bad.toml", b"# " + b"x" * (2 << 20) + b"\n", ["too large"]),
    "not_a_table": ("bad.json", b"[1, 2, 3]", ["top level"]),
}


@pytest.mark.parametrize("case", sorted(CONFIG_CASES))
def test_bad_pad_config_is_a_typed_error_and_cli_exit_2(case, tmp_path, cli, recording):
    name, data, words = CONFIG_CASES[case]
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert info.value.file == str(path)
    with pytest.raises(ConfigError):
        bodypad.open("synthetic://?seconds=1", config=path)
    out = tmp_path / "out.jsonl"
    args = ["track", "--calibration", recording.rig, "--out", out, "--config", path, "--quiet"]
    for v in recording.videos:
        args += ["--video", v]
    assert_input_error(cli(*args), str(path), *words)
    assert not out.exists()


GRAMMAR_GOOD = {"name": "g", "commands": [{"name": "yes", "pattern": {"left_arm": "up"}}]}
GRAMMAR_CASES = {
    "malformed": ("g.toml", b"name = \n", ["TOML"]),
    "wrong_type": ("g.json", json.dumps({**GRAMMAR_GOOD, "commands": "yes"}).encode(), ["commands"]),
    "bad_value": ("g.json", json.dumps({"name": "g", "commands": [{"name": "yes", "pattern": {"left_arm": "high"}}]}).encode(),
                  ["commands.0.pattern.left_arm"]),
    "bad_command_name": ("g.json", json.dumps({"name": "g", "commands": [{"name": "Jump Left", "pattern": {"torso": "up"}}]}).encode(),
                         ["commands.0.name"]),
    "missing_field": ("g.json", json.dumps({"name": "g", "commands": [{"name": "yes"}]}).encode(),
                      ["commands.0.pattern", "missing"]),
    "non_finite": ("g.toml", b'name = "g"\n[[commands]]\nname = "yes"\npattern = {left_arm = "up"}\nhold_s = nan\n',
                   ["commands.0.hold_s"]),
    "unknown_key": ("g.json", json.dumps({**GRAMMAR_GOOD, "comands": []}).encode(), ["comands", "unknown key"]),
    "not_utf8": ("g.toml", b'name = "g\xe9"\n', ["UTF-8"]),
    "empty": ("g.json", b"", ["empty"]),
    "huge": ("g.json", b" " * (2 << 20) + b"{}", ["too large"]),
    "wrong_suffix": ("g.py", b"name = 'g'\n", [".toml or .json"]),
}


@pytest.mark.parametrize("case", sorted(GRAMMAR_CASES))
def test_bad_grammar_file_is_a_typed_error_and_cli_exit_2(case, tmp_path, cli, recording):
    name, data, words = GRAMMAR_CASES[case]
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(GrammarError) as info:
        load_grammar_spec(path)
    assert info.value.file == str(path)
    with pytest.raises(GrammarError):
        bodypad.open("synthetic://?seconds=1", grammar=str(path))
    out = tmp_path / "out.jsonl"
    args = ["track", "--calibration", recording.rig, "--out", out, "--grammar", path, "--quiet"]
    for v in recording.videos:
        args += ["--video", v]
    assert_input_error(cli(*args), str(path), *words)
    assert not out.exists()


def test_missing_file_names_it(tmp_path, cli):
    path = tmp_path / "nowhere.toml"
    assert_input_error(cli("calibrate", "convert", path, "--out", tmp_path / "o.toml"), str(path), "not found")


def test_a_written_rig_reads_back(tmp_path):
    """The negative cases above are not vacuous: the same loader reads a good file."""
    rig = make_rig(2, (64, 48))
    back = load_rig(save_rig(rig, tmp_path / "rig.toml"))
    assert back.names == rig.names
    assert all(math.isclose(a.matrix[0][0], b.matrix[0][0]) for a, b in zip(rig.cameras, back.cameras))
