"""``bodypad bench``: speed and memory measured side by side in one run, medians.

Never timed assertions in tests: this machine is shared and noisy, so speed
is a report. Frames are rendered once before any timing (rendering excluded)
from a scripted sequence with walking and arm movement, so no frame repeats.

Keys (the performance issue): ``e2e_20mm``, ``e2e_10mm`` (through
``bodypad.open``: fps of frame sets whose results reach ``poll()``, the
median processing ms, and the median latency from a set's arrival to its
results), ``stages_ms_20mm``, ``carve_20mm`` (with the naive
``cv2.projectPoints`` reference measured in the same run), ``cameras_fps_20mm``,
``memory`` and ``machine``.

``memory``: this process's RSS holds the pre-rendered frames, so the pad's
own resident memory is measured in a subprocess
(:mod:`bodypad.harness.pad_memory`) fed from an on-disk frame cache opened
as a memory map: ``pad_mb_20mm`` / ``pad_mb_10mm`` (anonymous resident
memory after warm-up minus the interpreter's baseline) and ``growth_mb_20mm``
over ``growth_sets`` frame sets (15,000 = ten minutes at 25 fps).
"""

from __future__ import annotations

import gc
import json
import logging
import os
import platform
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from bodypad.capture.backend import Backend, FrameSet

__all__ = ["run_bench", "format_table", "machine", "rss_mb", "render_frames", "e2e", "write_frame_cache",
           "pad_memory"]

from bodypad.hookspecs import hookimpl

log = logging.getLogger(__name__)


def machine() -> dict[str, Any]:
    return {
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "opencv": cv2.__version__,
        "platform": platform.platform(),
    }


