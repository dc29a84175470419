"""``bodypad track``: bad input exits 2; on the real Pose2Sim demo it tracks, and is measured against the reference .trc."""

from __future__ import annotations

import json

import pytest

from bodypad.cli import main
from bodypad.harness.track_metrics import COMPARED, compare_to_trc, read_track, read_trc


def test_missing_video_is_bad_input(tmp_path, capsys):
    rig = tmp_path / "rig.toml"
    rig.write_text("[cam_01]\nname = 'a'\nsize = [4, 3]\nmatrix = [[1, 0, 2], [0, 1, 1.5], [0, 0, 1]]\n"
                   "distortions = [0, 0, 0, 0]\nrotation = [0, 0, 0]\ntranslation = [0, 0, 1]\n")
    code = main(["track", "--calibration", str(rig), "--video", str(tmp_path / "nope.mp4"),
                 "--out", str(tmp_path / "t.jsonl")])
    err = capsys.readouterr().err
    assert code == 2 and "nope.mp4" in err and "Traceback" not in err
    assert not (tmp_path / "t.jsonl").exists()


def test_a_video_count_that_does_not_match_the_calibration_is_bad_input(pose2sim_demo, tmp_path, capsys):
    code = main(["track", "--calibration", str(pose2sim_demo / "calibration" / "Calib.qca.txt"),
                 "--video", str(pose2sim_demo / "videos" / "cam01.mp4"), "--out", str(tmp_path / "t.jsonl"),
                 "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "4" in err and "Traceback" not in err


KNOWN_DEFECT = ("known defect (issue 7 open): all 100 frames are tracked, but with the recording fit (the phantom cover, "
                "the flank retry and a lower front/back threshold, 24 Dec) the skeleton is 0.098 m off the reference with "
                "personseg (MediaPipe) masks and 0.40 m with clip_mode (its ghost is in every view); target 0.08 m. "
                "--segmenter auto: personseg where MediaPipe is installed, else clip_mode (docs/tracking-recordings.md)")


@pytest.mark.slow
@pytest.mark.realdata
def test_pose2sim_demo_is_tracked_close_to_its_reference(pose2sim_demo, tmp_path):
    """Hard: every frame written as CONVENTIONS §5 says, ≥ 80 % tracked, the overlay saved, and ``--reference``'s
    report equal to the comparison of the written track. Then issue 7's bound (0.080 m): xfail while it is not met
    (one run of the clip for both; the format checks are not behind the xfail)."""
    out, ref_json = tmp_path / "track.jsonl", tmp_path / "reference.json"
    videos = sorted((pose2sim_demo / "videos").glob("cam0*.mp4"))
    trc = next((pose2sim_demo / "reference").glob("*.trc"))
    args = ["track", "--calibration", str(pose2sim_demo / "calibration" / "Calib.qca.txt"), "--out", str(out),
            "--quiet", "--overlay", str(tmp_path / "overlay.png"), "--reference", str(trc),
            "--reference-json", str(ref_json)]
    for v in videos:
        args += ["--video", str(v)]
    assert main(args) == 0
    records = read_track(out)
    assert [r["frame"] for r in records] == list(range(100))
    for r in records:  # every line keeps CONVENTIONS §5
        assert set(r) == {"frame", "t", "tracked", "joints", "pose", "events"}
        assert (len(r["joints"]) == 15) == r["tracked"]
    json.dumps(records)
    frames, markers = read_trc(trc)
    m = compare_to_trc(records, frames, markers)
    assert m["tracked_fraction"] >= 0.8, m
    assert set(m["per_point_median_m"]) == set(COMPARED)
    reported = json.loads(ref_json.read_text())
    assert reported["reference"] == str(trc) and reported["compared_frames"] == m["compared_frames"] > 0
    assert reported["per_point_median_m"] == pytest.approx(m["per_point_median_m"])
    assert reported["mean_of_medians_m"] == pytest.approx(m["mean_of_medians_m"])
    assert (tmp_path / "overlay.png").stat().st_size > 0
    if not m["mean_of_medians_m"] <= 0.080:
        pytest.xfail(f"{KNOWN_DEFECT} — measured {1000 * m['mean_of_medians_m']:.0f} mm")


def test_a_config_file_changes_only_what_it_names_of_the_recordings_segmentation(tmp_path):
    # bodypad track's segmentation is SegmentConfig.for_recording() (background from the clip, no rim erosion);
    # a config file that sets a fit option must keep it (it once brought the live camera's mog2 back), and one
    # that sets segment fields replaces just those.
    from bodypad.cli.track import recording_config
    from bodypad.models.config.segment import SegmentConfig

    rec = SegmentConfig.for_recording()
    fit_only = tmp_path / "fit.toml"
    fit_only.write_text("[fit]\nstature_to_the_voxel = true\n")
    cfg, named = recording_config(fit_only)
    assert cfg.segment == rec and named is None and cfg.fit.stature_to_the_voxel
    assert recording_config(None) == (recording_config({})[0], None)
    some = tmp_path / "seg.toml"
    some.write_text("[segment]\nblur_px = 5\n[segment.regions]\nclose_px = 9\n")
    cfg, named = recording_config(some)
    assert (cfg.segment.method, cfg.segment.regions.grow_px) == (rec.method, rec.regions.grow_px) and named is None
    assert (cfg.segment.blur_px, cfg.segment.regions.close_px) == (5, 9)
    cfg, named = recording_config({"segment": {"method": "mog2", "regions": {"grow_px": 1.0}}})
    assert named == "mog2" and cfg.segment.regions.grow_px == 1.0 and cfg.segment.regions.close_px == rec.regions.close_px


def test_a_recording_is_fitted_with_the_phantom_cover_unless_its_config_says_otherwise(tmp_path):
    # bodypad track's fit is FitConfig.for_recording() (the phantom cover, keeping the previous body's volume,
    # the flank retry, and a lower front/back flip threshold); the live pad's default is the paper's path. A config
    # file's own fit fields win.
    from bodypad.cli.track import recording_config
    from bodypad.models.config import PadConfig
    from bodypad.models.config.fit import FitConfig

    live = PadConfig().fit
    assert not live.phantom_cover and live.arm_flank_retry == 0
    cfg, _ = recording_config(None)
    assert cfg.fit == FitConfig.for_recording() and cfg.fit.phantom_cover and cfg.fit.arm_flank_retry > 0
    # with the cover only the front/back votes turn a mirrored body back: a lower bar than the live pad's
    assert cfg.fit.facing_flip_votes < live.facing_flip_votes
    off = tmp_path / "off.toml"
    off.write_text("[fit]\nphantom_cover = false\nstature_to_the_voxel = true\n")
    cfg, _ = recording_config(off)
    assert not cfg.fit.phantom_cover and cfg.fit.stature_to_the_voxel and cfg.fit.arm_flank_retry == 0.5
