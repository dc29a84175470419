"""The torso's left-right direction on a 4-view hull: least-squares line against the cameras' tangents (docs/fitting.md).

    python docs/lateral_tangents_picture.py   # writes docs/images/lateral_tangents.png

For frames of the man's scripted session, carved from the TRUE masks (no segmentation error), the
upper torso slab (0.1-0.5 of the torso length below the true neck, within 0.3 m of the true spine) is
drawn from above in the plane across the spine: grey voxels, each camera's two outermost rays past the
slab (thin), the true shoulder line (green), the slab's least-squares line (red: the paper's) and the
major axis of the ellipse tangent to the rays (blue: ``fit.lateral_from = "tangents"``). The hull's
section is the polygon the rays cut out; its corners pull the line round.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

IMAGES = Path(__file__).resolve().parent / "images"


def panel(pts: np.ndarray, joints: np.ndarray, cams: np.ndarray, title: str, size: int = 420,
          scale: float = 520.0) -> np.ndarray:
    from bodypad.models.skeleton import JOINT_INDEX as J
    from bodypad.pipeline.fit import torso as ts
    from bodypad.pipeline.fit.geometry import line_fit_2d

    neck, pelvis = joints[J["neck"]], joints[J["pelvis"]]
    length = float(np.linalg.norm(pelvis - neck))
    axis = (pelvis - neck) / length
    c = ts.neck_coords(pts, neck, axis)
    up = (c.r2 <= 0.09) & (c.s >= 0.1 * length) & (c.s <= 0.5 * length)
    basis, xy = ts._projected(c.d[up], axis)
    cam2 = (cams - neck) @ basis.T
    sh = (joints[J["left_shoulder"]] - joints[J["right_shoulder"]]) @ basis.T
    line = line_fit_2d(xy)[0]
    tang = ts.tangent_direction(xy, cam2, 0.01)
    img = np.full((size, size, 3), 255, np.uint8)
    o = xy.mean(axis=0)

    def px(p):
        q = (np.asarray(p) - o) * scale
        return int(round(size / 2 + q[0])), int(round(size / 2 - q[1]))

    for p in xy:
        x, y = px(p)
        cv2.rectangle(img, (x - 5, y - 5), (x + 5, y + 5), (200, 200, 200), -1)
    for cam in cam2:  # each camera's outermost rays past the slab
        v = xy - cam
        ang = np.arctan2(v[:, 1], v[:, 0])
        base = np.arctan2(*(o - cam)[::-1])
        rel = (ang - base + np.pi) % (2 * np.pi) - np.pi
        for a in (rel.min(), rel.max()):
            d = np.array([np.cos(base + a), np.sin(base + a)])
            t0 = float((o - cam) @ d)
            cv2.line(img, px(cam + d * (t0 - 0.4)), px(cam + d * (t0 + 0.4)), (150, 150, 150), 1, cv2.LINE_AA)

    def axis_line(d, col, th):
        d = np.asarray(d) / np.linalg.norm(d)
        cv2.line(img, px(o - d * 0.25), px(o + d * 0.25), col, th, cv2.LINE_AA)

    def deg(d):
        return float(np.degrees(np.arccos(min(1.0, abs(float(d @ sh) / np.linalg.norm(d) / np.linalg.norm(sh))))))

    axis_line(sh, (0, 170, 0), 3)
    axis_line(line, (0, 0, 230), 2)
    if tang is not None:
        axis_line(tang, (230, 80, 0), 2)
    cv2.putText(img, title, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, f"line {deg(line):.1f} deg off", (8, size - 30), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 230), 1,
                cv2.LINE_AA)
    if tang is not None:
        cv2.putText(img, f"tangents {deg(tang):.1f} deg off", (8, size - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                    (230, 80, 0), 1, cv2.LINE_AA)
    return img


def main() -> None:
    from bodypad.models.config import PadConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.pipeline.carve import Carver
    from bodypad.synthetic import World

    world = World(subject="man", motion="session", seconds=60)
    lo, hi = world.play_volume
    grid = VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=0.02)
    carver = Carver(world.cameras, grid, PadConfig().carve)
    cams = np.array([c.centre for c in world.cameras])
    row = []
    for i in (300, 700, 1100):
        tr = world.truth(i)
        hull = carver.carve(tr.player_masks)
        row.append(panel(hull.centres, tr.joints, cams, f"man, session frame {i}"))
    IMAGES.mkdir(parents=True, exist_ok=True)
    fn = IMAGES / "lateral_tangents.png"
    cv2.imwrite(str(fn), np.hstack(row))
    print(fn)


if __name__ == "__main__":
    main()
