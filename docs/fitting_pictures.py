"""Pictures of fitted skeletons for docs/fitting.md: hard cases over voxels and over camera images.

    python docs/fitting_pictures.py [--subject woman] [--phase hands_head ...]

Plays a short scripted sequence (T-pose, sticky arms, hands at the head,
Y-pose, bow) on the synthetic world, carves the *true* silhouettes (4
cameras, 640×480, 20 mm voxels) and tracks it. For the middle frame of each
asked phase it draws the hull from the player's front and side (voxels
coloured by the fitter's part labels, grey = torso/head, pale = unlabelled),
the fitted skeleton (black, thick) over the true one (green, thin), and the
same two skeletons over two camera images (fitted red, true green).
Writes docs/images/fit_<subject>_<phase>.png.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

IMAGES = Path(__file__).resolve().parent / "images"

#: part label → BGR (head, torso, left/right upper arm, left/right lower arm, legs …)
COLOURS = [(200, 200, 200), (160, 160, 160), (60, 60, 230), (230, 60, 60), (60, 160, 255), (255, 160, 60),
           (60, 200, 60), (200, 60, 200), (120, 240, 120), (240, 120, 240)]


def hard_phases():
    from bodypad.synthetic.motion import Phase

    return [Phase("tpose", 2.5), Phase("arms_down", 1.0), Phase("sticky_arms", 2.0), Phase("arms_down", 0.8),
            Phase("hands_head", 2.0), Phase("arms_down", 0.8), Phase("ypose", 1.5), Phase("bow", 1.5),
            Phase("arms_down", 1.0)]


def voxel_view(pts, labels, fit, truth, e1, e2, centre, title, size=(360, 480), scale=200.0) -> np.ndarray:
    """Orthographic view along e1 × e2 (image right e1, image up e2), far voxels drawn first."""
    from bodypad.models.skeleton import BONES, JOINT_INDEX as J

    W, H = size
    img = np.full((H, W, 3), 255, np.uint8)

    def px(P):
        d = P - centre
        return np.stack([W / 2 + scale * (d @ e1), H / 2 - scale * (d @ e2)], -1)

    order = np.argsort(pts @ np.cross(e1, e2))
    for (u, v), lab in zip(px(pts[order]).astype(int), labels[order]):
        col = COLOURS[lab] if lab >= 0 else (225, 225, 225)
        cv2.rectangle(img, (u - 2, v - 2), (u + 2, v + 2), tuple(int(0.55 * x + 0.45 * 255) for x in col), -1)
    for sk, col, th in ((truth, (0, 140, 0), 1), (fit, (0, 0, 0), 2)):
        q = px(sk).astype(int)
        for a, b in BONES.values():
            cv2.line(img, tuple(q[J[a]]), tuple(q[J[b]]), col, th, cv2.LINE_AA)
        for p in q:
            cv2.circle(img, tuple(p), th + 1, col, -1, cv2.LINE_AA)
    q = px(fit).astype(int)
    for side, k in (("L", J["left_hand"]), ("R", J["right_hand"])):
        cv2.putText(img, side, tuple(q[k] + [4, -4]), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, title, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    return img


def camera_overlay(img, cam, sk, col, th) -> None:
    from bodypad.models.skeleton import BONES, JOINT_INDEX as J

    uv = cam.project(sk)
    for a, b in BONES.values():
        p, q = uv[J[a]], uv[J[b]]
        if np.all(np.isfinite([*p, *q])):
            cv2.line(img, tuple(np.round(p).astype(int)), tuple(np.round(q).astype(int)), col, th, cv2.LINE_AA)


def picture(subject: str, phases: list[str]) -> list[Path]:
    from bodypad.models.config import PadConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.models.skeleton import JOINT_INDEX as J
    from bodypad.pipeline.carve import Carver
    from bodypad.pipeline.fit import Tracker
    from bodypad.synthetic import World

    world = World(subject=subject, motion=hard_phases(), scenario=("empty_start:1",))
    lo, hi = world.play_volume
    config = PadConfig()
    grid = VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=0.02)
    carver = Carver(world.cameras, grid, config.carve)
    tracker = Tracker(config.fit, grid, cameras=world.cameras)
    hits: dict[str, list] = {}
    for i in range(world.n_frames):
        truth = world.truth(i)
        hull = carver.carve(truth.player_masks)
        res = tracker.update(hull, truth.t)
        if truth.phase in phases and res.tracked:
            hits.setdefault(truth.phase, []).append((i, hull, res, truth.joints))
    out = []
    for ph in phases:
        if ph not in hits:
            continue
        i, hull, res, tj = hits[ph][len(hits[ph]) // 2]
        err = float(np.linalg.norm(res.joints - tj, axis=1).mean() * 1000)
        lat = tj[J["left_shoulder"]] - tj[J["right_shoulder"]]
        lat[2] = 0
        lat /= np.linalg.norm(lat)
        up = np.array([0.0, 0.0, 1.0])
        c = tj.mean(0)
        top = np.hstack([voxel_view(hull.centres, res.labels, res.joints, tj, -lat, up, c,
                                    f"{subject} {ph} frame {i}: {err:.0f} mm"),
                         voxel_view(hull.centres, res.labels, res.joints, tj, np.cross(lat, up), up, c, "side")])
        images, _ = world.render(i)
        cams = []
        for k in (0, 2):
            im = images[k].copy()
            camera_overlay(im, world.cameras[k], tj, (0, 200, 0), 1)
            camera_overlay(im, world.cameras[k], res.joints, (0, 0, 255), 2)
            cams.append(cv2.resize(im, (360, 270)))
        fn = IMAGES / f"fit_{subject}_{ph}.png"
        cv2.imwrite(str(fn), np.vstack([top, np.hstack(cams)]))
        out.append(fn)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subject", action="append", default=None)
    ap.add_argument("--phase", action="append", default=None)
    args = ap.parse_args()
    IMAGES.mkdir(parents=True, exist_ok=True)
    for s in args.subject or ["woman", "man", "broad_man"]:
        for fn in picture(s, args.phase or ["sticky_arms", "hands_head", "bow"]):
            print(fn)


if __name__ == "__main__":
    main()
