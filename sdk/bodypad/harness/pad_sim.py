"""The pad's threading alone, on a stand-in pipeline whose two halves sleep (the GIL released, like OpenCV).

Independent of the machine's load (nothing here uses the CPU), so it shows
what the pad's queues and threads do to throughput and latency at given
stage costs::

    python -m bodypad.harness.pad_sim                       # this pad
    python -m bodypad.harness.pad_sim --pad old_pad.py      # another version of bodypad/pad.py, e.g.
                                                            # git show fabbc97:sdk/bodypad/pad.py > old_pad.py

For each (segment ms, rest ms): lock-step throughput (a source offering
sets as fast as the pad takes them) and the median latency (arrival →
results) from a live source paced at 25 fps.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from typing import Any

import numpy as np

__all__ = ["simulate", "main"]


def _pipeline(seg_ms: float, rest_ms: float):
    from bodypad.pipeline.run import Segmented
    from bodypad.pipeline.types import FitResult, FrameResult

    class Sleeping:
        def segment(self, fs: Any) -> Segmented:
            time.sleep(seg_ms / 1e3)
            return Segmented(fs, [], seg_ms)

        def finish(self, seg: Segmented) -> FrameResult:
            time.sleep(rest_ms / 1e3)
            fs = seg.fs
            return FrameResult(index=fs.index, t=fs.t, arrival=fs.arrival, masks=[], hull=None,
                               fit=FitResult(False, np.full((15, 3), np.nan), np.zeros(15), state="empty"),
                               timings_ms={"segment": seg_ms, "rest": rest_ms})

        def process(self, fs: Any) -> FrameResult:
            return self.finish(self.segment(fs))

    return Sleeping()


def simulate(pad_module: Any, seg_ms: float, rest_ms: float, *, live: bool, sets: int = 80) -> tuple[float, float, int]:
    """``(fps, latency_ms_median, sets processed)`` of ``pad_module.Pad`` on the sleeping pipeline."""
    from bodypad.capture.memory import MemoryBackend
    from bodypad.hookspecs import hookimpl
    from bodypad.models.camera import CameraSpec, Rig
    from bodypad.models.config import PadConfig
    from bodypad.plugins import make_plugin_manager

    rig = Rig(cameras=[CameraSpec(name=f"c{i}", size=(4, 3), matrix=[[1, 0, 2], [0, 1, 1.5], [0, 0, 1]])
                       for i in range(4)])
    done: list[tuple[int, float, float]] = []

    class Clock:
        @hookimpl
        def bodypad_on_frame(self, result: Any) -> None:
            done.append((result.index, result.arrival, time.perf_counter()))

    frames = [[np.zeros((3, 4, 3), np.uint8)] * 4 for _ in range(sets)]
    backend = MemoryBackend(rig, frames, fps=25.0, live=live, pace=live)
    pad = pad_module.Pad(backend, pipeline=_pipeline(seg_ms, rest_ms), config=PadConfig(),
                         registry=make_plugin_manager([Clock()]))
    try:
        while not pad.ended:
            pad.poll()
            time.sleep(0.002)
    finally:
        pad.close()
    d = done[5:]
    fps = (len(d) - 1) / max(d[-1][2] - d[0][2], 1e-9)
    return fps, float(np.median([(x[2] - x[1]) * 1e3 for x in d])), len(done)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bodypad.harness.pad_sim", description=__doc__.split("\n")[0])
    p.add_argument("--pad", help="path of another pad.py to compare (default: bodypad.pad)")
    p.add_argument("--stages", default="65:12,30:12,8:6,8:25", help="segment_ms:rest_ms,... (default %(default)s)")
    args = p.parse_args(argv)
    if args.pad:
        spec = importlib.util.spec_from_file_location("bodypad_other_pad", args.pad)
        assert spec is not None and spec.loader is not None
        mod = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = mod  # dataclasses look their module up
        spec.loader.exec_module(mod)
    else:
        import bodypad.pad as mod
    for pair in args.stages.split(","):
        s, r = (float(x) for x in pair.split(":"))
        fps, _, _ = simulate(mod, s, r, live=False)
        _, lat, n = simulate(mod, s, r, live=True)
        print(f"segment {s:g} ms + rest {r:g} ms: lock-step {fps:5.1f} fps; live at 25 fps: latency median "
              f"{lat:5.1f} ms, {n}/80 sets processed", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
