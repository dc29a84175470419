"""Extrinsic calibration on rendered views: floor-board world frame, chaining and bundle adjustment."""

import numpy as np
import pytest

from bodypad.calibration import Board, calibrate_extrinsics, detect_corners
from bodypad.camera import Camera
from bodypad.errors import BodypadInputError
from calib_scene import R_FLOOR, T_FLOOR, check_pose, intrinsics_only, render_board, ring_cameras, rot

BOARD = Board(7, 6, 0.12)


@pytest.fixture(scope="module")
def cams():
    return ring_cameras()


@pytest.fixture(scope="module")
def floor_views(cams):
    rng = np.random.default_rng(5)
    return {c: detect_corners(render_board(cam, BOARD, R_FLOOR, T_FLOOR, rng=rng), BOARD) for c, cam in enumerate(cams)}


def test_floor_board_seen_by_all_defines_the_world(cams, floor_views):
    res = calibrate_extrinsics(intrinsics_only(cams), [floor_views], BOARD)
    assert not res.chained
    found = [Camera.from_spec(s) for s in res.rig.cameras]
    for f, t in zip(found, cams):
        check_pose(f, t)
        # z up: cameras above the floor at their true heights; the board's first corner is the origin
        assert f.centre[2] == pytest.approx(t.centre[2], abs=0.01)
        assert np.allclose(f.project(np.zeros((1, 3)))[0], t.project(T_FLOOR[None])[0], atol=0.5)
        # world x runs along the board's first count
        x_true = T_FLOOR + R_FLOOR @ np.array([BOARD.square * 3, 0, 0])
        assert np.allclose(f.project(np.array([[BOARD.square * 3, 0, 0]]))[0], t.project(x_true[None])[0], atol=0.5)
    assert max(res.rms_px.values()) < 0.5
    assert res.rig.metadata["up"] == "z"


def test_cameras_without_a_shared_view_are_chained_and_bundle_adjusted(cams, floor_views):
    rng = np.random.default_rng(9)
    # floor view seen only by cameras 0 and 1; then boards held up between neighbouring pairs
    views = [{0: floor_views[0], 1: floor_views[1]}]
    C = len(cams)
    for pair in [(1, 2), (2, 3), (3, 0)]:
        a, b = (cams[i] for i in pair)
        mid = (a.centre + b.centre) / 2
        for k in range(3):
            target = np.array([0.0, 0.0, 0.9]) + 0.25 * np.array([np.cos(k), np.sin(k), 0.3 * k])
            facing = mid - target
            facing[2] = 0
            facing /= np.linalg.norm(facing)
            # board vertical, z towards the pair, x horizontal; tilted a little per view
            z = facing
            x = np.cross([0, 0, 1.0], z)
            x /= np.linalg.norm(x)
            y = np.cross(z, x)
            R_bw = rot(x, 10 * k - 10) @ np.stack([x, y, z], axis=1)
            t_bw = target - R_bw @ np.array([(BOARD.cols - 1) * BOARD.square / 2, (BOARD.rows - 1) * BOARD.square / 2, 0])
            seen = {}
            for i in pair:
                pts = detect_corners(render_board(cams[i], BOARD, R_bw, t_bw, rng=rng), BOARD)
                assert pts is not None
                seen[i] = pts
            views.append(seen)
    res = calibrate_extrinsics(intrinsics_only(cams), views, BOARD)
    assert res.chained
    for s, t in zip(res.rig.cameras, cams):
        check_pose(Camera.from_spec(s), t)
    assert max(res.rms_px.values()) < 0.5
    # bundle adjustment improves on chaining alone
    raw = calibrate_extrinsics(intrinsics_only(cams), views, BOARD, refine=False)
    assert np.mean(list(res.rms_px.values())) < np.mean(list(raw.rms_px.values()))


def test_a_camera_linked_to_nothing_is_an_input_error(cams, floor_views):
    views = [{0: floor_views[0], 1: floor_views[1]}]
    with pytest.raises(BodypadInputError, match="share no chain") as ei:
        calibrate_extrinsics(intrinsics_only(cams), views, BOARD)
    assert "cam_03" in str(ei.value) and "cam_04" in str(ei.value)


def test_a_board_that_looks_the_same_turned_round_cannot_define_a_world(cams, floor_views):
    with pytest.raises(BodypadInputError, match="one even and one odd"):
        calibrate_extrinsics(intrinsics_only(cams), [floor_views], Board(6, 8, 0.1))


def test_the_floor_view_must_be_seen(cams, floor_views):
    with pytest.raises(BodypadInputError, match="floor view"):
        calibrate_extrinsics(intrinsics_only(cams), [{}, floor_views], BOARD, floor_view=0)
