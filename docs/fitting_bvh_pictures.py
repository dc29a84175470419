"""Before/after pictures of the fitter on a BVH motion: the same true-silhouette hulls, two fit configurations.

    python docs/fitting_bvh_pictures.py --subject man --motion ../shared/data/mocap/arms_bend_3945f.bvh \
        --frame 800 --before shoulder_jump='"hold"' --before torso_axis='"pivot"' --out NAME.png

Carves the *true* silhouettes (4 cameras, 640×480, 20 mm voxels) up to the
frame, tracks them with the default fit config and with the ``--before``
overrides (JSON values), and draws for each the hull from the player's
front, side and top (voxels coloured by part label, as in
``docs/fitting_pictures.py``; fitted skeleton black, truth green) and the
skeletons over camera 2 (fitted red, truth green). Writes docs/images/NAME.png.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np

from fitting_pictures import IMAGES, camera_overlay, voxel_view


def main() -> None:
    from bodypad.models.config import PadConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.models.skeleton import JOINT_INDEX as J
    from bodypad.pipeline.carve import Carver
    from bodypad.pipeline.fit import Tracker
    from bodypad.synthetic import World

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subject", default="man")
    ap.add_argument("--motion", required=True)
    ap.add_argument("--frame", type=int, required=True)
    ap.add_argument("--before", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    before = {k: json.loads(v) for k, v in (kv.split("=", 1) for kv in args.before)}
    world = World(subject=args.subject, motion=Path(args.motion), seconds=(args.frame + 1) / 25.0 + 1.0)
    lo, hi = world.play_volume
    grid = VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=0.02)
    carver = Carver(world.cameras, grid, PadConfig().carve)
    trackers = {"before": Tracker(PadConfig.model_validate({"fit": before}).fit, grid, cameras=world.cameras),
                "now": Tracker(PadConfig().fit, grid, cameras=world.cameras)}
    for i in range(args.frame + 1):
        truth = world.truth(i)
        hull = carver.carve(truth.player_masks)
        res = {k: tr.update(hull, truth.t) for k, tr in trackers.items()}
    tj = truth.joints
    lat = tj[J["left_shoulder"]] - tj[J["right_shoulder"]]
    lat[2] = 0
    lat /= np.linalg.norm(lat)
    up = np.array([0.0, 0.0, 1.0])
    c = tj.mean(0)
    images, _ = world.render(args.frame)
    rows = []
    for k, r in res.items():
        err = float(np.linalg.norm(r.joints - tj, axis=1).mean() * 1000)
        label = "now" if k == "now" else "before: " + " ".join(args.before)
        im = images[2].copy()
        camera_overlay(im, world.cameras[2], tj, (0, 200, 0), 1)
        camera_overlay(im, world.cameras[2], r.joints, (0, 0, 255), 2)
        rows.append(np.hstack([
            voxel_view(hull.centres, r.labels, r.joints, tj, -lat, up, c, f"{err:.0f} mm  {label}"[:58]),
            voxel_view(hull.centres, r.labels, r.joints, tj, np.cross(lat, up), up, c, "side"),
            voxel_view(hull.centres, r.labels, r.joints, tj, -lat, -np.cross(lat, up), c, "top"),
            np.vstack([cv2.resize(im, (360, 270), interpolation=cv2.INTER_AREA), np.full((210, 360, 3), 255, np.uint8)])]))
    fn = IMAGES / args.out
    cv2.imwrite(str(fn), np.vstack(rows))
    print(fn)


if __name__ == "__main__":
    main()
