"""Make docs/images/segmentation_*.png: silhouettes on the real Pose2Sim demo and on the synthetic world.

Run from the repository root: ``python docs/segmentation_pictures.py`` (needs ../shared/data or $BODYPAD_DATA
for the real clip; skips it otherwise).
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "segment"))
sys.path.insert(0, str(ROOT / "tests"))

from bodypad.models.config.segment import SegmentConfig  # noqa: E402
from bodypad.pipeline.segment import Segmenter  # noqa: E402


def real_clip(out: Path) -> None:
    from conftest import data_dir
    import realclip as rc

    d = data_dir()
    if d is None or not (d / "pose2sim-demo").is_dir():
        print("real data not found: skipping the Pose2Sim picture")
        return
    demo = d / "pose2sim-demo"
    rig, ref = rc.load_rig(demo), rc.load_reference(demo)
    frames = rc.load_frames(demo)
    seg = Segmenter(rig, SegmentConfig.for_recording())
    seg.prime(frames[::2])
    ids = [0, 50, 99]
    masks = [seg.apply(frames[i]) for i in ids]
    sheet = rc.overlay_sheet([frames[i] for i in ids], masks, rig, ref, ids, height=360)
    # views as columns read better on a page: transpose the 4 × 3 grid of tiles
    h = sheet.shape[0] // 4
    tiles = [[sheet[r * h:(r + 1) * h, c * (sheet.shape[1] // 3):(c + 1) * (sheet.shape[1] // 3)] for c in range(3)]
             for r in range(4)]
    grid = np.vstack([np.hstack([tiles[r][c] for r in range(4)]) for c in range(3)])
    cv2.imwrite(str(out / "segmentation_pose2sim.png"), grid)


def synthetic(out: Path) -> None:
    from bodypad.synthetic import World

    w = World("woman", motion="poses", seconds=7.0)
    seg = Segmenter(w.rig, SegmentConfig())
    rows = []
    for i in range(w.n_frames):
        images, truth = w.render(i) if i in (120, 170) else (w.frame(i), None)
        masks = seg.apply(images)
        if truth is None:
            continue
        tiles = []
        for v, (img, m) in enumerate(zip(images, masks)):
            t = truth.player_masks[v]
            o = img.copy()
            o[m & t] = (0.5 * o[m & t] + (0, 110, 0)).astype(np.uint8)
            o[m & ~t] = (0, 0, 255)
            o[~m & t] = (255, 0, 0)
            tiles.append(cv2.resize(o, (320, 240), interpolation=cv2.INTER_AREA))
        rows.append(np.hstack(tiles))
    cv2.imwrite(str(out / "segmentation_synthetic.png"), np.vstack(rows))


if __name__ == "__main__":
    out = ROOT / "docs" / "images"
    out.mkdir(parents=True, exist_ok=True)
    real_clip(out)
    synthetic(out)
