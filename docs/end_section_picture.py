"""The picture of docs/fitting.md's *hands and feet onto their section*: the man's session, frame 1700.

    python docs/end_section_picture.py      (first run carves the session's hulls: ~5 min; cached after)

The full pipeline's hull (docs/fitting_eval.py ``pipeline_hulls``) is replayed through the tracker twice,
with ``end_recentre`` off and on. Left: a horizontal slice of the hull through the shanks (z = 0.25 m, the
player's front up, his right to the right), true shank axes green, the phantom volume behind the right calf.
Middle and right: the legs from the side (front to the right) with ``end_recentre`` off and on — voxels grey,
the fitted legs black, the true ones green. Writes docs/images/fit_end_section_man.png.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

FRAME, Z_SLICE = 1700, 0.25
OUT = Path(__file__).resolve().parent / "images" / "fit_end_section_man.png"


def replay(data: dict, frame: int, overrides: dict) -> np.ndarray:
    from bodypad.models.config import PadConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.pipeline.fit import Tracker
    from bodypad.pipeline.select import PlayerSelector
    from bodypad.pipeline.types import Hull
    from bodypad.synthetic import World

    lo, hi, vox = data["grid"]
    grid = VoxelGridSpec(lo=lo, hi=hi, voxel_m=vox)
    cfg = PadConfig.model_validate({"carve": {"voxel_m": vox}, "fit": overrides})
    tracker = Tracker(cfg.fit, grid, cameras=World(subject="man", motion="session", cameras=4, seconds=1.0).cameras)
    selector = PlayerSelector(grid, min_voxels=cfg.fit.min_voxels)
    for i in range(frame + 1):
        ijk = data["idx"][i].astype(np.int32)
        hull = Hull(indices=ijk, centres=grid.index_to_centre(ijk), views=data["views"][i], n_views=data["n_views"][i],
                    voxel_m=vox)
        res = selector.track(tracker, hull, data["t"][i])
    return np.asarray(res.joints)


def main() -> None:
    import fitting_eval as fe
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.models.skeleton import JOINT_INDEX as J

    data = fe.pipeline_hulls("man", "session", None)
    lo, hi, vox = data["grid"]
    pts = VoxelGridSpec(lo=lo, hi=hi, voxel_m=vox).index_to_centre(data["idx"][FRAME].astype(np.int32))
    T = np.asarray(data["truths"][FRAME].joints)
    fits = {"off": replay(data, FRAME, {"end_recentre": []}), "on": replay(data, FRAME, {})}
    lat = T[J["left_hip"]] - T[J["right_hip"]]
    lat[2] = 0
    lat /= np.linalg.norm(lat)
    fwd = -np.cross([0.0, 0.0, 1.0], lat)
    c = T[J["pelvis"]].copy()
    legs = [("left_hip", "left_knee"), ("left_knee", "left_foot"), ("right_hip", "right_knee"), ("right_knee", "right_foot")]

    # slice through the shanks, seen from above
    S, W = 800.0, 360
    top = np.full((W, W, 3), 255, np.uint8)
    px = lambda p: (int(W / 2 + S * ((p - c) @ -lat)), int(W / 2 - S * ((p - c) @ fwd)))  # noqa: E731
    for p in pts[np.abs(pts[:, 2] - Z_SLICE) < vox / 2 + 1e-6]:
        u, v = px(p)
        h = int(S * vox / 2) - 1
        cv2.rectangle(top, (u - h, v - h), (u + h, v + h), (190, 190, 190), -1)
    for side in ("left", "right"):
        a, b = T[J[side + "_knee"]], T[J[side + "_foot"]]
        cv2.circle(top, px(a + (Z_SLICE - a[2]) / (b[2] - a[2]) * (b - a)), 6, (0, 150, 0), -1, cv2.LINE_AA)
    cv2.putText(top, f"hull at z = {Z_SLICE} m (front up)", (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(top, "phantom behind the right calf", (150, 330), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)

    panels = [top]
    S2, H2 = 600.0, 360
    for name, P in fits.items():
        img = np.full((H2, W, 3), 255, np.uint8)
        cz = 0.30
        q = lambda p: (int(W / 2 + S2 * ((p - c) @ fwd)), int(H2 / 2 - S2 * (p[2] - cz)))  # noqa: E731
        for p in pts[pts[:, 2] < 0.62]:
            u, v = q(p)
            cv2.rectangle(img, (u - 2, v - 2), (u + 2, v + 2), (215, 215, 215), -1)
        for sk, col, th in ((T, (0, 150, 0), 2), (P, (0, 0, 0), 2)):
            for a, b in legs:
                cv2.line(img, q(sk[J[a]]), q(sk[J[b]]), col, th, cv2.LINE_AA)
            for k in ("left_foot", "right_foot", "left_knee", "right_knee"):
                cv2.circle(img, q(sk[J[k]]), 4, col, -1, cv2.LINE_AA)
        err = 1e3 * np.linalg.norm(P[J["right_foot"]] - T[J["right_foot"]])
        cv2.rectangle(img, (0, 0), (W, 40), (255, 255, 255), -1)
        cv2.putText(img, f"end_recentre {name}: right foot {err:.0f} mm off", (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(img, "side view, front to the right", (6, 34), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
        panels.append(img)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(OUT), np.hstack(panels))
    print(OUT)


if __name__ == "__main__":
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    main()
