"""Make docs/images/track_masks_pose2sim.png: the masks ``bodypad track`` carves on the Pose2Sim demo.

4 views (columns) × frames 0, 51, 99 (rows); mask tinted magenta; the
reference joints (for looking only) green inside the mask, red outside.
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


def main() -> None:
    from conftest import data_dir
    import realclip as rc

    d = data_dir()
    if d is None or not (d / "pose2sim-demo").is_dir():
        print("real data not found: skipping")
        return
    demo = d / "pose2sim-demo"
    rig, ref, frames = rc.load_rig(demo), rc.load_reference(demo), rc.load_frames(demo)
    ids = [0, 51, 99]
    masks = rc.recording_masks(frames, rig, ids)
    print(rc.score(masks, rig, ref, ids))
    sheet = rc.overlay_sheet([frames[i] for i in ids], masks, rig, ref, ids, height=360)
    h, w = sheet.shape[0] // 4, sheet.shape[1] // 3   # rows = views: transpose to views as columns
    tiles = [[sheet[r * h:(r + 1) * h, c * w:(c + 1) * w] for c in range(3)] for r in range(4)]
    grid = np.vstack([np.hstack([tiles[r][c] for r in range(4)]) for c in range(3)])
    cv2.imwrite(str(ROOT / "docs" / "images" / "track_masks_pose2sim.png"), grid)


if __name__ == "__main__":
    main()
