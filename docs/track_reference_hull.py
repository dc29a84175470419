"""Is the fit the limit on the Pose2Sim demo? The tracker on hulls made from the reference body itself.

Every voxel of the demo's grid inside the reference skeleton's capsules
(``tests/segment/realclip.py``'s BODY radii, grown by ``--grow`` metres) is
the hull of that frame: no ghost, no visual-hull phantoms, every view
agreeing. ``bodypad track``'s tracker (default config) fits the 100 frames
in order; the result is compared with the reference as issue 7 measures it
(``compare_to_trc``). Run from the repository root:
``python docs/track_reference_hull.py [--grow 0.04] [--set KEY=VALUE] [--picture OUT.png --frames 35,50,72]``
(needs ../shared/data
or $BODYPAD_DATA). See docs/tracking-recordings.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "segment"))
sys.path.insert(0, str(ROOT / "tests"))


def outside_body(points: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """(M,) metres from each point to the reference body's surface (capsules; < 0 inside)."""
    import realclip as rc

    d = np.full(len(points), np.inf)
    for a, b, ra, rb in rc.BODY:
        pa, pb = ref[rc.TRC_NAMES.index(a)], ref[rc.TRC_NAMES.index(b)]
        ab = pb - pa
        t = np.clip(((points - pa) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
        d = np.minimum(d, np.linalg.norm(points - (pa + t[:, None] * ab), axis=1) - (ra + t * (rb - ra)))
    return d


def load_demo(fit_overrides: dict | None = None):
    """``(demo folder, rig, reference points (F, 21, 3), pad config with the fit overrides)``, or None without
    the data (../shared/data or $BODYPAD_DATA)."""
    from conftest import data_dir
    import realclip as rc

    from bodypad.io.rigfile import adapt_rig
    from bodypad.models.config import load_config

    d = data_dir()
    if d is None or not (d / "pose2sim-demo").is_dir():
        return None
    demo = d / "pose2sim-demo"
    rig = adapt_rig(rc.load_rig(demo), [(1080, 1920)] * 4)
    config = load_config(None)
    config = config.model_validate({**config.model_dump(), "fit": {**config.fit.model_dump(), **(fit_overrides or {})}})
    return demo, rig, rc.load_reference(demo), config


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grow", type=float, default=0.0, help="grow the reference body by this, metres")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="fit config override (JSON value)")
    ap.add_argument("--picture", metavar="PNG", help="draw the fit on the hull, in the body's frame, at --frames")
    ap.add_argument("--frames", default="35,50,72", help="frames of the picture (comma-separated)")
    args = ap.parse_args()
    import json

    over = {k: json.loads(v) for k, v in (kv.split("=", 1) for kv in args.set)}
    from bodypad.cli.track import frame_record
    from bodypad.harness.track_metrics import compare_to_trc, read_trc
    from bodypad.models.config.carve import CarveConfig
    from bodypad.pipeline.carve import default_grid
    from bodypad.pipeline.run import Pipeline
    from bodypad.pipeline.types import Hull
    from bodypad.plugins import make_plugin_manager

    loaded = load_demo(over)
    if loaded is None:
        print("real data not found: skipping")
        return
    demo, rig, ref, config = loaded
    grid = default_grid(rig, CarveConfig())
    ijk = np.stack(np.meshgrid(*[np.arange(k) for k in grid.shape], indexing="ij"), -1).reshape(-1, 3)
    centres = np.asarray(grid.lo) + (ijk + 0.5) * grid.voxel_m
    pipe = Pipeline(rig, config, make_plugin_manager())
    records, sizes, rows = [], [], []
    frames_pic = {int(f) for f in args.frames.split(",")} if args.picture else set()
    for i in range(len(ref)):
        box = np.all((centres >= np.nanmin(ref[i], 0) - 0.3) & (centres <= np.nanmax(ref[i], 0) + 0.3), axis=1)
        keep = np.flatnonzero(box)[outside_body(centres[box], ref[i]) <= args.grow]
        hull = Hull(indices=ijk[keep].astype(np.int32), centres=centres[keep],
                    views=np.full(len(keep), 4, np.uint8), n_views=4, voxel_m=grid.voxel_m)
        sizes.append(len(hull))
        t = i / 60.0
        res = pipe.tracker.update(hull, t)
        records.append(frame_record(i, t, res, None, []))
        if i in frames_pic:
            rows.append(body_view(i, hull.centres, np.asarray(res.labels), np.asarray(res.joints), ref[i], pipe.tracker))
    frames, markers = read_trc(next((demo / "reference").glob("*.trc")))
    m = compare_to_trc(records, frames, markers)
    print(f"reference hulls grown {args.grow} m: median {int(np.median(sizes))} voxels; "
          f"tracked {m['tracked_fraction']:.2f}, mean of per-point medians {1000 * m['mean_of_medians_m']:.0f} mm")
    print({k: round(1000 * v) for k, v in m["per_point_median_m"].items()})
    if rows:
        import cv2

        cv2.imwrite(args.picture, np.vstack(rows), [cv2.IMWRITE_PNG_COMPRESSION, 9])
        print("wrote", args.picture)


def body_view(frame: int, pts: np.ndarray, labels: np.ndarray, fitted: np.ndarray, ref: np.ndarray, tracker,
              scale: int = 330) -> np.ndarray:
    """Front and side views in the fitted body's frame (lateral / forward against down the spine): voxels by
    part label (grey unlabelled), reference joints green, fitted red, right elbow and hand with big circles."""
    import cv2
    import realclip as rc

    from bodypad.harness.track_metrics import TRC_NAMES
    from bodypad.models.skeleton import JOINT_INDEX as J
    from bodypad.view.skeleton import EDGES, PALETTE

    true = np.full((15, 3), np.nan)
    for n, m in TRC_NAMES.items():
        true[J[n]] = ref[rc.TRC_NAMES.index(m)]
    neck = fitted[J["neck"]]
    down = fitted[J["pelvis"]] - neck
    down /= np.linalg.norm(down)
    lat = tracker._state.lateral - down * float(tracker._state.lateral @ down)
    lat /= np.linalg.norm(lat)
    fwd = np.cross(lat, -down)
    panels = []
    for ax, depth, name in ((lat, fwd, "front (the player's left to the right)"), (fwd, -lat, "side (forward to the right)")):
        img = np.full((int(1.3 * scale), int(1.4 * scale), 3), 255, np.uint8)

        def px(p):
            d = p - neck
            return int((d @ ax + 0.7) * scale), int((d @ down + 0.35) * scale)

        order = np.argsort((pts - neck) @ depth)
        for q, lab in zip(pts[order], labels[order]):
            col = (170, 170, 170) if lab < 0 else tuple(int(x) for x in PALETTE[lab % len(PALETTE)])
            cv2.circle(img, px(q), 2, col, -1)
        for jj, col in ((true, (0, 160, 0)), (fitted, (0, 0, 255))):
            for a, b in EDGES:
                if np.all(np.isfinite(jj[[a, b]])):
                    cv2.line(img, px(jj[a]), px(jj[b]), col, 2)
            for h in ("right_elbow", "right_hand", "left_elbow", "left_hand"):
                if np.all(np.isfinite(jj[J[h]])):
                    cv2.circle(img, px(jj[J[h]]), 8 if h.startswith("right") else 4, col, 2)
        cv2.putText(img, f"frame {frame}, {name}", (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1)
        panels.append(img)
    return np.hstack(panels)


if __name__ == "__main__":
    main()
