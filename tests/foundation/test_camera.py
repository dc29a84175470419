import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bodypad.camera import Camera, CameraGroup, look_at


def make_cam(dist=(-0.12, 0.03, 0.001, -0.0008, 0.002), eye=(3.0, 1.0, 1.9)):
    R, t = look_at(np.array(eye), np.array([0.0, 0.0, 1.0]))
    K = np.array([[520.0, 0, 318], [0, 515.0, 242], [0, 0, 1]])
    return Camera.from_parts(name="c", size=(640, 480), K=K, dist=np.array(dist), R=R, t=t)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-0.3, 0.3), min_size=5, max_size=5), st.integers(0, 2**31))
def test_numpy_projection_equals_opencv(dist, seed):
    cam = make_cam(dist=dist)
    X = np.random.default_rng(seed).uniform([-1, -1, 0], [1, 1, 2], size=(200, 3))
    np.testing.assert_allclose(cam.project(X), cam.project_cv(X), atol=1e-6)


def test_backproject_inverts_project():
    cam = make_cam()
    X = np.random.default_rng(1).uniform([-1, -1, 0], [1, 1, 2], size=(100, 3))
    uv = cam.project(X)
    depth = cam.to_camera(X)[:, 2]
    np.testing.assert_allclose(cam.backproject(uv, depth), X, atol=1e-7)
    o, d = cam.rays(uv)
    # every point lies on its ray
    v = X - o
    np.testing.assert_allclose(np.linalg.norm(np.cross(v, d), axis=1), 0, atol=1e-7)


def test_points_behind_camera_are_nan():
    cam = make_cam()
    behind = cam.centre + (cam.centre - np.array([0, 0, 1.0]))
    assert np.all(np.isnan(cam.project(behind[None])))


def test_spec_round_trip_and_triangulation():
    cams = [make_cam(eye=e) for e in ((3, 1, 1.9), (-1, 3, 1.9), (-3, -1, 1.9))]
    g = CameraGroup([Camera.from_spec(c.to_spec()) for c in cams])
    X = np.random.default_rng(2).uniform([-0.5, -0.5, 0.2], [0.5, 0.5, 1.8], size=(20, 3))
    np.testing.assert_allclose(g.triangulate(g.project(X)), X, atol=1e-6)
    assert g.project(X).shape == (3, 20, 2)
