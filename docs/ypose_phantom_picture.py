"""The reliability scene's Y-pose (woman, 240 x 180, 30 mm) with the stature measured to the voxel: the left
forearm dives into the hull's phantom (docs/fitting.md, fifth session). Draws frames 367 and 370: hull voxels
(grey: unlabelled, colours: labelled parts) seen from the side (x-z; she faces +x) and the front (y-z), the true skeleton
green, the fitted one red, the left hand circled. Usage: python docs/ypose_phantom_picture.py [OUT.png]
"""
import sys
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests.reliability.scenes
from bodypad.capture.backend import FrameSet
from bodypad.models.config import PadConfig
from bodypad.models.skeleton import JOINT_INDEX as J
from bodypad.pipeline.run import Pipeline
from bodypad.plugins import make_plugin_manager
from bodypad.synthetic import World
from bodypad.view.skeleton import EDGES, PALETTE
from tests.reliability.scenes import SIZE, VOXEL_M, phases

FRAMES = (367, 370)


def main(out: str) -> None:
    world = World("woman", motion=phases(("arms_down", 1.0), ("arms_side", 2.0), ("arms_down", 8.0), ("ypose", 1.5),
                                         ("arms_down", 1.0)),
                  size=SIZE, seed=2, scenario=("empty_start:2", "bystander:3.5", "lighting_step:9"))
    cfg = PadConfig.model_validate({"carve": {"voxel_m": VOXEL_M}, "fit": {"stature_to_the_voxel": True}})
    pipe = Pipeline(world.rig, cfg, make_plugin_manager(), processes=0, workers=1)
    rows = []
    for i in range(max(FRAMES) + 1):
        images, truth = world.render(i)
        res = pipe.process(FrameSet(index=i, t=i / world.fps, images=tuple(images)))
        if i in FRAMES:
            rows.append(draw(i, np.asarray(res.hull.centres), np.asarray(res.fit.labels), np.asarray(res.fit.joints),
                             np.asarray(truth.joints)))
    pipe.close()
    cv2.imwrite(out, np.vstack(rows), [cv2.IMWRITE_PNG_COMPRESSION, 9])
    print("wrote", out)


def draw(frame, pts, labels, fitted, true, scale=210):
    c = true[J["pelvis"]]
    panels = []
    for ax, name in ((0, "side (x-z)"), (1, "front (y-z)")):
        img = np.full((int(2.1 * scale), int(1.6 * scale), 3), 255, np.uint8)

        def px(p):
            return int((p[ax] - c[ax] + 0.8) * scale), int((2.0 - p[2]) * scale)

        for q, lab in zip(pts, labels):
            col = (150, 150, 150) if lab < 0 else tuple(int(x) for x in PALETTE[lab % len(PALETTE)])
            cv2.circle(img, px(q), 2, col, -1)
        for jj, col in ((true, (0, 160, 0)), (fitted, (0, 0, 255))):
            if not np.all(np.isfinite(jj)):
                continue
            for a, b in EDGES:
                cv2.line(img, px(jj[a]), px(jj[b]), col, 2)
            cv2.circle(img, px(jj[J["left_hand"]]), 6, col, 2)
        cv2.putText(img, f"frame {frame} {name}", (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1)
        panels.append(img)
    return np.hstack(panels)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else str(Path(__file__).parent / "images" / "ypose_phantom_dive.png"))
