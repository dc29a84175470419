"""The fitter alone on the synthetic world: true silhouettes → Carver → Tracker → fit metrics.

    python docs/fitting_eval.py --subject man --seconds 60 [--motion FILE.bvh] [--scenario leave_return]

Isolates the fitter from segmentation (``bodypad eval`` runs the whole
pipeline from rendered images). Prints the CONVENTIONS §6 fit keys
(MPJPE, per-joint error, fit table, tracked fraction) and re-acquisition
times, as computed by :mod:`bodypad.harness.fit_metrics`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from types import SimpleNamespace


def run(subject: str, motion: str, seconds: float | None, scenario: tuple[str, ...], voxel_m: float = 0.02) -> dict:
    from bodypad.harness import fit_metrics as fm
    from bodypad.models.config import PadConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.pipeline.carve import Carver
    from bodypad.pipeline.fit import Tracker
    from bodypad.synthetic import World

    world = World(subject=subject, motion=Path(motion) if motion.endswith((".bvh", ".json")) else motion,
                  seconds=seconds, scenario=scenario)
    lo, hi = world.play_volume
    config = PadConfig()
    grid = VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=voxel_m)
    carver = Carver(world.cameras, grid, config.carve)
    tracker = Tracker(config.fit, grid)
    truths, joints, tracked = [], [], []
    for i in range(world.n_frames):
        tr = world.truth(i)
        masks = [m * 0 if (tr.camera_dark and tr.camera_dark[k]) else m for k, m in enumerate(tr.player_masks)]
        res = tracker.update(carver.carve(masks), tr.t)
        truths.append(SimpleNamespace(joints=tr.joints, radii=tr.radii, t=tr.t, in_volume=tr.in_volume,
                                      player_present=tr.player_present, camera_dark=tuple(tr.camera_dark)))
        joints.append(res.joints if res.tracked else None)
        tracked.append(res.tracked)
    counted = [t.in_volume and t.player_present for t in truths]
    return fm.summarise([SimpleNamespace(truths=truths, joints=joints, tracked=tracked)], [counted])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subject", default="man")
    ap.add_argument("--motion", default="session")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--scenario", action="append", default=None)
    args = ap.parse_args()
    out = run(args.subject, args.motion, args.seconds, tuple(["empty_start"] + (args.scenario or [])))
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
