"""``bodypad calibrate``: end to end on rendered images written to disk; bad input exits 2."""

import cv2
import numpy as np
import pytest

from bodypad.calibration import Board
from bodypad.camera import Camera
from bodypad.cli import main
from bodypad.io.rigfile import load_rig, save_rig
from bodypad.models.camera import Rig
from calib_scene import R_FLOOR, T_FLOOR, check_pose, intrinsics_poses, make_camera, render_board, ring_cameras

BOARD = Board(7, 6, 0.04)


def test_intrinsics_command_writes_rig_and_report(tmp_path, capsys):
    rng = np.random.default_rng(2)
    cam = make_camera("truth", eye=[0, 0, 0], target=[0, 1, 0], f=600.0, dist=(-0.1, 0.02, 0, 0, 0))
    for k, (R, t) in enumerate(intrinsics_poses(cam, BOARD, 8, rng)):
        cv2.imwrite(str(tmp_path / f"view_{k:02d}.png"), render_board(cam, BOARD, R, t, rng=rng))
    cv2.imwrite(str(tmp_path / "view_99.png"), np.full((480, 640), 110, np.uint8))  # no board: reported
    out = tmp_path / "cam.toml"
    code = main(["calibrate", "intrinsics", "--images", str(tmp_path / "view_*.png"), "--board", "7x6",
                 "--square", "0.04", "--camera", "left", "--device-id", "usb:046d:082d:sn:AB12", "--out", str(out)])
    assert code == 0
    rig = load_rig(out)
    assert rig.names == ["left"] and not rig.cameras[0].has_extrinsics
    assert rig.cameras[0].device_id == "usb:046d:082d:sn:AB12"
    assert 0 < rig.metadata["error"] < 0.5
    assert abs(rig.cameras[0].K[0, 0] / 600.0 - 1) < 0.005
    report = tmp_path / "cam-report"
    text = (report / "left-intrinsics.txt").read_text()
    assert "view_99.png: not found" in text and "RMS" in text
    assert cv2.imread(str(report / "left-intrinsics.png")) is not None
    assert "left" in capsys.readouterr().out


def test_intrinsics_from_a_video_samples_frames(tmp_path):
    rng = np.random.default_rng(12)
    cam = make_camera("truth", eye=[0, 0, 0], target=[0, 1, 0], f=600.0)
    video = tmp_path / "wave.avi"
    w = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (640, 480))
    for R, t in intrinsics_poses(cam, BOARD, 8, rng):  # each pose held for half a second
        img = cv2.cvtColor(render_board(cam, BOARD, R, t, rng=rng), cv2.COLOR_GRAY2BGR)
        for _ in range(5):
            w.write(img)
    w.release()
    out = tmp_path / "v.toml"
    assert main(["calibrate", "intrinsics", "--images", str(video), "--every", "0.5", "--board", "7x6",
                 "--square", "0.04", "--out", str(out)]) == 0
    assert abs(load_rig(out).cameras[0].K[0, 0] / 600.0 - 1) < 0.005
    text = (tmp_path / "v-report" / "cam_01-intrinsics.txt").read_text()
    assert text.count("wave.avi@") == 8  # one view per held pose


def test_extrinsics_command_places_cameras_on_the_floor_board(tmp_path):
    rng = np.random.default_rng(4)
    board = Board(7, 6, 0.12)
    cams = ring_cameras(3)
    rig = Rig(cameras=[c.to_spec().model_copy(update={"rotation": None, "translation": None}) for c in cams])
    save_rig(rig, tmp_path / "intr.toml")
    args = ["calibrate", "extrinsics", "--intrinsics", str(tmp_path / "intr.toml"), "--board", "7x6",
            "--square", "0.12", "--out", str(tmp_path / "rig.toml")]
    for c in cams:
        d = tmp_path / c.name
        d.mkdir()
        cv2.imwrite(str(d / "0_floor.png"), render_board(c, board, R_FLOOR, T_FLOOR, rng=rng))
        args += ["--images", f"{c.name}={d}/*.png"]
    assert main(args) == 0
    placed = load_rig(tmp_path / "rig.toml")
    for s, t in zip(placed.cameras, cams):
        check_pose(Camera.from_spec(s), t)
    assert (tmp_path / "rig-report" / "extrinsics.txt").exists()
    assert cv2.imread(str(tmp_path / "rig-report" / f"{cams[0].name}-extrinsics.png")) is not None


