"""The real Pose2Sim demo calibration: checkerboard intrinsics vs Qualisys, and the two files agreeing."""

import dataclasses

import numpy as np
import pytest

from bodypad.calibration import Board, calibrate_intrinsics
from bodypad.camera import Camera, CameraGroup
from bodypad.io.rigfile import load_rig

pytestmark = pytest.mark.realdata
BOARD = Board(4, 7, 0.06)  # the demo's Config.toml: 4×7 inner corners, 60 mm


@pytest.fixture(scope="module")
def qualisys(pose2sim_demo):
    return load_rig(pose2sim_demo / "calibration" / "Calib.qca.txt")


@pytest.fixture(scope="module")
def fitted(pose2sim_demo):
    out = {}
    for k in range(1, 5):
        files = sorted((pose2sim_demo / "calibration" / "intrinsics" / f"int_cam{k:02d}_img").glob("*.jpg"))
        out[k] = calibrate_intrinsics(files, BOARD, name=f"cam{k:02d}")
    return out


def test_checkerboard_focal_lengths_within_1_percent_of_qualisys(fitted, qualisys):
    for k, res in fitted.items():
        K, Kq = res.camera.K, qualisys.cameras[k - 1].K
        assert res.camera.size == qualisys.cameras[k - 1].size
        assert abs(K[0, 0] / Kq[0, 0] - 1) < 0.01, f"cam{k:02d} fx {K[0, 0]:.1f} vs {Kq[0, 0]:.1f}"
        assert abs(K[1, 1] / Kq[1, 1] - 1) < 0.01, f"cam{k:02d} fy {K[1, 1]:.1f} vs {Kq[1, 1]:.1f}"
        assert res.rms_px < 0.5


def distortion_shift_px(cam: Camera, dist, uv: np.ndarray) -> np.ndarray:
    """(N, 2) pixels → (N, 2) how far the distortion ``dist`` moves each point's image, pixels."""
    xy = cam.undistort_pixels(uv)
    moved = dataclasses.replace(cam, dist=np.asarray(dist, float)).distort_normalised(xy)
    return (moved - xy) @ cam.K[:2, :2].T


def test_the_undivided_qualisys_distortion_is_the_physical_one(fitted, qualisys):
    """Over the image area the boards covered, the distortion fitted to the demo's own checkerboards
    moves points like the .qca coefficients taken as they are (within ~0.5 px of a ~1.6 px effect),
    not like the coefficients divided by 64 (which is almost no distortion)."""
    for k, res in fitted.items():
        cam = Camera.from_spec(res.camera)
        pts = np.concatenate([v.corners for v in res.used_views])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 20), np.linspace(lo[1], hi[1], 20))
        uv = np.stack([gx.ravel(), gy.ravel()], axis=1)
        fitted_shift = distortion_shift_px(cam, cam.dist, uv)
        raw = np.asarray(qualisys.cameras[k - 1].distortions)

        def rms(a):
            return float(np.sqrt(np.mean(np.sum(a**2, axis=1))))

        off_raw = rms(fitted_shift - distortion_shift_px(cam, raw, uv))
        off_64 = rms(fitted_shift - distortion_shift_px(cam, raw / 64, uv))
        assert rms(fitted_shift) > 1.0  # the lens visibly distorts
        assert off_raw < off_64 / 2, f"cam{k:02d}: fitted vs raw {off_raw:.2f} px, vs /64 {off_64:.2f} px"


def test_qca_and_pose2sim_toml_are_the_same_pinhole_cameras(pose2sim_demo, qualisys):
    toml = load_rig(pose2sim_demo / "calibration" / "Calib_qualisys.toml")
    assert len(toml) == len(qualisys) == 4
    rng = np.random.default_rng(0)
    X = rng.uniform([-2.0, -2.0, 0.0], [2.0, 2.0, 2.2], (5000, 3))  # the play volume around the treadmill
    seen = 0
    for a, b in zip(CameraGroup.from_rig(qualisys), CameraGroup.from_rig(toml)):
        a0, b0 = (dataclasses.replace(c, dist=np.zeros(5)) for c in (a, b))
        ua, ub = a0.project(X), b0.project(X)
        ok = a0.in_image(ua)
        seen += ok.sum()
        assert np.max(np.linalg.norm(ua - ub, axis=1)[ok]) < 1.0
    assert seen > 1000
