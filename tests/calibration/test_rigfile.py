"""Rig files: every supported format loads to the same Rig; everything wrong is a RigError naming file and field."""

import logging
from pathlib import Path

import cv2
import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bodypad.camera import Camera, CameraGroup
from bodypad.cli import main
from bodypad.errors import RigError, SourceError
from bodypad.io.rigfile import adapt_to_image_size, detect_format, load_rig, save_rig
from bodypad.models.camera import Rig
from calib_scene import make_camera

GOOD_CAMERA = """
[{key}]
name = "{name}"
size = [640.0, 480.0]
matrix = [[600.0, 0.0, 319.5], [0.0, 601.0, 239.5], [0.0, 0.0, 1.0]]
distortions = [-0.1, 0.01, 0.0, 0.0]
rotation = [0.1, -0.2, 0.3]
translation = [0.5, -0.1, 3.0]
fisheye = false
"""


def toml_rig(tmp_path: Path, text: str, name="rig.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def two_camera_text(**edits) -> str:
    text = GOOD_CAMERA.format(key="cam_01", name="cam_01") + GOOD_CAMERA.format(key="cam_02", name="cam_02")
    text += "\n[metadata]\nadjusted = false\n"
    for old, new in edits.items():
        text = text.replace(old.replace("__", " "), new, 1)
    return text


def a_rig() -> Rig:
    cams = [make_camera(f"cam_{k}", eye=[3 * np.cos(k), 3 * np.sin(k), 2.0], target=[0, 0, 1], dist=(-0.1, 0.02, 0.001, 0, 0.003))
            for k in range(3)]
    return CameraGroup(cams).to_rig({"note": "test"})


def test_save_then_load_is_the_same_rig(tmp_path):
    rig = a_rig()
    rig.cameras[1] = rig.cameras[1].model_copy(update={"device_id": "usb:046d:082d:sn:1234"})
    p = save_rig(rig, tmp_path / "out" / "rig.toml")
    back = load_rig(p)
    assert back.cameras == rig.cameras
    assert back.metadata["note"] == "test" and back.metadata["up"] == "z"
    assert detect_format(p) == "toml"


def test_lenient_about_unknown_keys_and_float_sizes(tmp_path, caplog):
    text = two_camera_text().replace('fisheye = false', 'fisheye = false\nvendor_thing = "x"', 1)
    with caplog.at_level(logging.DEBUG, logger="bodypad.io.rigfile"):
        rig = load_rig(toml_rig(tmp_path, "top_level_note = 3\n" + text))
    assert rig.names == ["cam_01", "cam_02"]
    assert rig.cameras[0].size == (640, 480)
    assert "vendor_thing" in caplog.text


def test_rotation_may_be_a_rotation_matrix(tmp_path):
    R, _ = cv2.Rodrigues(np.array([0.1, -0.2, 0.3]))
    text = two_camera_text().replace("rotation = [0.1, -0.2, 0.3]", f"rotation = {R.tolist()}", 1)
    rig = load_rig(toml_rig(tmp_path, text))
    assert np.allclose(rig.cameras[0].rotation, [0.1, -0.2, 0.3])


BAD_TOML = [
    ("missing matrix", {"matrix = [[600.0, 0.0, 319.5], [0.0, 601.0, 239.5], [0.0, 0.0, 1.0]]": ""}, "cam_01.matrix"),
    ("2x3 matrix", {"[0.0, 0.0, 1.0]]": "]"}, "cam_01.matrix"),
    ("nan distortion", {"distortions = [-0.1,": "distortions = [nan,"}, "cam_01.distortions"),
    ("7 distortions", {"distortions = [-0.1, 0.01, 0.0, 0.0]": "distortions = [1, 2, 3, 4, 5, 6, 7]"}, "cam_01.distortions"),
    ("inf translation", {"translation = [0.5,": "translation = [inf,"}, "cam_01.translation"),
    ("translation of 2", {"translation = [0.5, -0.1, 3.0]": "translation = [0.5, -0.1]"}, "cam_01.translation"),
    ("string in size", {"size = [640.0, 480.0]": 'size = ["640", 480]'}, "cam_01.size"),
    ("fractional size", {"size = [640.0, 480.0]": "size = [640.5, 480]"}, "cam_01.size"),
    ("non-rotation matrix", {"rotation = [0.1, -0.2, 0.3]": "rotation = [[1, 0, 0], [0, 2, 0], [0, 0, 1]]"}, "cam_01.rotation"),
    ("mirror matrix", {"rotation = [0.1, -0.2, 0.3]": "rotation = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]"}, "cam_01.rotation"),
    ("rotation alone", {"translation = [0.5, -0.1, 3.0]": ""}, "cam_01.translation"),
    ("duplicate names", {'name = "cam_02"': 'name = "cam_01"'}, "cam_02.name"),
    ("fisheye", {"fisheye = false": "fisheye = true"}, "cam_01.fisheye"),
    ("bad last row", {"[0.0, 0.0, 1.0]]": "[0.0, 0.0, 2.0]]"}, "cam_01.matrix"),
    ("negative focal", {"[[600.0,": "[[-600.0,"}, "cam_01.matrix"),
]


@pytest.mark.parametrize("what, edits, field", BAD_TOML, ids=[b[0] for b in BAD_TOML])
def test_wrong_toml_names_file_and_field_and_exits_2(tmp_path, capsys, what, edits, field):
    text = two_camera_text()
    for old, new in edits.items():
        assert old in text
        text = text.replace(old, new, 1)
    p = toml_rig(tmp_path, text)
    with pytest.raises(RigError) as ei:
        load_rig(p)
    assert ei.value.file == str(p)
    assert ei.value.field == field
    assert str(p) in str(ei.value) and field in str(ei.value)
    assert main(["calibrate", "convert", str(p), "--out", str(tmp_path / "o.toml")]) == 2
    err = capsys.readouterr().err
    assert str(p) in err and field in err and "Traceback" not in err


@pytest.mark.parametrize("text, needle", [
    ("[cam_01\nname = 1", "not valid TOML"),
    ("[metadata]\nadjusted = false\n", "no camera tables"),
])
def test_unreadable_or_empty_toml(tmp_path, text, needle):
    with pytest.raises(RigError, match=needle):
        load_rig(toml_rig(tmp_path, text))


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(RigError, match="file not found"):
        load_rig(tmp_path / "nope.toml")
    with pytest.raises(RigError, match="is a directory"):
        load_rig(tmp_path)


# --- OpenCV FileStorage -------------------------------------------------------------------


def write_opencv(path: Path, cams: list[Camera], *, style: str):
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    for cam in cams:
        if len(cams) > 1:
            fs.startWriteStruct(cam.name, cv2.FILE_NODE_MAP)
        fs.write("image_width", cam.size[0])
        fs.write("image_height", cam.size[1])
        fs.write("camera_matrix", cam.K)
        fs.write("dist_coeffs", cam.dist.reshape(1, -1))
        if style == "R":
            fs.write("R", cam.R)
            fs.write("T", cam.t.reshape(3, 1))
        else:
            fs.write("rvec", cam.rvec.reshape(3, 1))
            fs.write("tvec", cam.t.reshape(3, 1))
        if len(cams) > 1:
            fs.endWriteStruct()
    fs.release()


@pytest.mark.parametrize("suffix", [".yml", ".xml"])
@pytest.mark.parametrize("style", ["R", "rvec"])
def test_opencv_filestorage_loads_to_the_same_cameras(tmp_path, suffix, style):
    group = CameraGroup.from_rig(a_rig())
    p = tmp_path / f"calib{suffix}"
    write_opencv(p, list(group), style=style)
    assert detect_format(p) == "opencv"
    rig = load_rig(p)
    assert rig.names == group.names
    X = np.random.default_rng(0).uniform([-1, -1, 0], [1, 1, 2], (200, 3))
    assert np.nanmax(np.abs(CameraGroup.from_rig(rig).project(X) - group.project(X))) < 1e-6
    one = tmp_path / f"one{suffix}"
    write_opencv(one, [group[0]], style=style)
    assert np.allclose(CameraGroup.from_rig(load_rig(one)).project(X)[0], group[0].project(X))


def test_opencv_non_rotation_and_missing_fields(tmp_path):
    cam = CameraGroup.from_rig(a_rig())[0]
    p = tmp_path / "bad.yml"
    bent = Camera.from_parts(name="c", size=cam.size, K=cam.K, dist=cam.dist, R=cam.R * 1.1, t=cam.t)
    write_opencv(p, [bent], style="R")
    with pytest.raises(RigError, match="not a rotation") as ei:
        load_rig(p)
    assert ei.value.field == "R" and ei.value.file == str(p)
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
    fs.write("camera_matrix", cam.K)
    fs.write("dist_coeffs", cam.dist)
    fs.release()
    with pytest.raises(RigError) as ei:
        load_rig(p)
    assert ei.value.field == "image_width"
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
    fs.write("camera_matrix", np.eye(2))
    fs.release()
    with pytest.raises(RigError) as ei:
        load_rig(p)
    assert ei.value.field == "camera_matrix" and "3×3" in str(ei.value)


# --- Qualisys ------------------------------------------------------------------------------

QCA = """<?xml version='1.0' encoding='ASCII'?>
<calibration type="regular"><cameras>
<camera active="1" serial="c1" viewrotation="0">
  <fov_video bottom="479" left="0" right="639" top="0"/>
  <transform r11="1" r12="0" r13="0" r21="0" r22="0" r23="1" r31="0" r32="-1" r33="0" x="0" y="-3000" z="1000"/>
  <intrinsic centerPointU="20448" centerPointV="15328" focalLengthU="38400" focalLengthV="38400"
    radialDistortion1="-0.05" radialDistortion2="0.1" radialDistortion3="0" tangentalDistortion1="0.001" tangentalDistortion2="0"/>
</camera></cameras></calibration>
"""


def test_qualisys_conventions(tmp_path):
    p = tmp_path / "c.qca.txt"
    p.write_text(QCA)
    rig = load_rig(p)
    cam = Camera.from_spec(rig.cameras[0])
    assert rig.names == ["c1"] and cam.size == (640, 480)
    assert np.allclose(cam.K, [[600, 0, 319.5], [0, 600, 239.5], [0, 0, 1]])
    assert np.allclose(cam.centre, [0, -3, 1])  # millimetres → metres
    assert cam.dist.tolist() == [-0.05, 0.1, 0.001, 0.0, 0.0]  # undivided (see docs/calibration.md)
    # M rows: camera x = world x, camera "up" = world z, looking along +y: the OpenCV camera looks along +y, image y down
    uv = cam.project(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.5]]))
    assert np.allclose(uv[0], [319.5, 239.5]) and uv[1][1] < uv[0][1]