def rss_mb() -> float:
    """Resident memory of this process now, MB (Linux /proc; 0 where unknown)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def render_frames(n: int, *, cameras: int = 4, size: tuple[int, int] = (640, 480), seed: int = 0):
    """A moving-player sequence, pre-rendered: ``(world, frames, skip)``.

    The scripted ``locomotion`` motion: an empty scene (the background model
    learns from it) and a T-pose (the tracker initialises on it) — the first
    ``skip`` frame sets, delivered but not counted — then ``n`` counted sets of
    transitions, walking, turning, idle sway and arm movement, so no counted
    frame repeats. ``frames`` is a list of per-camera image lists.
    """
    from bodypad.synthetic import World

    fps = 25.0
    probe = World("man", motion="locomotion", cameras=cameras, size=size, seed=seed, seconds=60.0)
    phases = probe.truth_phases()
    skip = next(i for i, p in enumerate(phases) if p not in ("empty", "tpose"))
    world = World("man", motion="locomotion", cameras=cameras, size=size, seed=seed, seconds=(skip + n) / fps)
    frames = [world.frame(i) for i in range(world.n_frames)]
    return world, frames, skip


def write_frame_cache(frames: list, path: Path) -> Path:
    """Frame sets → one ``.npy`` (sets, cameras, H, W, 3) uint8 file, for :func:`pad_memory` to memory-map."""
    import numpy.lib.format as npf

    first = frames[0][0]
    arr = npf.open_memmap(path, mode="w+", dtype=np.uint8, shape=(len(frames), len(frames[0])) + first.shape)
    for i, fs in enumerate(frames):
        for c, im in enumerate(fs):
            arr[i, c] = im
    arr.flush()
    del arr
    return path


def pad_memory(cache: Path, *, voxel_m: float, sets: int, warm_sets: int, timeout_s: float = 7200.0) -> dict[str, Any]:
    """The pad's own memory, measured by :mod:`bodypad.harness.pad_memory` in a process of its own."""
    cmd = [sys.executable, "-m", "bodypad.harness.pad_memory", "--frames", str(cache), "--voxel", str(voxel_m),
           "--sets", str(sets), "--warm", str(warm_sets)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"pad memory run failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


class _FrameClock:
    """Observer plugin: when each frame's results became available (bodypad_on_frame)."""

    def __init__(self) -> None:
        self.done: list[tuple[int, float, float, float]] = []  # (index, arrival, done, processing ms)
        self.lock = threading.Lock()
        self.finished = threading.Condition(self.lock)
        self.last = -1

    @hookimpl
    def bodypad_on_frame(self, result: Any) -> None:
        now = time.perf_counter()
        ms = float(sum(result.timings_ms.values()))
        with self.lock:
            self.done.append((result.index, result.arrival, now, ms))
            self.last = max(self.last, int(result.index))
            self.finished.notify_all()


class _WarmThenLive(Backend):
    """A live source whose first ``warm`` sets wait for the pad (nothing dropped while the models learn and
    the tracker starts: a slow first set must not cost the whole measurement), then paced at ``fps``."""

    live = True

    def __init__(self, rig: Any, frames: list, *, fps: float, warm: int, clock: _FrameClock) -> None:
        self.rig, self.fps, self._frames, self._warm, self._clock = rig, float(fps), frames, warm, clock
        self._i = 0
        self._t0: float | None = None
        self._closed = False

    def read(self, timeout: float | None = None) -> FrameSet | None:
        if self._closed or self._i >= len(self._frames):
            return None
        i = self._i
        if i < self._warm:
            with self._clock.finished:
                self._clock.finished.wait_for(lambda: self._clock.last >= i - 1 or self._closed, timeout=600.0)
        else:
            if self._t0 is None:
                self._t0 = time.perf_counter() - i / self.fps
            delay = self._t0 + i / self.fps - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
        self._i += 1
        return FrameSet(index=i, t=i / self.fps, images=tuple(self._frames[i]), arrival=time.perf_counter())

    def close(self) -> None:
        self._closed = True


def _through_pad(world: Any, frames: list, *, voxel_m: float, live: bool, rate_fps: float,
                 seconds_cap: float, warm: int = 0) -> tuple[list[tuple[int, float, float, float]], dict[str, Any]]:
    import bodypad
    from bodypad.capture.memory import MemoryBackend

    clock = _FrameClock()
    lo, hi = world.play_volume
    cfg = {"carve": {"voxel_m": voxel_m, "bounds": [list(map(float, lo)), list(map(float, hi))]}}
    backend = (_WarmThenLive(world.rig, frames, fps=rate_fps, warm=warm, clock=clock) if live
               else MemoryBackend(world.rig, frames, fps=rate_fps))
    c_start = time.process_time() + _children_cpu_s()
    with bodypad.open(backend, config=cfg, plugins=[clock]) as pad:
        t_start = time.perf_counter()  # the cap is for the run, not for building the tables
        while not pad.ended and time.perf_counter() - t_start < seconds_cap:
            pad.poll()
            time.sleep(0.002)
        info = {"pipelined": bool(getattr(pad, "_split", False)),
                "segment_workers": int(getattr(pad.pipeline, "workers", 1)),
                "segment_processes": int(getattr(pad.pipeline.segmenter, "processes", 0))}
    info["cpu_s"] = time.process_time() + _children_cpu_s() - c_start  # the workers' CPU once they are waited for
    return list(clock.done), info


def _children_cpu_s() -> float:
    """CPU seconds of this process's finished (waited-for) children: the pad's segmentation workers."""
    import resource

    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return float(ru.ru_utime + ru.ru_stime)


def e2e(world: Any, frames: list, *, voxel_m: float, skip: int, latency_frames: int = 100,
        seconds_cap: float = 600.0) -> dict[str, Any]:
    """The device as a game uses it: frame sets in through ``bodypad.open``, results out.

    ``fps``: sustained throughput, from a source that offers frame sets as
    fast as the pad takes them (lock-step, so none is dropped and every
    counted set's results reached ``poll()``). ``ms_median``: processing time
    per set. ``latency_ms_median``: arrival → results available, from a live
    source paced at the camera rate (``world.fps``), stale sets dropped as
    for real cameras; its first ``skip`` sets wait for the pad (a slow
    start-up set must not make the live part start late and drop it all). The first ``skip`` sets (the empty scene the background
    model learns from) are delivered but not counted.
    """
    all_done, info = _through_pad(world, frames, voxel_m=voxel_m, live=False, rate_fps=world.fps,
                                  seconds_cap=seconds_cap)
    done = [d for d in all_done if d[0] >= skip]
    out: dict[str, Any] = {"fps": 0.0, "ms_median": float("nan"), "latency_ms_median": float("nan"),
                           "frames": len(done), **{k: v for k, v in info.items() if k != "cpu_s"}}
    if len(done) >= 3:
        out["fps"] = float((len(done) - 1) / max(done[-1][2] - done[0][2], 1e-9))
        out["ms_median"] = float(np.median([d[3] for d in done]))
        # CPU seconds of the whole process per frame set (every set, warm-up included): what the pad costs a
        # game on a shared machine, and with fps the parallelism it got (cpu_ms_per_set * fps / 1000 cores)
        out["cpu_ms_per_set"] = float(info["cpu_s"] / max(1, len(all_done)) * 1e3)
    if latency_frames <= 0:
        return out
    paced_all, _ = _through_pad(world, frames[: skip + latency_frames], voxel_m=voxel_m, live=True,
                                rate_fps=world.fps, seconds_cap=seconds_cap, warm=skip)
    paced = [d for d in paced_all if d[0] >= skip]
    if paced:
        lat = [(d[2] - d[1]) * 1e3 for d in paced]
        out["latency_ms_median"] = float(np.median(lat))
        out["latency_ms_p90"] = float(np.percentile(lat, 90))
        out["latency_frames"] = len(paced)
    return out


def stages(world: Any, frames: list, *, voxel_m: float, skip: int, workers: int = 1) -> dict[str, float]:
    """Median ms per stage, lock-step through the plain :class:`Pipeline` (``workers=1``: cameras in turn)."""
    from bodypad.capture.backend import FrameSet
    from bodypad.models.config import PadConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.pipeline.interpret import make_interpreter
    from bodypad.pipeline.run import Pipeline
    from bodypad.plugins import make_plugin_manager

    lo, hi = world.play_volume
    cfg = PadConfig.model_validate({"carve": {"voxel_m": voxel_m}})
    reg = make_plugin_manager()
    pipe = Pipeline(world.rig, cfg, reg, grid=VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=voxel_m),
                    interpreter=make_interpreter(config=cfg, registry=reg), workers=workers, processes=0)
    times: list[dict[str, float]] = []
    for i, imgs in enumerate(frames):
        res = pipe.process(FrameSet(index=i, t=i / world.fps, images=tuple(imgs)))
        if i >= skip:
            times.append(res.timings_ms)
    pipe.close()
    return {k: float(np.median([t[k] for t in times])) for k in times[0]}


