"""Record → replay through the full pipeline: the replay's tracks match the live run's (within 1 mm).

The "live run" is a :class:`LiveBackend` over four capture threads that serve
the synthetic world's rendered frames at camera pace; its synchronised sets
go through the pipeline, and are recorded. The session is then replayed by
the recorded-input backend and tracked again.
"""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.capture.live import LiveBackend
from bodypad.capture.record import SessionWriter, session_sources
from bodypad.models.config import PadConfig
from bodypad.models.config.capture import CaptureConfig

from .test_live import read_n

recorded = pytest.importorskip("bodypad_recorded", reason="the recorded-input backend is not installed")
synthetic = pytest.importorskip("bodypad.synthetic", reason="the synthetic world is not available")
run = pytest.importorskip("bodypad.pipeline.run", reason="the pipeline is not available")


class WorldCamera:
    """A capture 'device' playing one camera of pre-rendered frames every ``period`` seconds, with small jitter.

    Frame ``i`` is due at ``t0 + i * period`` (plus up to a millisecond of jitter) on the camera's own clock,
    as a real camera's crystal paces it: lateness of one read (a loaded machine) does not carry over into
    the next frames. Sleeping ``period`` after each read instead lets the four cameras random-walk apart
    until sets come out incomplete (the CI failure of 23 Dec: two- and three-camera sets after ~60 frames).
    """

    def __init__(self, frames, *, period=0.01, seed=0):
        self.frames, self.period, self.i = frames, period, 0
        self.rng = np.random.default_rng(seed)
        self.granted = {"width": frames[0].shape[1], "height": frames[0].shape[0]}
        self.t0 = None

    def read(self):
        import time

        if self.t0 is None:
            self.t0 = time.monotonic()
        due = self.t0 + (self.i + 1) * self.period + self.rng.uniform(-0.001, 0.001)
        time.sleep(max(0.0, due - time.monotonic()))
        if self.i >= len(self.frames):
            return None
        self.i += 1
        return self.frames[self.i - 1]

    def close(self):
        pass


def tracks(rig, sets):
    from bodypad.plugins import make_plugin_manager

    cfg = PadConfig()
    cfg.carve.voxel_m = 0.03  # coarser voxels: the comparison is live vs replay, not accuracy; tables build faster
    pipe = run.Pipeline(rig, cfg, make_plugin_manager())
    out = []
    for fs in sets:
        fit = pipe.process(fs).fit
        out.append(np.asarray(fit.joints, float) if fit is not None and fit.tracked else None)
    return out


@pytest.mark.slow
def test_replayed_session_tracks_within_1mm_of_the_live_run(tmp_path):
    world = synthetic.World(cameras=4, size=(320, 240), seconds=3.0, seed=1)
    per_cam = list(zip(*[world.frame(i) for i in range(world.n_frames)]))
    cfg = CaptureConfig(sync_tolerance_s=0.012, min_cameras=2, read_timeout_s=1.0, reconnect_s=5.0)
    cams = [WorldCamera(list(f), period=0.03, seed=c) for c, f in enumerate(per_cam)]  # a 33 fps camera
    with LiveBackend(world.rig, [lambda c=c: c for c in cams], config=cfg) as backend:
        live = read_n(backend, world.n_frames - 5)
    with SessionWriter(tmp_path / "s", world.rig, fps=world.fps, sync_tolerance_s=cfg.sync_tolerance_s) as w:
        for fs in live:
            w.write(fs)
    live = live[:w.info.sets]
    src = session_sources(tmp_path / "s")
    with recorded.open_recording(src["rig"], src["videos"], sync_tolerance_s=src["sync_tolerance_s"]) as rec:
        replay = list(rec)
        rig = rec.rig
    assert [fs.present for fs in replay] == [fs.present for fs in live]
    a, b = tracks(world.rig, live), tracks(rig, replay)
    assert [x is None for x in a] == [x is None for x in b]
    both = [(x, y) for x, y in zip(a, b) if x is not None]
    assert both, "the pipeline tracked nothing; the comparison would be empty"
    worst = max(float(np.max(np.linalg.norm(x - y, axis=1))) for x, y in both)
    print(f"live vs replay: {len(both)} tracked sets of {len(live)}, worst joint difference {worst * 1000:.4f} mm")
    assert worst <= 0.001, f"replayed tracks differ from the live run by up to {worst * 1000:.3f} mm"
