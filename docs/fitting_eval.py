"""The fitter alone on the synthetic world: true silhouettes → Carver → Tracker → fit metrics.

    python docs/fitting_eval.py --subject man --seconds 60 [--motion FILE.bvh] [--scenario leave_return]
                                [--set fit.KEY=VALUE ...]   (--seconds 0: the whole sequence)
    python docs/fitting_eval.py --pipeline --subject man --seconds 30 [--set fit.KEY=VALUE ...]

``--pipeline`` fits the hulls of the *full* pipeline (rendered images →
MOG2 → carve, as ``bodypad eval`` runs it): the first run carves them and
caches them in ``$BODYPAD_FIT_CACHE`` (default /tmp/bodypad_fit_cache),
later runs replay the cached hulls through a fresh player selector and
tracker, so fitter variants (``--set``) are compared on the same hulls
in seconds rather than minutes; the fit keys equal ``bodypad eval``'s.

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


def run(subject: str, motion: str, seconds: float | None, scenario: tuple[str, ...], voxel_m: float = 0.02,
        overrides: dict | None = None) -> dict:
    from bodypad.harness import fit_metrics as fm
    from bodypad.models.config import PadConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.pipeline.carve import Carver
    from bodypad.pipeline.fit import Tracker
    from bodypad.synthetic import World

    world = World(subject=subject, motion=Path(motion) if motion.endswith((".bvh", ".json")) else motion,
                  seconds=seconds, scenario=scenario)
    lo, hi = world.play_volume
    config = PadConfig.model_validate({"fit": overrides or {}})
    grid = VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=voxel_m)
    carver = Carver(world.cameras, grid, config.carve)
    tracker = Tracker(config.fit, grid, cameras=world.cameras)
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


def _cache_path(subject: str, motion: str, seconds: float | None) -> Path:
    import os

    root = Path(os.environ.get("BODYPAD_FIT_CACHE", "/tmp/bodypad_fit_cache"))
    return root / f"{subject}_{Path(motion).stem}_{seconds}.pkl"


def pipeline_hulls(subject: str, motion: str, seconds: float | None) -> dict:
    """The full pipeline's hulls and light truths of one sequence (carved once, then cached)."""
    import pickle

    import numpy as np

    from bodypad.harness import eval as ev

    path = _cache_path(subject, motion, seconds)
    if path.is_file():
        with path.open("rb") as f:
            return pickle.load(f)
    from bodypad.capture.backend import FrameSet
    from bodypad.models.config import PadConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.pipeline.run import Pipeline
    from bodypad.plugins import make_plugin_manager
    from bodypad.synthetic import World

    world = World(subject=subject, motion=Path(motion) if motion.endswith((".bvh", ".json")) else motion,
                  cameras=4, seconds=seconds)
    lo, hi = world.play_volume
    config = PadConfig.model_validate({"carve": {"voxel_m": 0.02}})
    grid = VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=0.02)
    pipe = Pipeline(world.rig, config, make_plugin_manager(), grid=grid)
    out = {"grid": (tuple(lo), tuple(hi), 0.02), "t": [], "idx": [], "views": [], "n_views": [], "truths": []}
    for i in range(world.n_frames):
        images, truth = world.render(i)
        res = pipe.process(FrameSet(index=i, t=truth.t, images=tuple(images)))
        out["t"].append(truth.t)
        out["idx"].append(np.asarray(res.hull.indices, np.int16))
        out["views"].append(np.asarray(res.hull.views, np.uint8))
        out["n_views"].append(int(res.hull.n_views))
        out["truths"].append(ev._light_truth(truth))
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:
        pickle.dump(out, f)
    return out


def run_pipeline(subject: str, motion: str, seconds: float | None, overrides: dict | None = None) -> dict:
    """The fit keys of ``bodypad eval`` from the cached full-pipeline hulls, with ``overrides`` of the fit config."""
    import time

    import numpy as np

    from bodypad.harness import fit_metrics as fm
    from bodypad.models.config import PadConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.pipeline.fit import Tracker
    from bodypad.pipeline.select import PlayerSelector
    from bodypad.pipeline.types import Hull

    data = pipeline_hulls(subject, motion, seconds)
    lo, hi, vox = data["grid"]
    grid = VoxelGridSpec(lo=lo, hi=hi, voxel_m=vox)
    config = PadConfig.model_validate({"carve": {"voxel_m": vox}, "fit": overrides or {}})
    from bodypad.synthetic import World

    cams = World(subject=subject, motion=Path(motion) if motion.endswith((".bvh", ".json")) else motion,
                 cameras=4, seconds=1.0).cameras  # the rig the cached hulls were carved with
    tracker = Tracker(config.fit, grid, cameras=cams)
    selector = PlayerSelector(grid, min_voxels=config.fit.min_voxels)
    joints, tracked, ms = [], [], []
    for t, idx, views, nv in zip(data["t"], data["idx"], data["views"], data["n_views"]):
        ijk = idx.astype(np.int32)
        hull = Hull(indices=ijk, centres=grid.index_to_centre(ijk), views=views, n_views=nv, voxel_m=vox)
        t0 = time.perf_counter()
        res = selector.track(tracker, hull, t)
        ms.append((time.perf_counter() - t0) * 1e3)
        joints.append(res.joints if res.tracked else None)
        tracked.append(bool(res.tracked))
    truths = data["truths"]
    counted = [bool(tr.in_volume and tr.player_present) for tr in truths]
    out = fm.summarise([SimpleNamespace(truths=truths, joints=joints, tracked=tracked)], [counted])
    out["fit_ms_median"] = float(np.median(ms))
    return out


def summary_line(label: str, out: dict) -> str:
    """One readable row: MPJPE, tracked, good/poor per bone group, fit ms."""
    ft = out["fit_table"]
    groups = " ".join(f"{g[:9]}={v['good']:.2f}/{v['poor']:.2f}" for g, v in ft.items())
    return (f"{label:<28} mpjpe={out['mpjpe_m'] * 1e3:6.1f} tracked={out['tracked_fraction']:.3f} {groups}"
            f" ms={out.get('fit_ms_median', float('nan')):.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subject", default="man")
    ap.add_argument("--motion", default="session")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--scenario", action="append", default=None)
    ap.add_argument("--pipeline", action="store_true", help="fit the full pipeline's (cached) hulls")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="fit config override (JSON value)")
    args = ap.parse_args()
    seconds = args.seconds if args.seconds > 0 else None  # 0: the whole sequence
    over = {}
    for kv in args.set:
        k, v = kv.split("=", 1)
        try:
            over[k.removeprefix("fit.")] = json.loads(v)
        except json.JSONDecodeError:
            over[k.removeprefix("fit.")] = v
    if args.pipeline:
        out = run_pipeline(args.subject, args.motion, seconds, over)
        print(summary_line(f"{args.subject}/{Path(args.motion).stem} {' '.join(args.set)}", out))
        return
    out = run(args.subject, args.motion, seconds, tuple(["empty_start"] + (args.scenario or [])), overrides=over)
    if args.set:
        print(summary_line(f"{args.subject}/{Path(args.motion).stem} {' '.join(args.set)}", out))
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
