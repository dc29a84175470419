"""The rendered view: where things land in the picture, and the video file."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from bodypad.errors import BodypadInputError
from bodypad.view import Overlay, VideoSink, render_view
from bodypad.view.scene import ObliqueProjection

from . import scene


def test_layout_and_size() -> None:
    group = scene.cameras()
    images, res = scene.frame(3, group)
    out = render_view(images, res, group, overlay=Overlay(title="T", big="LEFT ARM UP"), width=1280)
    assert out.shape == (720, 1280, 3) and out.dtype == np.uint8
    out2 = render_view(images, res, group, width=999)
    assert out2.shape[1] % 16 == 0 and out2.shape[0] == out2.shape[1] * 9 // 16


def test_silhouette_and_skeleton_are_drawn_where_the_cameras_see_them() -> None:
    group = scene.cameras()
    images, res = scene.frame(0, group)
    out = render_view(images, res, group, width=1280)
    tile = out[:240, :320]  # camera 1, scaled by 1/2
    plain = cv2.resize(images[0], (320, 240))
    changed = np.any(np.abs(tile.astype(int) - plain.astype(int)) > 30, axis=2)
    mask_small = cv2.resize(res.masks[0].astype(np.uint8), (320, 240), interpolation=cv2.INTER_NEAREST) > 0
    # most of the silhouette is tinted, and little outside it changes (bones, joints, the label)
    assert changed[mask_small].mean() > 0.9
    outside = changed & ~cv2.dilate(mask_small.astype(np.uint8), np.ones((9, 9), np.uint8)).astype(bool)
    outside[:24, :120] = False  # the camera's name
    assert outside.mean() < 0.01
    # the projected head lies on the silhouette
    uv = group[0].project(scene.Y_JOINTS[:1])[0] / 2
    assert mask_small[int(uv[1]), int(uv[0])]


def test_untracked_frame_draws_no_skeleton_but_keeps_the_silhouette() -> None:
    group = scene.cameras()
    images, res = scene.frame(0, group, tracked=False)
    images2, res2 = scene.frame(0, group, tracked=True)
    a = render_view(images, res, group)
    b = render_view(images2, res2, group)
    assert not np.array_equal(a, b)
    out = render_view([None, *images[1:]], None, group)  # a dark camera, no result yet
    assert out[:240, :320].mean() < 40


def test_oblique_projection_keeps_up_up_and_fits_the_volume() -> None:
    lo, hi = np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 2.2])
    proj = ObliqueProjection(lo, hi, size=(640, 480))
    uv, _ = proj(np.array([[0, 0, 0.0], [0, 0, 2.0]]))
    assert uv[1, 1] < uv[0, 1]  # higher in the world = higher on screen
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (0, 2.2)], float)
    c, depth = proj(corners)
    assert np.all((c >= 0) & (c <= [640, 480]))
    near, far = proj(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]) + np.array([[0, 0, 0], [0, 0, 0]]))
    assert depth.std() > 0


def test_video_sink_writes_a_readable_mp4(tmp_path) -> None:
    group = scene.cameras()
    path = tmp_path / "view.mp4"
    with VideoSink(path, fps=25) as sink:
        for i in range(6):
            images, res = scene.frame(i, group)
            sink.write(render_view(images, res, group, width=640))
    cap = cv2.VideoCapture(str(path))
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    assert n == 6 and cap is not None
    assert int(cv2.VideoCapture(str(path)).get(cv2.CAP_PROP_FRAME_WIDTH)) == 640


def test_video_sink_names_a_bad_path(tmp_path) -> None:
    with pytest.raises(BodypadInputError, match="folder"):
        VideoSink(tmp_path / "missing" / "x.mp4")


def test_a_portrait_camera_is_letterboxed_not_squashed() -> None:
    from bodypad.view.mosaic import camera_panel

    img = np.full((400, 200, 3), 200, np.uint8)  # portrait, 1:2
    tile = camera_panel(img, None, None, size=(300, 200))
    assert tile.shape == (200, 300, 3)
    bright = tile.mean(axis=(0, 2)) > 150
    assert bright[100:200].all() and not bright[:90].any() and not bright[210:].any()  # 100 px wide, centred


def test_the_3d_view_frames_the_rig_not_the_origin() -> None:
    from bodypad.camera import CameraGroup
    from bodypad.view.render import volume_around

    group = scene.cameras()
    shifted = CameraGroup([type(c)(c.name, c.size, c.K, c.dist, c.R, c.t - c.R @ np.array([-1.5, 2.0, 0.0]))
                           for c in group])  # the same ring of cameras moved by (-1.5, 2, 0) m
    lo, hi = volume_around(shifted)
    assert np.allclose((lo + hi)[:2] / 2, [-1.5, 2.0], atol=1e-6) and lo[2] == 0.0
