"""``personseg``: person segmentation for recordings without a clean plate (optional dependency: MediaPipe).

The combination logic and the CLI's choice of extractor are tested with a
stand-in for MediaPipe (always run); the real model on the Pose2Sim demo
only where MediaPipe is installed (skipped with the reason otherwise).
"""

from __future__ import annotations

import sys
from types import SimpleNamespace

import numpy as np
import pytest

import bodypad_personseg
import bodypad_personseg.extractor as ext
from bodypad.cli import main
from bodypad.cli.track import resolve_segmenter
from bodypad.errors import BodypadInputError, ConfigError
from bodypad.models.config.segment import SegmentConfig
from bodypad.plugins import make_plugin_manager

H, W = 120, 160


class _FakePose:
    """Stands in for ``mediapipe.solutions.pose.Pose``: returns the mask it was given (None = nobody found)."""

    def __init__(self, mask, **kwargs):
        self.mask, self.kwargs = mask, kwargs

    def process(self, rgb):
        assert rgb.shape == (H, W, 3) and rgb.dtype == np.uint8
        if self.mask is None:
            return SimpleNamespace(segmentation_mask=None, pose_landmarks=None)
        return SimpleNamespace(segmentation_mask=self.mask.astype(np.float32), pose_landmarks=object())


def _extractor(monkeypatch, person: np.ndarray | None, combine: str) -> ext.PersonSegExtractor:
    made = {}

    def pose(**kwargs):
        made.update(kwargs)
        return _FakePose(person, **kwargs)

    monkeypatch.setattr(ext, "_pose_solution", lambda: SimpleNamespace(Pose=pose))
    e = ext.PersonSegExtractor(None, SegmentConfig.for_recording(), combine=combine, near_px=6)
    bg = np.full((H, W, 3), 40, np.uint8)
    e.prime([bg] * 6)
    e.made = made  # type: ignore[attr-defined]
    return e


def _scene():
    """Background 40; the player (a bright box) and, far from him, a 'ghost' (a wrong-background patch)."""
    img = np.full((H, W, 3), 40, np.uint8)
    img[30:100, 60:90] = 200          # the player
    img[10:30, 120:150] = 200         # ghost: differs from the clip background, but nobody is there
    person = np.zeros((H, W), np.float32)
    person[30:100, 60:90] = 0.9
    return img, person


def test_and_keeps_the_clip_candidates_near_the_person_only(monkeypatch):
    img, person = _scene()
    e = _extractor(monkeypatch, person, "and")
    fg = e.apply(img) > 0
    assert e.made["enable_segmentation"] is True
    assert fg[30:100, 60:90].mean() > 0.95          # the player
    assert not fg[10:30, 120:150].any()             # the ghost, away from any person, goes


def test_or_fills_where_the_player_matches_the_background(monkeypatch):
    img, person = _scene()
    img[50:70, 60:90] = 40                          # the player's shorts match the background
    e = _extractor(monkeypatch, person, "or")
    fg = e.apply(img) > 0
    assert fg[50:70, 60:90].all()                   # filled by the person mask
    assert not fg[10:30, 120:150].any()
    e_and = _extractor(monkeypatch, person, "and")
    assert not (e_and.apply(img) > 0)[55:65, 65:85].all()  # 'and' alone has the hole (the clip's)


def test_person_alone_ignores_the_clip_background(monkeypatch):
    img, person = _scene()
    e = _extractor(monkeypatch, person, "person")
    fg = e.apply(img) > 0
    assert np.array_equal(fg, person > 0.5)
    assert e.background() is None                   # no background: the segmenter's shadow test is off


def test_a_frame_with_nobody_found_falls_back_to_the_clip_candidates(monkeypatch):
    img, _ = _scene()
    e = _extractor(monkeypatch, None, "or")
    fg = e.apply(img) > 0
    assert fg[30:100, 60:90].mean() > 0.95 and fg[10:30, 120:150].mean() > 0.95  # not an empty mask
    assert (e.found, e.missed) == (0, 1)


def test_unknown_combination_is_a_config_error(monkeypatch):
    monkeypatch.setattr(ext, "_pose_solution", lambda: SimpleNamespace(Pose=None))
    with pytest.raises(ConfigError, match="combine"):
        ext.PersonSegExtractor(None, SegmentConfig.for_recording(), combine="xor")


def test_without_mediapipe_the_extractor_names_what_to_install(monkeypatch):
    for name in [m for m in sys.modules if m == "mediapipe" or m.startswith("mediapipe.")] + ["mediapipe"]:
        monkeypatch.setitem(sys.modules, name, None)      # import fails as if it were not installed
    with pytest.raises(ConfigError) as err:
        ext.PersonSegExtractor(None, SegmentConfig.for_recording())
    assert "personseg" in str(err.value) and "mediapipe==0.10.14" in str(err.value)


def test_track_picks_personseg_only_when_mediapipe_is_there(monkeypatch):
    reg = make_plugin_manager()
    assert "personseg" in reg.foreground                 # registered through the entry point either way
    monkeypatch.setattr(bodypad_personseg, "available", lambda: False)
    assert resolve_segmenter("auto", reg) == "clip_mode"
    assert resolve_segmenter("auto", reg, configured="mog2") == "mog2"   # a config file's choice stands
    with pytest.raises(ConfigError, match="MediaPipe"):
        resolve_segmenter("personseg", reg)
    with pytest.raises(BodypadInputError, match="clip_mode"):
        resolve_segmenter("nonesuch", reg)
    monkeypatch.setattr(bodypad_personseg, "available", lambda: True)
    assert resolve_segmenter("auto", reg) == "personseg"
    assert resolve_segmenter("clip_mode", reg) == "clip_mode"


def test_cli_asking_for_personseg_without_mediapipe_is_bad_input(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(bodypad_personseg, "available", lambda: False)
    rig = tmp_path / "rig.toml"
    rig.write_text("[cam_01]\nname = 'a'\nsize = [4, 3]\nmatrix = [[1, 0, 2], [0, 1, 1.5], [0, 0, 1]]\n"
                   "distortions = [0, 0, 0, 0]\nrotation = [0, 0, 0]\ntranslation = [0, 0, 1]\n")
    video = tmp_path / "cam.mp4"
    video.write_bytes(b"")
    code = main(["track", "--calibration", str(rig), "--video", str(video), "--out", str(tmp_path / "t.jsonl"),
                 "--segmenter", "personseg", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "personseg" in err and "mediapipe" in err and "Traceback" not in err
    assert not (tmp_path / "t.jsonl").exists()
