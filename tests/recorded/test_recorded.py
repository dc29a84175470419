"""The recorded backend: videos / image folders + a rig → synchronised frame sets."""

import logging
from pathlib import Path

import cv2
import numpy as np
import pytest

import bodypad_recorded
from bodypad.camera import Camera, CameraGroup, look_at
from bodypad.errors import RigError, SourceError
from bodypad.io.rigfile import load_rig, save_rig
from bodypad.plugins import make_plugin_manager
from bodypad.models.camera import Rig


def small_rig(n=3, size=(64, 48)) -> Rig:
    cams = []
    for k in range(n):
        R, t = look_at(np.array([3.0 * np.cos(k), 3.0 * np.sin(k), 2.0]), np.array([0, 0, 1.0]))
        K = np.array([[60.0, 0, (size[0] - 1) / 2], [0, 60.0, (size[1] - 1) / 2], [0, 0, 1]])
        cams.append(Camera.from_parts(name=f"cam_{k}", size=size, K=K, dist=np.zeros(5), R=R, t=t))
    return CameraGroup(cams).to_rig()


def frame_image(cam: int, frame: int, size=(64, 48)) -> np.ndarray:
    """An image that says which camera and frame it is: grey level 10·frame, a bar 8·cam px wide."""
    im = np.full((size[1], size[0], 3), (10 * frame) % 250, np.uint8)
    im[:, : 8 * (cam + 1), 2] = 255
    return im


def which_frame(im: np.ndarray) -> int:
    return int(round(float(np.median(im[:, -10:, 0])) / 10))


def image_folder(root: Path, cam: int, n: int, *, timestamps=None) -> Path:
    d = root / f"cam_{cam}"
    d.mkdir()
    for i in range(n):
        cv2.imwrite(str(d / f"{i:05d}.png"), frame_image(cam, i))
    if timestamps is not None:
        (d / "timestamps.txt").write_text("# seconds\n" + "\n".join(f"{t:.6f}" for t in timestamps) + "\n")
    return d


def test_frames_are_grouped_by_index_with_offsets(tmp_path):
    rig = small_rig()
    folders = [image_folder(tmp_path, c, 10) for c in range(3)]
    with bodypad_recorded.open_recording(rig, folders, offsets=[0, 2, -1], fps=20.0) as rec:
        assert not rec.live and rec.mode == "index" and len(rec) == 8
        sets = list(rec)
    assert len(sets) == 8
    for i, fs in enumerate(sets):
        assert fs.index == i and fs.t == pytest.approx(i / 20.0)
        assert which_frame(fs.images[0]) == i
        assert which_frame(fs.images[1]) == i + 2
        if i == 0:
            assert fs.images[2] is None and fs.meta["frames"][2] is None  # camera 2 started a frame late
        else:
            assert which_frame(fs.images[2]) == i - 1
        assert fs.images[0].shape == (48, 64, 3) and fs.images[0].dtype == np.uint8


def test_different_lengths_stop_at_the_shortest_with_a_warning(tmp_path, caplog):
    rig = small_rig()
    folders = [image_folder(tmp_path, c, n) for c, n in enumerate([10, 7, 9])]
    with caplog.at_level(logging.WARNING):
        with bodypad_recorded.open_recording(rig, folders, fps=25.0) as rec:
            sets = list(rec)
    assert len(sets) == 7
    assert "different lengths" in caplog.text and "10, 7, 9" in caplog.text


def test_timestamps_group_frames_and_leave_gaps_empty(tmp_path):
    rig = small_rig(2)
    t0 = np.arange(6) * 0.1
    t1 = np.delete(t0, 3) + 0.004  # camera 1 dropped its 4th frame and runs 4 ms late
    folders = [image_folder(tmp_path, 0, 6, timestamps=t0), image_folder(tmp_path, 1, 5, timestamps=t1)]
    with bodypad_recorded.open_recording(rig, folders) as rec:
        assert rec.mode == "timestamps" and rec.fps == pytest.approx(10.0)
        assert len(rec) == 6
        sets = list(rec)
    assert [fs.t for fs in sets] == pytest.approx(list(t0[:6]))
    assert sets[3].images[1] is None and sets[3].images[0] is not None
    assert [fs.meta["frames"][1] for fs in sets] == [0, 1, 2, None, 3, 4]
    assert sets[4].meta["frame_t"] == pytest.approx([0.4, 0.404])  # each camera's own timestamp


@pytest.mark.parametrize("text, needle", [("", "empty"), ("0.0\nabc\n", "line 2"), ("0.0\n0.2\n0.1\n", "increase")])
def test_bad_timestamp_files(tmp_path, text, needle):
    folders = [image_folder(tmp_path, c, 3) for c in range(2)]
    (folders[1] / "timestamps.txt").write_text(text)
    with pytest.raises(SourceError, match=needle) as ei:
        bodypad_recorded.open_recording(small_rig(2), folders)
    assert ei.value.file == str(folders[1] / "timestamps.txt")


def test_timestamps_and_offsets_together_are_refused(tmp_path):
    rig = small_rig(2)
    folders = [image_folder(tmp_path, c, 3, timestamps=[0, 0.1, 0.2]) for c in range(2)]
    with pytest.raises(SourceError, match="offsets"):
        bodypad_recorded.open_recording(rig, folders, offsets=[0, 1])


