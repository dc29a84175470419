"""The Pose2Sim demo's own hulls, cached once, replayed through ``bodypad track``'s fitter in seconds.

``bodypad track`` on the demo takes one to two minutes, nearly all of it segmentation; the fitter alone takes a
few seconds. The first run tracks the clip as ``bodypad track`` does and caches, per frame, the hull the tracker
is given (``--cache``, default ``track_hulls_<segmenter>.npz`` in the current folder); later runs replay the cache
through a fresh tracker with ``bodypad track``'s recording fit (``bodypad.cli.track.recording_config``), any
``--set`` fit overrides on top, and compare the result with the reference as issue 7 does (``compare_to_trc``,
what ``bodypad track --reference`` prints). The replay of the unchanged fit reproduces the command's figure to the
decimal, so a change to the fitter can be measured on the real clip without re-segmenting it (the segmentation
is not replayed: a change there needs ``--refresh``).

Run from the repository root (needs ../shared/data or $BODYPAD_DATA):
``python docs/track_replay_hulls.py [--segmenter personseg|clip_mode] [--set KEY=VALUE ...] [--per-frame N]
[--picture OUT.png --frames 5,30,63] [--refresh]``. See docs/fitting.md *2026-12-24, second session*.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from urllib.parse import urlencode

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "segment"))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "docs"))

VIDEOS = [f"videos/cam0{i}.mp4" for i in range(1, 5)]


def cache_hulls(demo: Path, segmenter: str, path: Path) -> None:
    """Track the clip as ``bodypad track`` does, saving every hull handed to the tracker."""
    from bodypad.cli.track import track
    from bodypad.pipeline.fit import tracker as trm

    saved: list[tuple] = []
    update = trm.Tracker.update

    def recording_update(self, hull, t, *a, **k):  # type: ignore[no-untyped-def]
        saved.append((t, np.asarray(hull.indices), np.asarray(hull.centres), np.asarray(hull.views),
                      int(hull.n_views), float(hull.voxel_m)))
        return update(self, hull, t, *a, **k)

    trm.Tracker.update = recording_update
    try:
        n = sum(1 for _ in track(demo / "calibration" / "Calib.qca.txt", [demo / v for v in VIDEOS],
                                 segmenter=segmenter))
    finally:
        trm.Tracker.update = update
    sizes = np.array([len(s[1]) for s in saved])
    np.savez_compressed(path, t=np.array([s[0] for s in saved]), sizes=sizes,
                        indices=np.concatenate([s[1] for s in saved]), centres=np.concatenate([s[2] for s in saved]),
                        views=np.concatenate([s[3] for s in saved]), n_views=np.array([s[4] for s in saved]),
                        voxel_m=np.array([s[5] for s in saved]))
    print(f"cached {n} frames' hulls (median {int(np.median(sizes))} voxels) → {path}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segmenter", default="auto", help="personseg, clip_mode or auto (as bodypad track)")
    ap.add_argument("--cache", type=Path, default=None, help="the hulls' cache (.npz)")
    ap.add_argument("--refresh", action="store_true", help="track the clip again and rewrite the cache")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="fit config override (JSON value)")
    ap.add_argument("--per-frame", type=int, default=0, metavar="N", help="print every N-th frame's errors (mm)")
    ap.add_argument("--picture", metavar="PNG", help="draw the fit on the hull, in the body's frame, at --frames")
    ap.add_argument("--frames", default="5,30,63", help="frames of the picture (comma-separated)")
    args = ap.parse_args()
    logging.getLogger("bodypad").setLevel(logging.ERROR)  # the codec-padding notes of the rig
    from conftest import data_dir

    from bodypad.cli.track import frame_record, recording_config, resolve_segmenter
    from bodypad.harness.track_metrics import COMPARED, TRC_NAMES, compare_to_trc, format_comparison, read_trc
    from bodypad.pipeline.run import Pipeline
    from bodypad.pipeline.types import Hull
    from bodypad.plugins import make_plugin_manager

    d = data_dir()
    if d is None or not (d / "pose2sim-demo").is_dir():
        print("real data not found: skipping")
        return
    demo = d / "pose2sim-demo"
    reg = make_plugin_manager()
    seg = resolve_segmenter(args.segmenter, reg)
    cache = args.cache or Path(f"track_hulls_{seg}.npz")
    if args.refresh or not cache.exists():
        cache_hulls(demo, seg, cache)
    over = {k: json.loads(v) for k, v in (kv.split("=", 1) for kv in args.set)}
    cfg, _ = recording_config(None)
    cfg = cfg.model_validate({**cfg.model_dump(), "fit": {**cfg.fit.model_dump(), **over}})
    uri = "recorded://?" + urlencode([("calibration", str(demo / "calibration" / "Calib.qca.txt"))]
                                     + [("video", str(demo / v)) for v in VIDEOS])
    with reg.backend("recorded")(uri, rig=None, config=cfg) as backend:
        rig = backend.rig
    pipe = Pipeline(rig, cfg, reg, processes=0)
    z = np.load(cache)
    ends = np.cumsum(z["sizes"])
    frames_pic = {int(f) for f in args.frames.split(",")} if args.picture else set()
    ref = None
    records, rows = [], []
    for i, (a, b) in enumerate(zip(ends - z["sizes"], ends)):
        hull = Hull(indices=z["indices"][a:b], centres=z["centres"][a:b], views=z["views"][a:b],
                    n_views=int(z["n_views"][i]), voxel_m=float(z["voxel_m"][i]))
        t = float(z["t"][i])
        res = pipe.tracker.update(hull, t)
        records.append(frame_record(i, t, res, None, []))
        if i in frames_pic:
            import realclip as rc
            from track_reference_hull import body_view

            ref = rc.load_reference(demo) if ref is None else ref
            rows.append(body_view(i, hull.centres, np.asarray(res.labels), np.asarray(res.joints), ref[i], pipe.tracker))
    frames, markers = read_trc(next((demo / "reference").glob("*.trc")))
    m = compare_to_trc(records, frames, markers)
    print(f"{seg}, recording fit{' + ' + ' '.join(args.set) if args.set else ''}:")
    print(format_comparison(m))
    if args.per_frame:
        row = {int(f): k for k, f in enumerate(frames)}
        print("frame " + " ".join(f"{TRC_NAMES[p][:6]:>6s}" for p in COMPARED) + "   mean")
        for r in records[::args.per_frame]:
            k = row.get(r["frame"])
            if k is None or not r["tracked"]:
                continue
            e = [1000 * float(np.linalg.norm(np.asarray(r["joints"][p]) - markers[TRC_NAMES[p]][k])) for p in COMPARED]
            print(f"{r['frame']:5d} " + " ".join(f"{x:6.0f}" for x in e) + f" {np.mean(e):6.0f}")
    if rows:
        import cv2

        cv2.imwrite(args.picture, np.vstack(rows), [cv2.IMWRITE_PNG_COMPRESSION, 9])
        print("wrote", args.picture)


if __name__ == "__main__":
    main()
