import math

import pytest

from bodypad.errors import ConfigError, RigError
from bodypad.models import BodyDimensions, Pose, Rig, SkeletonFrame, VoxelGridSpec
from bodypad.models.base import validate_model
from bodypad.models.camera import CameraSpec
from bodypad.models.config import PadConfig, load_config

CAM = dict(name="a", size=[640.0, 480.0], matrix=[[500, 0, 320], [0, 500, 240], [0, 0, 1]],
           distortions=[0, 0, 0, 0], rotation=[0, 0, 0], translation=[0, 0, 2])


def test_interchange_is_lenient_about_keys_and_number_types():
    c = CameraSpec.model_validate({**CAM, "unknown_key": 3})
    assert c.size == (640, 480)


@pytest.mark.parametrize("bad, field", [
    ({"matrix": [[1, 0], [0, 1]]}, "matrix"),
    ({"matrix": [[500, 0, 320], [0, math.nan, 240], [0, 0, 1]]}, "matrix"),
    ({"distortions": [0, 0, 0]}, "distortions"),
    ({"size": [640.5, 480]}, "size"),
    ({"translation": [0, 0, math.inf]}, "translation"),
])
def test_bad_camera_fields_are_named(bad, field):
    with pytest.raises(RigError) as ei:
        validate_model(CameraSpec, {**CAM, **bad}, file="rig.toml", prefix="cam_01", error=RigError)
    assert "rig.toml" in str(ei.value) and f"cam_01.{field}" in str(ei.value)


def test_duplicate_camera_names_rejected():
    with pytest.raises(RigError, match="duplicated"):
        validate_model(Rig, {"cameras": [CAM, CAM]}, file="r.toml", error=RigError)


def test_own_files_are_strict(tmp_path):
    p = tmp_path / "pad.toml"
    p.write_text("[carve]\nvoxel_mm = 20\n")
    with pytest.raises(ConfigError, match=r"pad.toml: carve.voxel_mm: unknown key"):
        load_config(p)
    assert load_config(None) == PadConfig()


def test_config_file_errors_name_the_file(tmp_path):
    p = tmp_path / "empty.toml"
    p.write_bytes(b"")
    with pytest.raises(ConfigError, match="empty"):
        load_config(p)
    p.write_bytes(b"\xff\xfe[")
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_config(p)


def test_grid_shape_and_centres():
    g = VoxelGridSpec(lo=(-1, -1, 0), hi=(1, 1, 2.2), voxel_m=0.02)
    assert g.shape == (100, 100, 110)
    c = g.centres()
    assert c.shape == (g.count, 3)
    assert c[0].tolist() == pytest.approx([-0.99, -0.99, 0.01])


def test_body_proportions_follow_the_paper():
    b = BodyDimensions.from_stature(1.6)
    assert b.head_radius_m == pytest.approx(0.1)
    assert b.torso_length_m == pytest.approx(0.6)
    assert b.thigh_length_m == b.calf_length_m == pytest.approx(0.4)


def test_skeleton_round_trip():
    import numpy as np

    j = np.arange(45, dtype=float).reshape(15, 3)
    f = SkeletonFrame.from_array(3, 0.12, j)
    np.testing.assert_array_equal(f.array(), j)
    assert SkeletonFrame.from_array(4, 0.16, None).joints == {}
    assert Pose(left_leg="down", right_leg="down", left_arm="up", right_arm="up", torso="up").as_tuple()[2] == "up"