def _moving(mask_sets) -> list:
    """Mask sets with any set identical to the one before left out (a repeat flatters the incremental path)."""
    out: list = []
    for ms in mask_sets:
        if out and all(a is not None and b is not None and np.array_equal(a, b) for a, b in zip(ms, out[-1])):
            continue
        out.append(ms)
    return out


def run_bench(*, frames: int = 200, quick: bool = False, growth_sets: int | None = None) -> dict[str, Any]:
    """Run every measurement that the existing stages allow; see the module docstring for keys.

    ``growth_sets``: frame sets of the memory-growth run at 20 mm (default
    ``$BODYPAD_BENCH_GROWTH_SETS`` or 1500; 15,000 is ten minutes of a 25 fps
    camera, run once for docs/performance.md).
    """
    from bodypad.synthetic import World, render_rate

    out: dict[str, Any] = {"machine": machine()}
    n = min(frames, 40) if quick else frames
    out["render_fps"] = float(render_rate(5 if quick else 50))
    out["render_fps_cpu"] = float(render_rate(5 if quick else 50, cpu=True))
    out["memory"] = {"rss_mb_start": rss_mb()}

    world, imgs, skip = render_frames(n)
    out["frames"] = len(imgs) - skip
    out["stages_ms_20mm"] = stages(world, imgs, voxel_m=0.02, skip=skip)

    from bodypad.harness.carve_metrics import bench_carve, bench_lut_memory

    masks = _moving(world.truth(i).player_masks for i in range(skip, len(imgs)))
    out["carve_20mm"] = bench_carve(0.02, masks, world.cameras, bounds=world.play_volume,
                                    naive_frames=1 if quick else 10)
    out["carve_20mm"]["frames"] = len(masks)
    if not quick:
        out["carve_10mm"] = bench_carve(0.01, masks, world.cameras, bounds=world.play_volume, naive_frames=0)
        out["lut_memory_10mm"] = {
            str(c): bench_lut_memory(World("man", cameras=c, seconds=1.0).cameras, voxel_m=0.01,
                                     bounds=world.play_volume, build=(c == 4))
            for c in (4, 8)
        }
    del masks

    gc.collect()
    out["e2e_20mm"] = e2e(world, imgs, voxel_m=0.02, skip=skip, latency_frames=20 if quick else 100)
    out["memory"]["rss_mb_20mm"] = rss_mb()
    if not quick:
        out["e2e_10mm"] = e2e(world, imgs, voxel_m=0.01, skip=skip)
        out["memory"]["rss_mb_10mm"] = rss_mb()
        cams: dict[str, float] = {}
        for c in (2, 4, 8):
            w, im, sk = (world, imgs, skip) if c == 4 else render_frames(min(n, 100), cameras=c)
            cams[str(c)] = e2e(w, im, voxel_m=0.02, skip=sk, latency_frames=0)["fps"]
            del im
            gc.collect()
        out["cameras_fps_20mm"] = cams
    out["memory"].update(_pad_memory(imgs, skip, quick=quick, growth_sets=growth_sets))
    return out


