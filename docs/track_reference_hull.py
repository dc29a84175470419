"""Is the fit the limit on the Pose2Sim demo? The tracker on hulls made from the reference body itself.

Every voxel of the demo's grid inside the reference skeleton's capsules
(``tests/segment/realclip.py``'s BODY radii, grown by ``--grow`` metres) is
the hull of that frame: no ghost, no visual-hull phantoms, every view
agreeing. ``bodypad track``'s tracker (default config) fits the 100 frames
in order; the result is compared with the reference as issue 7 measures it
(``compare_to_trc``). Run from the repository root:
``python docs/track_reference_hull.py [--grow 0.04]`` (needs ../shared/data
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grow", type=float, default=0.0, help="grow the reference body by this, metres")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="fit config override (JSON value)")
    args = ap.parse_args()
    import json

    over = {k: json.loads(v) for k, v in (kv.split("=", 1) for kv in args.set)}
    from conftest import data_dir
    import realclip as rc

    from bodypad.cli.track import frame_record
    from bodypad.harness.track_metrics import compare_to_trc, read_trc
    from bodypad.io.rigfile import adapt_rig
    from bodypad.models.config import load_config
    from bodypad.models.config.carve import CarveConfig
    from bodypad.pipeline.carve import default_grid
    from bodypad.pipeline.run import Pipeline
    from bodypad.pipeline.types import Hull
    from bodypad.plugins import make_plugin_manager

    d = data_dir()
    if d is None or not (d / "pose2sim-demo").is_dir():
        print("real data not found: skipping")
        return
    demo = d / "pose2sim-demo"
    rig = adapt_rig(rc.load_rig(demo), [(1080, 1920)] * 4)
    ref = rc.load_reference(demo)
    grid = default_grid(rig, CarveConfig())
    ijk = np.stack(np.meshgrid(*[np.arange(k) for k in grid.shape], indexing="ij"), -1).reshape(-1, 3)
    centres = np.asarray(grid.lo) + (ijk + 0.5) * grid.voxel_m
    config = load_config(None)
    config = config.model_validate({**config.model_dump(), "fit": {**config.fit.model_dump(), **over}})
    pipe = Pipeline(rig, config, make_plugin_manager())
    records, sizes = [], []
    for i in range(len(ref)):
        box = np.all((centres >= np.nanmin(ref[i], 0) - 0.3) & (centres <= np.nanmax(ref[i], 0) + 0.3), axis=1)
        keep = np.flatnonzero(box)[outside_body(centres[box], ref[i]) <= args.grow]
        hull = Hull(indices=ijk[keep].astype(np.int32), centres=centres[keep],
                    views=np.full(len(keep), 4, np.uint8), n_views=4, voxel_m=grid.voxel_m)
        sizes.append(len(hull))
        t = i / 60.0
        records.append(frame_record(i, t, pipe.tracker.update(hull, t), None, []))
    frames, markers = read_trc(next((demo / "reference").glob("*.trc")))
    m = compare_to_trc(records, frames, markers)
    print(f"reference hulls grown {args.grow} m: median {int(np.median(sizes))} voxels; "
          f"tracked {m['tracked_fraction']:.2f}, mean of per-point medians {1000 * m['mean_of_medians_m']:.0f} mm")
    print({k: round(1000 * v) for k, v in m["per_point_median_m"].items()})


if __name__ == "__main__":
    main()
