"""Make docs/images/track_masks_*.png: the masks ``bodypad track`` carves on the Pose2Sim demo.

One picture per foreground extractor: ``track_masks_pose2sim.png``
(``clip_mode``, the background from the clip alone) and
``track_masks_personseg_pose2sim.png`` (``personseg``, MediaPipe person
segmentation with it; skipped when MediaPipe is not installed). 4 views
(columns) × frames 0, 51, 99 (rows); mask tinted magenta; the reference
joints (for looking only) green inside the mask, red outside. Prints the
scores and kept hull sizes of those frames.

Run from the repository root: ``python docs/track_pictures.py`` (needs
../shared/data or $BODYPAD_DATA). The skeleton overlay comes from the CLI
itself: ``bodypad track … --overlay docs/images/track_overlay_pose2sim.png``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "segment"))
sys.path.insert(0, str(ROOT / "tests"))

PICTURES = {"clip_mode": "track_masks_pose2sim.png", "personseg": "track_masks_personseg_pose2sim.png"}


def main() -> None:
    from conftest import data_dir
    import realclip as rc

    from bodypad.models.config.segment import SegmentConfig
    from bodypad.pipeline.recording import recording_masks
    from bodypad_personseg import available

    d = data_dir()
    if d is None or not (d / "pose2sim-demo").is_dir():
        print("real data not found: skipping")
        return
    demo = d / "pose2sim-demo"
    rig, ref, frames = rc.load_rig(demo), rc.load_reference(demo), rc.load_frames(demo)
    ids = [0, 51, 99]
    for method, name in PICTURES.items():
        if method == "personseg" and not available():
            print("MediaPipe not installed: no personseg picture")
            continue
        seg = SegmentConfig.for_recording().model_copy(update={"method": method})
        masks, hulls = recording_masks(frames, rig, ids, segment=seg)
        print(method, rc.score(masks, rig, ref, ids), "kept voxels", [len(h) for h in hulls])
        sheet = rc.overlay_sheet([frames[i] for i in ids], masks, rig, ref, ids, height=360)
        h, w = sheet.shape[0] // 4, sheet.shape[1] // 3   # rows = views: transpose to views as columns
        tiles = [[sheet[r * h:(r + 1) * h, c * w:(c + 1) * w] for c in range(3)] for r in range(4)]
        grid = np.vstack([np.hstack([tiles[r][c] for r in range(4)]) for c in range(3)])
        cv2.imwrite(str(ROOT / "docs" / "images" / name), grid)


if __name__ == "__main__":
    main()