@pytest.mark.parametrize("old, new, field", [
    ('focalLengthU="38400"', "", "cameras.camera[1] (c1).intrinsic.focalLengthU"),
    ('r22="0"', 'r22="0.5"', "cameras.camera[1] (c1).transform"),
    ('x="0"', 'x="nan"', "cameras.camera[1] (c1).transform.x"),
    ('<fov_video bottom="479" left="0" right="639" top="0"/>', "", "cameras.camera[1] (c1).fov_video"),
    ('viewrotation="0"', 'viewrotation="90"', "cameras.camera[1] (c1).viewrotation"),
])
def test_qualisys_errors_name_the_field(tmp_path, old, new, field):
    p = tmp_path / "c.qca.txt"
    assert old in QCA
    p.write_text(QCA.replace(old, new))
    with pytest.raises(RigError) as ei:
        load_rig(p)
    assert ei.value.field == field and ei.value.file == str(p)


# --- image size differing from the calibration ------------------------------------------------


def test_codec_padding_keeps_the_camera_matrix_and_warns(caplog):
    spec = a_rig().cameras[0].model_copy(update={"size": (1088, 1920)})
    with caplog.at_level(logging.WARNING):
        got = adapt_to_image_size(spec, (1080, 1920), source="cam01.mp4")
    assert got.size == (1080, 1920) and got.matrix == spec.matrix
    assert "1080x1920" in caplog.text and "1088x1920" in caplog.text
    assert adapt_to_image_size(spec, (1088, 1920)) is spec