def _pad_memory(imgs: list, skip: int, *, quick: bool, growth_sets: int | None) -> dict[str, Any]:
    """``memory.pad_mb_*`` and ``growth_mb_20mm`` from subprocesses fed by an on-disk frame cache."""
    if growth_sets is None:
        growth_sets = int(os.environ.get("BODYPAD_BENCH_GROWTH_SETS", "1500"))
    n = len(imgs)
    warm = n // 2 if quick else min(max(skip + 100, 300), n)
    sets = n + 10 if quick else max(growth_sets, warm + 100)
    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="bodypad-bench-") as tmp:
        cache = write_frame_cache(imgs, Path(tmp) / "frames.npy")
        r20 = pad_memory(cache, voxel_m=0.02, sets=sets, warm_sets=warm)
        out.update({"pad_mb_20mm": r20["pad_mb"], "growth_mb_20mm": r20["growth_mb"], "growth_sets": r20["sets"],
                    "growth_fps": r20["fps"], "baseline_anon_mb": r20["baseline_anon_mb"],
                    "growth_trace_anon_mb": r20["trace_anon_mb"]})
        if not quick:
            r10 = pad_memory(cache, voxel_m=0.01, sets=warm + 100, warm_sets=warm)
            out.update({"pad_mb_10mm": r10["pad_mb"], "growth_mb_10mm": r10["growth_mb"],
                        "growth_sets_10mm": r10["sets"]})
    return out


def format_table(result: dict[str, Any]) -> str:
    lines = ["bodypad bench"]

    def walk(prefix: str, d: Any) -> None:
        if isinstance(d, dict):
            for k, v in d.items():
                walk(f"{prefix}.{k}" if prefix else k, v)
        else:
            v = f"{d:.3f}" if isinstance(d, float) else str(d)
            lines.append(f"  {prefix:<40} {v}")

    walk("", result)
    return "\n".join(lines)
