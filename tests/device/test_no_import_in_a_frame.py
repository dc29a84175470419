"""No frame pays for an import: every module the pipeline needs is imported when it is built.

A module imported lazily inside a frame is a stall on the processing thread the first time its path runs —
``scipy.ndimage`` (the player selector's floor components) took ~0.5 s, on the first frame with voxels: just
as the player walks in. Checked in a fresh interpreter (this test process has imported everything already).
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

PROBE = textwrap.dedent("""
    import json, sys
    from bodypad.capture.memory import MemoryBackend
    from bodypad.models.config import PadConfig
    from bodypad.pipeline.run import Pipeline
    from bodypad.plugins import make_plugin_manager
    from bodypad.synthetic import World

    world = World("man", motion="poses", cameras=4, seconds=2.5, size=(240, 180))
    lo, hi = world.play_volume
    cfg = PadConfig.model_validate({"carve": {"voxel_m": 0.03, "bounds": [list(map(float, lo)), list(map(float, hi))]}})
    pipe = Pipeline(world.rig, cfg, make_plugin_manager(), processes=0, workers=1)
    frames = [world.render(i)[0] for i in range(world.n_frames)]
    before = set(sys.modules)
    tracked = 0
    for fs in MemoryBackend(world.rig, frames, fps=world.fps):
        r = pipe.process(fs)
        tracked += bool(r.fit is not None and r.fit.tracked)
    print(json.dumps({"tracked": tracked, "new": sorted(set(sys.modules) - before)}))
""")


def test_frames_with_a_player_import_nothing():
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["tracked"] >= 10  # the player was tracked: the selector, the fitter and the grammar all ran
    assert res["new"] == [], f"imported inside frames: {res['new']}"
