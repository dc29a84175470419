"""The Pose2Sim demo (real, no clean plate): reference joints inside the masks, mask area near the body's."""

from __future__ import annotations

import pytest

from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment import Segmenter

from . import realclip as rc

pytestmark = [pytest.mark.slow, pytest.mark.realdata]


@pytest.fixture(scope="module")
def clip(pose2sim_demo):
    return rc.load_rig(pose2sim_demo), rc.load_reference(pose2sim_demo), rc.load_frames(pose2sim_demo)


def test_reference_joints_fall_inside_clip_mode_masks(clip):
    """The plain clip background alone (one view at a time): most joints inside, area near the body's on average."""
    rig, ref, frames = clip
    seg = Segmenter(rig, SegmentConfig.for_recording())
    assert seg.prime(frames[::2]) == 50
    ids = list(range(0, 100, 3))
    masks = [seg.apply(frames[i]) for i in ids]
    for ms, fs in zip(masks, frames):
        assert [m.shape for m in ms] == [f.shape[:2] for f in fs]   # 1080- and 1088-wide views alike
    s = rc.score(masks, rig, ref, ids)
    assert s["joints_inside"] >= 0.9, s
    assert s["area_ratio_mean"] <= 2.5, s


def test_track_masks_hold_the_joints_and_stay_within_2_5_bodies_in_every_frame(clip):
    """Issue 4's real-clip criterion on the masks ``bodypad track`` carves: every frame-view within 2.5×."""
    rig, ref, frames = clip
    ids = list(range(0, 100, 3))
    masks = rc.recording_masks(frames, rig, ids)
    for ms, fs in zip(masks, (frames[i] for i in ids)):
        assert [m.shape for m in ms] == [f.shape[:2] for f in fs]
    s = rc.score(masks, rig, ref, ids)
    assert s["joints_inside"] >= 0.9, s
    assert s["area_ratio_max"] <= 2.5, s
