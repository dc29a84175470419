"""``personseg`` on the Pose2Sim demo (real, no clean plate): tight masks and a hull without the ghost.

Needs MediaPipe (an optional dependency; skipped with the reason otherwise) and
the shared data. Measured and explained in docs/tracking-recordings.md.
"""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.recording import recording_masks

from segment import realclip as rc  # tests/ is on sys.path (rootdir-relative packages)

pytest.importorskip("mediapipe", reason="the personseg extractor needs MediaPipe (an optional dependency, "
                                        "see bodypad_personseg.extractor.INSTALL)")

pytestmark = [pytest.mark.slow, pytest.mark.realdata]


def test_person_segmentation_holds_the_joints_and_removes_the_ghost_hull(pose2sim_demo):
    rig, ref, frames = rc.load_rig(pose2sim_demo), rc.load_reference(pose2sim_demo), rc.load_frames(pose2sim_demo)
    ids = list(range(0, 100, 11))
    out = {}
    for method in ("clip_mode", "personseg"):
        seg = SegmentConfig.for_recording().model_copy(update={"method": method})
        masks, hulls = recording_masks(frames, rig, ids, segment=seg)
        out[method] = rc.score(masks, rig, ref, ids), int(np.median([len(h) for h in hulls]))
    (ps, ps_vox), (clip, clip_vox) = out["personseg"], out["clip_mode"]
    assert ps["joints_inside"] >= 0.88, out
    assert ps["area_ratio_max"] <= 1.6 < clip["area_ratio_max"], out   # every view-frame near the body's area
    assert ps_vox <= 0.6 * clip_vox, out                                # the ghost volume is gone
