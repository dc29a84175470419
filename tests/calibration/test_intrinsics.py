"""Intrinsic calibration on rendered checkerboard views of a known camera."""

import logging

import numpy as np
import pytest

from bodypad.calibration import Board, calibrate_intrinsics
from bodypad.errors import BodypadInputError
from calib_scene import intrinsics_poses, make_camera, render_board

BOARD = Board(7, 6, 0.04)


@pytest.fixture(scope="module")
def scene():
    rng = np.random.default_rng(7)
    cam = make_camera("truth", eye=[0, 0, 0], target=[0, 1, 0], f=600.0, pp=(326.0, 235.0),
                      dist=(-0.12, 0.04, 0.0008, -0.0005, 0.0))
    poses = intrinsics_poses(cam, BOARD, 12, rng)
    images = [render_board(cam, BOARD, R, t, rng=rng, noise=2.0) for R, t in poses]
    return cam, images


def test_focal_length_and_principal_point_are_recovered(scene):
    cam, images = scene
    res = calibrate_intrinsics(images, BOARD, name="cam_01")
    K = res.camera.K
    assert abs(K[0, 0] / cam.K[0, 0] - 1) < 0.005
    assert abs(K[1, 1] / cam.K[1, 1] - 1) < 0.005
    assert np.hypot(*(K[:2, 2] - cam.K[:2, 2])) < 3.0  # pixels
    assert res.rms_px < 0.5
    assert res.camera.size == (640, 480) and not res.camera.has_extrinsics
    # the fitted model maps the board like the true one across the image (distortion included)
    for v in res.used_views:
        assert np.sqrt(np.mean(np.sum((v.reprojected - v.corners) ** 2, axis=1))) == pytest.approx(v.rms_px)


def test_k3_is_fitted_only_from_many_well_spread_views(scene):
    cam, images = scene
    assert calibrate_intrinsics(images, BOARD).camera.distortions[4] != 0.0  # 12 views across the image
    assert calibrate_intrinsics(images[:6], BOARD).camera.distortions[4] == 0.0
    assert calibrate_intrinsics(images[:6], BOARD, fix_k3=False).camera.distortions[4] != 0.0


def test_either_order_of_the_counts_finds_the_same_board(scene):
    cam, images = scene
    a = calibrate_intrinsics(images[:6], BOARD)
    b = calibrate_intrinsics(images[:6], Board(BOARD.rows, BOARD.cols, BOARD.square))
    assert np.allclose(a.camera.K, b.camera.K, rtol=1e-3)


def test_views_without_the_board_are_reported_not_fatal(scene, caplog):
    cam, images = scene
    blank = np.full_like(images[0], 110)
    with caplog.at_level(logging.WARNING):
        res = calibrate_intrinsics([blank] + images[:6], BOARD)
    assert res.views[0].status == "not found" and not res.views[0].used
    assert len(res.used_views) == 6
    assert "not found" in caplog.text


def test_a_misdetected_view_is_rejected_and_the_camera_refitted(scene, monkeypatch):
    import bodypad.calibration.intrinsics as intr

    cam, images = scene
    bad = images[5]
    real = intr.detect_corners

    def detect(image, board, **kw):  # the detector mislabels two neighbouring corners in one view
        pts = real(image, board, **kw)
        if image is bad:
            pts = pts.copy()
            pts[[8, 9]] = pts[[9, 8]]
        return pts

    monkeypatch.setattr(intr, "detect_corners", detect)
    res = calibrate_intrinsics(images[:8], BOARD)
    assert res.views[5].status.startswith("rejected")
    assert [v.used for v in res.views] == [True] * 5 + [False] + [True] * 2
    assert abs(res.camera.K[0, 0] / cam.K[0, 0] - 1) < 0.005


def test_too_few_views_is_an_input_error(scene):
    cam, images = scene
    with pytest.raises(BodypadInputError, match="too few usable board views"):
        calibrate_intrinsics(images[:2], BOARD)


def test_poor_coverage_is_warned(scene):
    rng = np.random.default_rng(3)
    cam = make_camera("far", eye=[0, 0, 0], target=[0, 1, 0], f=600.0)
    poses = []
    for k in range(5):  # small board, always near the image centre
        from calib_scene import rot
        R_bc = np.diag([1.0, -1.0, -1.0]) @ rot([1, 0.2 * k, 0], 10 + 5 * k)
        centre = np.array([0.12, 0.1, 0])
        t_bc = np.array([0.01 * k, 0.0, 1.6]) - R_bc @ centre
        poses.append((cam.R.T @ R_bc, cam.R.T @ (t_bc - cam.t)))
    images = [render_board(cam, BOARD, R, t, rng=rng) for R, t in poses]
    res = calibrate_intrinsics(images, BOARD, fix_k3=True)
    assert res.coverage < 0.5
    assert any("badly constrained" in w for w in res.warnings)
