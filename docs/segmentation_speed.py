"""Segmentation cost side by side: the whole-frame path, the ROI path and MOG2.apply alone, one run.

On a shared machine only ratios measured in one run mean something: every
variant segments the same pre-rendered frame set in turn (man / locomotion,
4 views 640×480, walking, turning and arm movement), and the medians over
the frame sets after the learning phase and the T-pose are printed, in CPU
time of this thread (OpenCV on one thread) unless ``--wall``.

    python docs/segmentation_speed.py [--frames 200] [--wall] [--profile] [--variant NAME:FIELD=V,...]

``--variant`` (repeatable) adds a ``SegmentConfig`` with those fields changed
(dotted names for nested ones: ``roi.tile_px=64``) beside the default ROI path.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import cv2
import numpy as np

from bodypad.harness.seg_metrics import iou
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment import Segmenter
from bodypad.synthetic import World


class Mog2Alone:
    """``MOG2.apply`` per view and nothing else (learns the first 25 sets, then learning off)."""

    def __init__(self, n: int) -> None:
        self.models = [cv2.createBackgroundSubtractorMOG2(500, 6.0, False) for _ in range(n)]
        self.seen = 0

    def apply(self, images):
        rate = max(0.02, 1.0 / (self.seen + 1)) if self.seen < 25 else 0.0
        self.seen += 1
        return [m.apply(im, learningRate=rate) > 0 for m, im in zip(self.models, images)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--start", type=int, default=60, help="first frame set timed")
    ap.add_argument("--wall", action="store_true", help="wall time, OpenCV's default threads")
    ap.add_argument("--profile", action="store_true", help="cProfile of the ROI path")
    ap.add_argument("--variant", action="append", default=[], help="NAME:FIELD=V,... a changed SegmentConfig")
    args = ap.parse_args()
    if not args.wall:
        cv2.setNumThreads(1)
    clock = time.perf_counter if args.wall else time.thread_time
    world = World("man", motion="locomotion", cameras=4, size=(640, 480), seconds=args.frames / 25.0)
    frames, truths = [], []
    for i in range(world.n_frames):
        images, truth = world.render(i)
        frames.append(images)
        truths.append(truth.player_masks)
    variants = {"mog2 alone": Mog2Alone(4), "whole frame": Segmenter(world.rig, SegmentConfig(roi={"enabled": False})),
                "roi": Segmenter(world.rig, SegmentConfig())}
    for spec in args.variant:
        name, _, fields = spec.partition(":")
        over: dict = {}
        for item in filter(None, fields.split(",")):
            key, _, val = item.partition("=")
            *path, last = key.split(".")
            d = over
            for part in path:
                d = d.setdefault(part, {})
            d[last] = float(val) if "." in val else int(val)
        variants[name] = Segmenter(world.rig, SegmentConfig.model_validate(over))
    ms = {k: [] for k in variants}
    ious = {k: [] for k in variants}
    prof = cProfile.Profile(clock) if args.profile else None
    differing = 0
    for i, fs in enumerate(frames):
        out = {}
        for k, seg in variants.items():
            if prof is not None and k == "roi" and i >= args.start:
                prof.enable()
            t0 = clock()
            out[k] = seg.apply(fs)
            dt = clock() - t0
            if prof is not None and k == "roi" and i >= args.start:
                prof.disable()
            if i >= args.start:
                ms[k].append(dt * 1e3)
                ious[k] += [iou(m, t) for m, t in zip(out[k], truths[i]) if t.sum() > 200]
        differing += sum(int(np.count_nonzero(a != b)) for a, b in zip(out["whole frame"], out["roi"]))
    base = float(np.median(ms["mog2 alone"]))
    print(f"{'variant':12s} {'ms/set':>8s} {'x mog2':>7s} {'IoU':>7s}   ({'wall' if args.wall else 'CPU'} time)")
    for k in variants:
        med = float(np.median(ms[k]))
        print(f"{k:12s} {med:8.2f} {med / base:7.2f} {np.mean(ious[k]):7.4f}")
    roi = variants["roi"]
    print("roi paths per camera:", [roi.path_counts(c) for c in range(4)])  # type: ignore[attr-defined]
    print("pixels where roi != whole frame:", differing)
    if prof is not None:
        pstats.Stats(prof).sort_stats("tottime").print_stats(20)


if __name__ == "__main__":
    main()
