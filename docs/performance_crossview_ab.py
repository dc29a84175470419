"""The pad through bodypad.open with the cross-view shadow check on and off, alternated in one run (docs/performance.md).

The bench's 100 locomotion frame sets at 20 mm; per variant lock-step fps, live latency (25 fps source) and CPU
ms per set (workers counted), medians of 3. Usage: ``python docs/performance_crossview_ab.py``.
"""
import time, json, sys
import numpy as np
import bodypad
from bodypad.harness import bench
from bodypad.capture.memory import MemoryBackend

world, frames, skip = bench.render_frames(100)
def through(live, variant, sub):
    clock = bench._FrameClock()
    lo, hi = world.play_volume
    cfg = {"carve": {"voxel_m": 0.02, "bounds": [list(map(float, lo)), list(map(float, hi))]},
           "segment": {"shadow": {"cross_view": variant == "on"}}}
    backend = (bench._WarmThenLive(world.rig, sub, fps=world.fps, warm=skip, clock=clock) if live
               else MemoryBackend(world.rig, sub, fps=world.fps))
    c0 = time.process_time() + bench._children_cpu_s()
    with bodypad.open(backend, config=cfg, plugins=[clock]) as pad:
        while not pad.ended:
            pad.poll(); time.sleep(0.002)
    cpu = time.process_time() + bench._children_cpu_s() - c0
    return list(clock.done), cpu
res = {"on": [], "off": []}
for r in range(3):
    for v in ("on", "off") if r % 2 == 0 else ("off", "on"):
        done, cpu = through(False, v, frames)
        d = [x for x in done if x[0] >= skip]
        fps = (len(d) - 1) / (d[-1][2] - d[0][2])
        paced, _ = through(True, v, frames)
        lat = np.median([(x[2] - x[1]) * 1e3 for x in paced if x[0] >= skip])
        res[v].append((fps, lat, cpu / len(done) * 1e3))
        print(r, v, round(fps, 1), round(lat, 1), round(cpu / len(done) * 1e3, 1), flush=True)
for v in res:
    a = np.array(res[v]); print(v, "median fps %.1f latency %.1f ms cpu/set %.1f ms" % tuple(np.median(a, axis=0)))
