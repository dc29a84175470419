"""Carving speed and memory for ``bodypad bench``, measured side by side in one run (medians).

The lead's bench calls :func:`bench_carve` per voxel size on the synthetic
player's masks (a scripted, moving sequence) and :func:`bench_lut_memory`
for the 4- and 8-camera tables at 10 mm.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

import cv2
import numpy as np

from bodypad.camera import CameraGroup
from bodypad.models.config.carve import CarveConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.carve import Carver, default_grid
from bodypad.pipeline.carve_lut import build_lut, estimate_lut_mb

__all__ = ["bench_carve", "bench_lut_memory", "naive_carve"]

Masks = Sequence[np.ndarray | None]


def _grid(cameras: CameraGroup, voxel_m: float, bounds) -> VoxelGridSpec:
    """The grid over ``bounds`` ((lo), (hi)) metres — e.g. ``world.play_volume`` — or derived from the cameras."""
    if bounds is not None:
        bounds = tuple(tuple(float(x) for x in v) for v in bounds)
    cfg = CarveConfig(voxel_m=voxel_m, bounds=bounds)
    return default_grid(cameras.to_rig(), cfg)


def naive_carve(cameras: CameraGroup, centres: np.ndarray, masks: Masks, *, tolerance: int = 0,
                min_views: int = 2) -> np.ndarray:
    """The baseline: cv2.projectPoints of every voxel centre into every camera, this frame → (N,) bool hull."""
    seen = np.zeros(len(centres), np.int16)
    votes = np.zeros(len(centres), np.int16)
    pts = centres.reshape(-1, 1, 3)
    for cam, m in zip(cameras, masks):
        if m is None:
            continue
        w, h = cam.size
        uv, _ = cv2.projectPoints(pts, cam.rvec, cam.t, cam.K, cam.dist)
        uv = uv.reshape(-1, 2)
        z = cam.to_camera(centres)[:, 2]
        u = np.floor(uv[:, 0] + 0.5)
        v = np.floor(uv[:, 1] + 0.5)
        ok = (z > 0) & (u >= 0) & (u < w) & (v >= 0) & (v < h)
        seen += ok
        votes[ok] += np.asarray(m)[v[ok].astype(np.intp), u[ok].astype(np.intp)] != 0
    return votes >= np.maximum(seen - tolerance, min_views)


def _median_ms(fn, frames: Sequence[Masks]) -> float:
    ts = []
    for m in frames:
        t0 = time.perf_counter()
        fn(m)
        ts.append((time.perf_counter() - t0) * 1e3)
    return float(np.median(ts))


def bench_carve(voxel_m: float, masks_sequence: Sequence[Masks], cameras: CameraGroup, *,
                bounds=None, naive_frames: int = 3, config: CarveConfig | None = None) -> dict[str, Any]:
    """Carving time per frame against naive projection, in one run.

    Parameters
    ----------
    voxel_m:
        Voxel edge, metres.
    masks_sequence:
        Frames of (H, W) bool masks, one per camera (None = absent), in
        order; should move every frame (a repeated frame flatters the
        incremental path).
    cameras:
        The cameras the masks come from.
    bounds:
        Play volume ((lo), (hi)) metres (the synthetic world's
        ``play_volume``); None = derived from the cameras.

    Returns ``{"ms": median wall time per frame (auto path, the pipeline's),
    "cpu_ms" (the same frames' thread CPU time: what the carve costs when the
    machine is shared), "ms_full",
    "ms_incremental" (each path forced; all three interleaved frame by frame), "naive_ms" (median of
    cv2.projectPoints of every voxel centre each frame, over
    ``naive_frames`` frames of the same sequence; None if 0), "speedup"
    (naive_ms / ms), "lut_build_s", "lut_mb", "voxels", "hull_voxels_median",
    "frames", "paths" (frames per path in the auto run)}``.
    """
    grid = _grid(cameras, voxel_m, bounds)
    cfg = (config or CarveConfig()).model_copy(update={"voxel_m": voxel_m, "path": "auto"})
    carver = Carver(cameras, grid, cfg)
    inc = Carver(cameras, grid, cfg, lut=carver.lut)  # its own incremental state, the same tables
    frames = list(masks_sequence)
    carver.carve(frames[0])  # start-up (a full carve from empty state), not timed
    inc.carve(frames[0], path="incremental")
    times: dict[str, list[float]] = {"auto": [], "full": [], "incremental": []}
    cpu: list[float] = []
    sizes = []
    for m in frames[1:]:  # interleaved, so that machine load hits every path alike
        c0 = time.thread_time()
        t0 = time.perf_counter()
        sizes.append(len(carver.carve(m)))
        t1 = time.perf_counter()
        cpu.append(time.thread_time() - c0)
        carver.carve(m, path="full")  # recompute: leaves the incremental state alone
        t2 = time.perf_counter()
        inc.carve(m, path="incremental")
        t3 = time.perf_counter()
        times["auto"].append(t1 - t0)
        times["full"].append(t2 - t1)
        times["incremental"].append(t3 - t2)
    med = {k: float(np.median(v) * 1e3) for k, v in times.items()}
    ms = med["auto"]
    paths = dict(carver.stats.auto_choices)
    paths["full"] -= 1  # the untimed start-up frame
    naive_ms = None
    if naive_frames > 0:
        centres = grid.centres()
        step = max(1, len(frames) // naive_frames)
        naive_ms = _median_ms(lambda m: naive_carve(cameras, centres, m, tolerance=cfg.tolerance,
                                                       min_views=cfg.min_views), frames[::step][:naive_frames])
    return {
        "ms": ms,
        "cpu_ms": float(np.median(cpu) * 1e3),
        "ms_full": med["full"],
        "ms_incremental": med["incremental"],
        "naive_ms": naive_ms,
        "speedup": None if naive_ms is None else naive_ms / ms,
        "lut_build_s": carver.stats.lut_build_s,
        "lut_mb": carver.stats.lut_mb,
        "state_mb": carver.stats.state_mb,
        "voxels": grid.count,
        "hull_voxels_median": float(np.median(sizes)) if sizes else 0.0,
        "frames": len(frames) - 1,
        "paths": paths,
    }


def bench_lut_memory(cameras: CameraGroup, *, voxel_m: float = 0.01, bounds=None,
                     build: bool = True) -> dict[str, float]:
    """Tables' memory for these cameras at ``voxel_m``: the up-front estimate and (``build``) the real tables.

    Returns ``{"cameras", "voxel_m", "estimate_mb", "lut_mb", "lut_build_s"}``
    (the last two only when built).
    """
    grid = _grid(cameras, voxel_m, bounds)
    out: dict[str, float] = {"cameras": len(cameras), "voxel_m": voxel_m,
                             "estimate_mb": estimate_lut_mb(grid, [tuple(c.size) for c in cameras])}  # type: ignore[misc]
    if build:
        lut = build_lut(cameras, grid, max_memory_mb=1e9)
        out["lut_mb"] = lut.mb
        out["lut_build_s"] = lut.build_s
        del lut
    return out