def test_wrong_number_of_sources_and_unreadable_ones(tmp_path):
    rig = small_rig(3)
    folders = [image_folder(tmp_path, c, 3) for c in range(3)]
    with pytest.raises(SourceError) as ei:
        bodypad_recorded.open_recording(rig, folders[:2])
    assert ei.value.field == "videos" and "3" in ei.value.expected and ei.value.got == "2"
    junk = tmp_path / "junk.mp4"
    junk.write_bytes(b"not a video")
    with pytest.raises(SourceError) as ei:
        bodypad_recorded.open_recording(rig, folders[:2] + [junk])
    assert ei.value.file == str(junk)
    with pytest.raises(SourceError, match="no such video"):
        bodypad_recorded.open_recording(rig, folders[:2] + [tmp_path / "missing.mp4"])
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(SourceError, match="no images"):
        bodypad_recorded.open_recording(rig, folders[:2] + [empty])
    with pytest.raises(RigError):
        bodypad_recorded.open_recording(tmp_path / "no-rig.toml", folders)


def test_a_video_file_and_a_size_mismatch(tmp_path, caplog):
    rig = small_rig(2, size=(72, 48))  # calibrated 72 px wide, recorded 64: codec-cropped
    path = tmp_path / "cam_0.avi"
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (64, 48))
    for i in range(12):
        w.write(frame_image(0, i))
    w.release()
    folder = image_folder(tmp_path, 1, 12)
    with caplog.at_level(logging.WARNING):
        with bodypad_recorded.open_recording(rig, [path, folder]) as rec:
            assert rec.fps == pytest.approx(30.0)  # from the video
            assert rec.rig.cameras[0].size == (64, 48) and rec.rig.cameras[0].matrix == rig.cameras[0].matrix
            sets = list(rec)
    assert len(sets) == 12
    assert [which_frame(fs.images[0]) for fs in sets] == list(range(12))
    assert "72x48" in caplog.text


def test_the_plugin_serves_recorded_uris(tmp_path):
    rig = small_rig(2)
    save_rig(rig, tmp_path / "rig.toml")
    folders = [image_folder(tmp_path, c, 4) for c in range(2)]
    reg = make_plugin_manager()
    factory = reg.backend("recorded")
    uri = f"recorded://?calibration={tmp_path / 'rig.toml'}&video={folders[0]}&video={folders[1]}&offsets=1,0&fps=10"
    with factory(uri, rig=None, config=None) as rec:
        sets = list(rec)
    assert len(sets) == 3 and which_frame(sets[0].images[0]) == 1
    with factory(f"recorded://?videos={folders[0]},{folders[1]}", rig=load_rig(tmp_path / "rig.toml"), config=None) as rec:
        assert len(rec) == 4
    for bad in ("recorded://?video=x", f"recorded://?calibration={tmp_path / 'rig.toml'}&typo=1"):
        with pytest.raises(SourceError):
            factory(bad, rig=None, config=None)


# --- the real Pose2Sim demo ---------------------------------------------------------------------


def reference_points(pose2sim_demo: Path) -> np.ndarray:
    """(100, 21, 3) Pose2Sim's triangulated keypoints, metres, in the calibration's z-up world."""
    rows = (pose2sim_demo / "reference" / "balancing_trial_pose2sim_0-100.trc").read_text().splitlines()[5:]
    data = np.array([[float(x) for x in r.split("\t")[2:]] for r in rows if r.strip()])
    xyz = data.reshape(len(data), -1, 3)
    return xyz[:, :, [2, 0, 1]]  # trc columns (X, Y, Z) are world (y, z, x)


@pytest.mark.realdata
def test_pose2sim_demo_gives_100_synchronised_4_view_frames(pose2sim_demo, caplog):
    videos = [pose2sim_demo / "videos" / f"cam{k:02d}.mp4" for k in range(1, 5)]
    with caplog.at_level(logging.WARNING):
        rec = bodypad_recorded.open_recording(pose2sim_demo / "calibration" / "Calib.qca.txt", videos)
    with rec:
        assert rec.fps == pytest.approx(60.0) and len(rec) == 100
        # cam01/cam02 decode 1080 wide against a 1088-wide calibration: adapted, warned, matrix kept
        assert [c.size for c in rec.rig.cameras] == [(1080, 1920), (1080, 1920), (1088, 1920), (1088, 1920)]
        n = 0
        for fs in rec:
            assert len(fs.images) == 4 and all(im is not None for im in fs.images)
            assert fs.meta["frames"] == (fs.index,) * 4
            for im, cam in zip(fs.images, rec.rig.cameras):
                assert im.shape == (cam.size[1], cam.size[0], 3)
            n += 1
        assert n == 100 and fs.t == pytest.approx(99 / 60)
        # the player's reference keypoints land inside every adapted camera's images
        pts = reference_points(pose2sim_demo).reshape(-1, 3)
        for cam in CameraGroup.from_rig(rec.rig):
            assert cam.in_image(cam.project(pts)).mean() > 0.99
    assert caplog.text.count("codec padding") == 2


@pytest.mark.realdata
def test_pose2sim_demo_opens_with_the_pose2sim_toml_too(pose2sim_demo):
    videos = [pose2sim_demo / "videos" / f"cam{k:02d}.mp4" for k in range(1, 5)]
    with bodypad_recorded.open_recording(pose2sim_demo / "calibration" / "Calib_qualisys.toml", videos) as rec:
        fs = rec.read()
        assert rec.rig.names == ["cam_01", "cam_02", "cam_03", "cam_04"] and len(rec) == 100
        assert all(im is not None for im in fs.images)
