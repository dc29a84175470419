"""Row 2: videos that do not fit the calibration or each other.

Documented behaviour (docs/troubleshooting.md): a count ≠ the rig's cameras, an
unreadable video, or an image size that cannot be reconciled with the
calibration is exit 2 naming the file/field; different lengths stop at the
shortest with a warning naming the lengths; different frame rates use the
first video's with a warning.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import cv2
import numpy as np

from .helpers import TINY, assert_input_error


def write_video(path: Path, frames: int, *, fps: float = 25.0, size: tuple[int, int] = TINY) -> Path:
    w, h = size
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
    assert vw.isOpened()
    for i in range(frames):
        vw.write(np.full((h, w, 3), (30 * i) % 255, np.uint8))
    vw.release()
    return path


def track_args(rig: Path, videos: list[Path], out: Path) -> list[object]:
    args: list[object] = ["track", "--calibration", rig, "--out", out, "--quiet"]
    for v in videos:
        args += ["--video", v]
    return args


def test_fewer_videos_than_cameras_is_exit_2(recording, tmp_path, cli):
    out = tmp_path / "t.jsonl"
    line = assert_input_error(cli(*track_args(recording.rig, recording.videos[:1], out)), "videos")
    assert "2" in line and "1" in line  # expected 2 cameras, got 1
    assert not out.exists()


def test_more_videos_than_cameras_is_exit_2(recording, tmp_path, cli):
    out = tmp_path / "t.jsonl"
    assert_input_error(cli(*track_args(recording.rig, recording.videos + recording.videos[:1], out)), "videos")
    assert not out.exists()


def test_unreadable_video_is_exit_2_naming_it(recording, tmp_path, cli):
    bad = tmp_path / "broken.mp4"
    bad.write_bytes(b"\x00\x00\x00\x18ftypmp42" + bytes(range(256)) * 8)
    out = tmp_path / "t.jsonl"
    assert_input_error(cli(*track_args(recording.rig, [recording.videos[0], bad], out)), str(bad))
    assert not out.exists()


def test_image_size_that_cannot_match_the_calibration_is_exit_2(recording, tmp_path, cli):
    odd = write_video(tmp_path / "odd.avi", 3, size=(40, 40))
    out = tmp_path / "t.jsonl"
    assert_input_error(cli(*track_args(recording.rig, [recording.videos[0], odd], out)), "size", "40x40")


def test_videos_of_different_length_stop_at_the_shortest_with_a_warning(recording, tmp_path, cli, caplog):
    a = write_video(tmp_path / "a.avi", 6)
    b = write_video(tmp_path / "b.avi", 4)
    out = tmp_path / "t.jsonl"
    with caplog.at_level(logging.WARNING):
        res = cli(*track_args(recording.rig, [a, b], out))
    assert res.rc == 0, res.err
    lines = out.read_text().splitlines()
    assert len(lines) == 4
    assert [json.loads(ln)["frame"] for ln in lines] == [0, 1, 2, 3]
    assert any("different lengths" in r.getMessage() and "shortest" in r.getMessage() for r in caplog.records)


def test_videos_of_different_fps_use_the_first_with_a_warning(recording, tmp_path, cli, caplog):
    a = write_video(tmp_path / "a.avi", 4, fps=25.0)
    b = write_video(tmp_path / "b.avi", 4, fps=30.0)
    out = tmp_path / "t.jsonl"
    with caplog.at_level(logging.WARNING):
        res = cli(*track_args(recording.rig, [a, b], out))
    assert res.rc == 0, res.err
    ts = [json.loads(ln)["t"] for ln in out.read_text().splitlines()]
    assert np.allclose(np.diff(ts), 1 / 25.0, atol=1e-4)
    assert any("frame rates" in r.getMessage() for r in caplog.records)