def test_extrinsics_from_videos_recorded_together(tmp_path, capsys):
    rng = np.random.default_rng(6)
    board = Board(7, 6, 0.12)
    cams = ring_cameras(3)
    save_rig(Rig(cameras=[c.to_spec().model_copy(update={"rotation": None, "translation": None}) for c in cams]),
             tmp_path / "intr.toml")
    args = ["calibrate", "extrinsics", "--intrinsics", str(tmp_path / "intr.toml"), "--board", "7x6",
            "--square", "0.12", "--every", "0.5", "--floor-view", "1", "--out", str(tmp_path / "rig.toml")]
    for c in cams:
        path = tmp_path / f"{c.name}.avi"
        w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, c.size)
        empty = np.full((c.size[1], c.size[0], 3), 110, np.uint8)
        floor = cv2.cvtColor(render_board(c, board, R_FLOOR, T_FLOOR, rng=rng), cv2.COLOR_GRAY2BGR)
        for frame in [empty] * 5 + [floor] * 5 + [empty] * 3:  # the board lies on the floor from 0.5 s to 1 s
            w.write(frame)
        w.release()
        args += ["--images", f"{c.name}={path}"]
    assert main(args) == 0
    for s, t in zip(load_rig(tmp_path / "rig.toml").cameras, cams):
        check_pose(Camera.from_spec(s), t)
    out = capsys.readouterr().out
    assert "cam_01.avi@0.00s: board not found" in out and "@0.50s: RMS" in out


def test_convert_writes_a_rig_file_that_loads_back(tmp_path):
    src = tmp_path / "a.toml"
    rig = Rig(cameras=[make_camera("c1", eye=[2, 0, 1], target=[0, 0, 1]).to_spec()])
    save_rig(rig, src)
    assert main(["calibrate", "convert", str(src), "--out", str(tmp_path / "b.toml")]) == 0
    assert load_rig(tmp_path / "b.toml").cameras == rig.cameras


@pytest.mark.parametrize("argv, needle", [
    (["calibrate", "intrinsics", "--images", "/nonexistent/*.png", "--board", "7x6", "--square", "0.04", "--out", "x.toml"],
     "no files match"),
    (["calibrate", "intrinsics", "--images", "*.png", "--board", "seven", "--square", "0.04", "--out", "x.toml"],
     "--board"),
    (["calibrate", "intrinsics", "--images", "*.png", "--board", "7x6", "--square", "-1", "--out", "x.toml"],
     "square"),
    (["calibrate", "extrinsics", "--intrinsics", "/nonexistent.toml", "--images", "a=*.png", "--board", "7x6",
      "--square", "0.04", "--out", "x.toml"], "file not found"),
])
def test_bad_arguments_exit_2_with_a_message(tmp_path, capsys, monkeypatch, argv, needle):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_extrinsics_needs_images_for_every_camera(tmp_path, capsys):
    rig = Rig(cameras=[make_camera(n, eye=[2, k, 1], target=[0, 0, 1]).to_spec() for k, n in enumerate(["a", "b"])])
    save_rig(rig, tmp_path / "intr.toml")
    cv2.imwrite(str(tmp_path / "a.png"), np.zeros((10, 10), np.uint8))
    code = main(["calibrate", "extrinsics", "--intrinsics", str(tmp_path / "intr.toml"), "--images",
                 f"a={tmp_path}/a.png", "--board", "7x6", "--square", "0.04", "--out", str(tmp_path / "x.toml")])
    assert code == 2
    assert "none for b" in capsys.readouterr().err