def test_a_resolution_change_scales_the_camera_matrix(caplog):
    spec = a_rig().cameras[0]
    small = adapt_to_image_size(spec, (320, 240))
    X = np.random.default_rng(1).uniform([-1, -1, 0.5], [1, 1, 2], (50, 3))
    uv_big = Camera.from_spec(spec).project(X)
    uv_small = Camera.from_spec(small).project(X)
    # pixel centres: u' = (u + 0.5)·s − 0.5
    assert np.allclose(uv_small, (uv_big + 0.5) * 0.5 - 0.5)
    with pytest.raises(SourceError) as ei:
        adapt_to_image_size(spec, (640, 640))
    assert ei.value.field == f"{spec.name}.size"


# --- any garbage in a camera table is a RigError, never a crash ---------------------------------

_scalars = st.one_of(st.integers(-5, 5000), st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
                     st.text(max_size=4))
_values = st.recursive(_scalars, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=3), inner, max_size=2),
                       max_leaves=12)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(field=st.sampled_from(["name", "size", "matrix", "distortions", "rotation", "translation", "fisheye", "device_id"]),
       value=_values)
def test_any_bad_field_value_is_a_rig_error(tmp_path, field, value):
    good = {"name": "c", "size": [640, 480], "matrix": [[600.0, 0, 320], [0, 600.0, 240], [0, 0, 1]],
            "distortions": [0.0, 0, 0, 0], "rotation": [0.1, 0, 0], "translation": [0, 0, 3.0], "fisheye": False}
    good[field] = value
    p = tmp_path / "fuzz.toml"
    try:
        p.write_text(tomli_w.dumps({"cam_01": good}))
    except (TypeError, ValueError):
        return  # not representable in TOML (e.g. mixed nesting tomli_w refuses)
    try:
        rig = load_rig(p)
    except RigError as exc:
        assert exc.file == str(p)
        assert exc.field and exc.field.startswith("cam_01")
    else:
        cam = Camera.from_spec(rig.cameras[0])
        assert np.all(np.isfinite(cam.K)) and cam.size[0] > 0
