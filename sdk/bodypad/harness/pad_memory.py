"""The pad's own resident memory and its growth over a long run, measured in a process of its own.

``bodypad bench`` holds its pre-rendered frames in memory (about 1 GB), so
its own RSS says little about the pad. This runner is started by bench as a
subprocess (``python -m bodypad.harness.pad_memory``) and is fed from an
on-disk frame cache (a ``.npy`` file of shape (sets, cameras, H, W, 3)
uint8) opened as a read-only memory map: the frames' pages are file-backed
(``RssFile``, shared with the page cache, dropped by the kernel at will),
so the process's **anonymous** resident memory (``RssAnon``: heap, numpy
arrays, tables, thread stacks) is what the pad itself holds.

Reported (MB, from ``/proc/self/status``):

- ``baseline_anon_mb``: after imports (Python, numpy, OpenCV, bodypad),
  before the pad is opened;
- ``pad_mb``: the pad's own memory, ``RssAnon`` after warm-up (the first
  ``warm_sets`` frame sets: tables built, background models and tracker
  running) minus the baseline;
- ``growth_mb``: ``RssAnon`` at the end minus after warm-up, over ``sets``
  frame sets played lock-step (every set processed; the sequence loops, so
  the player leaves and comes back), at full speed: 15,000 sets are ten
  minutes of a 25 fps camera;
- ``rss_mb_end`` (VmRSS, includes touched frame pages and shared libraries)
  and ``file_mb_end`` (RssFile), for reference.

The pad's segmentation worker processes (``segment.processes``) are counted
with it (``pad_status_mb``: this process and its children), their own
interpreters included; ``children`` says how many processes were counted (the
workers and, with shared memory, Python's resource tracker).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any

__all__ = ["proc_status_mb", "pad_status_mb", "segment_worker_pids", "measure", "main"]


def proc_status_mb() -> dict[str, float]:
    """``VmRSS``, ``RssAnon``, ``RssFile``, ``VmHWM`` of this process, MB (Linux; {} elsewhere)."""
    out: dict[str, float] = {}
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                key = line.split(":", 1)[0]
                if key in ("VmRSS", "RssAnon", "RssFile", "VmHWM"):
                    out[key] = int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return out


def _child_pids() -> list[int]:
    pids: list[int] = []
    try:
        import os

        for task in os.listdir("/proc/self/task"):
            with open(f"/proc/self/task/{task}/children", encoding="ascii") as f:
                pids += [int(x) for x in f.read().split()]
    except OSError:
        pass
    return pids


def segment_worker_pids() -> list[int]:
    """This process's live segmentation worker processes (``python -m bodypad.pipeline.segment_proc``)."""
    out = []
    for pid in _child_pids():
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ")
            with open(f"/proc/{pid}/stat", encoding="ascii") as f:
                zombie = f.read().rsplit(")", 1)[1].split()[0] == "Z"
        except OSError:
            continue
        if b"bodypad.pipeline.segment_proc" in cmd and not zombie:
            out.append(pid)
    return out


def pad_status_mb() -> dict[str, float]:
    """:func:`proc_status_mb` of this process plus its children (the pad's segmentation worker
    processes, ``bodypad.pipeline.segment_proc``): their memory is the pad's too. ``children``: how many."""
    out = proc_status_mb()
    n = 0
    for pid in _child_pids():
        try:
            with open(f"/proc/{pid}/status", encoding="ascii") as f:
                for line in f:
                    key = line.split(":", 1)[0]
                    if key in ("VmRSS", "RssAnon", "RssFile"):
                        out[key] = out.get(key, 0.0) + int(line.split()[1]) / 1024.0
            n += 1
        except OSError:
            continue
    out["children"] = float(n)
    return out


def measure(frames_path: str, *, voxel_m: float, sets: int, warm_sets: int, samples: int = 20) -> dict[str, Any]:
    """Open a pad on the memory-mapped frame cache, run ``sets`` frame sets lock-step, report memory."""
    import numpy as np

    import bodypad
    from bodypad.capture.memory import MemoryBackend
    from bodypad.hookspecs import hookimpl
    from bodypad.synthetic import World

    arr = np.load(frames_path, mmap_mode="r")
    n, cams = int(arr.shape[0]), int(arr.shape[1])
    size = (int(arr.shape[3]), int(arr.shape[2]))
    frames = [[arr[i, c] for c in range(cams)] for i in range(n)]  # views into the map, no copies
    world = World("man", motion="locomotion", cameras=cams, size=size, seconds=1.0)
    lo, hi = world.play_volume
    cfg = {"carve": {"voxel_m": voxel_m, "bounds": [list(map(float, lo)), list(map(float, hi))]}}
    every = max(1, sets // max(1, samples))
    trace: list[tuple[int, float]] = []
    warm: dict[str, float] = {}

    class Sampler:
        @hookimpl
        def bodypad_on_frame(self, result: Any) -> None:
            i = result.index
            if i == warm_sets - 1:
                warm.update(pad_status_mb())
            if i >= warm_sets and (i - warm_sets) % every == 0:
                trace.append((i, pad_status_mb().get("RssAnon", 0.0)))

    import gc

    gc.collect()
    base = proc_status_mb()
    backend = MemoryBackend(world.rig, frames, fps=world.fps, live=False, loops=math.ceil(sets / n))
    t0 = time.perf_counter()
    done = 0
    with bodypad.open(backend, config=cfg, plugins=[Sampler()]) as pad:
        while not pad.ended and pad.state.frames_processed < sets:
            pad.poll()
            time.sleep(0.01)
        done = pad.state.frames_processed
        gc.collect()
        end = pad_status_mb()  # before the pad closes: its worker processes are still there
    wall = time.perf_counter() - t0
    warm_anon = warm.get("RssAnon", float("nan"))
    return {
        "voxel_m": voxel_m, "sets": done, "warm_sets": warm_sets, "cameras": cams, "size": list(size),
        "seconds": wall, "fps": done / wall if wall > 0 else 0.0,
        "baseline_anon_mb": base.get("RssAnon", 0.0),
        "pad_mb": warm_anon - base.get("RssAnon", 0.0),
        "anon_mb_warm": warm_anon,
        "anon_mb_end": end.get("RssAnon", 0.0),
        "growth_mb": end.get("RssAnon", 0.0) - warm_anon,
        "rss_mb_end": end.get("VmRSS", 0.0),
        "file_mb_end": end.get("RssFile", 0.0),
        "hwm_mb": end.get("VmHWM", 0.0),
        "children": int(warm.get("children", 0)),
        "trace_anon_mb": [[i, round(a, 2)] for i, a in trace],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bodypad.harness.pad_memory", description=__doc__.split("\n")[0])
    p.add_argument("--frames", required=True, help="frame cache .npy (sets, cameras, H, W, 3) uint8")
    p.add_argument("--voxel", type=float, default=0.02, help="voxel edge, metres")
    p.add_argument("--sets", type=int, default=1000, help="frame sets to run (15000 = 10 min at 25 fps)")
    p.add_argument("--warm", type=int, default=300, help="frame sets before the warm-up reading")
    args = p.parse_args(argv)
    warm = min(args.warm, max(1, args.sets // 2))
    print(json.dumps(measure(args.frames, voxel_m=args.voxel, sets=args.sets, warm_sets=warm)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
