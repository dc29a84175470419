"""The Pose2Sim demo's reference body carved through its own four cameras: what the visual hull alone costs.

Every frame, the reference skeleton's capsules (``tests/segment/realclip.py``'s BODY radii) are drawn into
each of the demo's four views as perfect silhouettes (no segmentation error at all); bodypad's carver carves
them (20 mm voxels) and ``bodypad track``'s tracker fits the 100 frames in order; the result is compared
with the reference as issue 7 measures it (``compare_to_trc``). Against ``docs/track_reference_hull.py``
(the capsules' voxels themselves) this adds exactly the 4-view hull's phantom volume — on this rig, whose
cameras face each other in pairs, a third of the hull.

Run from the repository root (needs ../shared/data or $BODYPAD_DATA):
``python docs/track_reference_silhouettes.py [--set KEY=VALUE ...] [--picture OUT.png --frames 20,50,80]``.
The picture shows, per frame, the hull seen from above and from two sides (grey; with the cover on, the
voxels it drops in light red), the reference skeleton green, the fit red. See docs/fitting.md *2026-12-24*.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "segment"))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "docs"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="fit config override (JSON value)")
    ap.add_argument("--picture", metavar="PNG", help="draw the hull and the fit at --frames")
    ap.add_argument("--frames", default="20,50,80", help="frames of the picture (comma-separated)")
    args = ap.parse_args()
    over = {k: json.loads(v) for k, v in (kv.split("=", 1) for kv in args.set)}
    import logging

    logging.getLogger("bodypad").setLevel(logging.ERROR)  # the codec-padding notes of the rig
    import realclip as rc

    from bodypad.cli.track import frame_record
    from bodypad.harness.track_metrics import compare_to_trc, read_trc
    from bodypad.pipeline.run import Pipeline
    from bodypad.plugins import make_plugin_manager
    from track_reference_hull import load_demo, outside_body

    loaded = load_demo(over)
    if loaded is None:
        print("real data not found: skipping")
        return
    demo, rig, ref, config = loaded
    pipe = Pipeline(rig, config, make_plugin_manager(), processes=0)
    frames_pic = {int(f) for f in args.frames.split(",")} if args.picture else set()
    records, sizes, far, rows = [], [], [], []
    for i in range(len(ref)):
        masks = [rc.reference_body(c, ref[i], (1080, 1920)) for c in pipe.cameras.cameras]
        hull = pipe.carver.carve(masks)
        kept = pipe.tracker._phantom_cover(hull, np.asarray(hull.centres)) if i in frames_pic else None
        fit = pipe.tracker.update(hull, i / 60.0)
        records.append(frame_record(i, i / 60.0, fit, None, []))
        sizes.append(len(hull))
        far.append(float(np.mean(outside_body(hull.centres, ref[i]) > 0.10)))
        if i in frames_pic:
            rows.append(_views(i, hull.centres, kept, np.asarray(fit.joints), ref[i]))
    frames, markers = read_trc(next((demo / "reference").glob("*.trc")))
    m = compare_to_trc(records, frames, markers)
    print(f"reference silhouettes carved: median {int(np.median(sizes))} voxels, {100 * np.median(far):.0f} % more "
          f"than 10 cm outside the body; tracked {m['tracked_fraction']:.2f}, mean of per-point medians "
          f"{1000 * m['mean_of_medians_m']:.0f} mm", over or "(defaults)")
    print({k: round(1000 * v) for k, v in m["per_point_median_m"].items()})
    if rows:
        import cv2

        cv2.imwrite(args.picture, np.vstack(rows), [cv2.IMWRITE_PNG_COMPRESSION, 9])
        print("wrote", args.picture)


def _views(frame: int, pts: np.ndarray, kept: np.ndarray | None, fitted: np.ndarray, ref: np.ndarray,
           scale: int = 150, half: float = 1.2) -> np.ndarray:
    """Top (x, y), front (x, z) and side (y, z) views around the reference body's centre."""
    import cv2
    import realclip as rc

    from bodypad.harness.track_metrics import TRC_NAMES
    from bodypad.models.skeleton import JOINT_INDEX as J
    from bodypad.view.skeleton import EDGES

    true = np.full((15, 3), np.nan)
    for n, mk in TRC_NAMES.items():
        true[J[n]] = ref[rc.TRC_NAMES.index(mk)]
    centre = np.nanmean(true, axis=0)
    dropped = np.zeros(len(pts), bool)
    if kept is not None:
        dropped[:] = True
        dropped[kept] = False
    panels = []
    for a, b, name in ((0, 1, "from above"), (0, 2, "x-z"), (1, 2, "y-z")):
        n = int(2 * half * scale)
        img = np.full((n, n, 3), 255, np.uint8)

        def px(p):
            return int((p[a] - centre[a] + half) * scale), int((half - (p[b] - centre[b])) * scale)

        order = np.argsort(pts[:, 3 - a - b])
        for q, gone in zip(pts[order], dropped[order]):
            cv2.circle(img, px(q), 1, (170, 170, 255) if gone else (150, 150, 150), -1)
        for jj, col in ((true, (0, 160, 0)), (fitted, (0, 0, 230))):
            for e0, e1 in EDGES:
                if np.all(np.isfinite(jj[[e0, e1]])):
                    cv2.line(img, px(jj[e0]), px(jj[e1]), col, 2)
        label = f"frame {frame}, {name}" + ("" if kept is None else f", {dropped.sum()} of {len(pts)} dropped")
        cv2.putText(img, label, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1)
        panels.append(img)
    return np.hstack(panels)


if __name__ == "__main__":
    main()
