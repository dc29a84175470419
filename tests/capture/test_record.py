"""Record a live multi-camera session, then replay it with the recorded-input backend: the same sets."""

from __future__ import annotations

import json
import threading

import numpy as np
import pytest

from bodypad.capture.backend import FrameSet
from bodypad.capture.live import LiveBackend, placeholder_rig
from bodypad.capture.record import SessionWriter, session_sources
from bodypad.errors import SourceError
from bodypad.models.config.capture import CaptureConfig

from .test_live import FakeCamera, read_n

recorded = pytest.importorskip("bodypad_recorded", reason="the recorded-input backend (plugins/bodypad_recorded) is not installed")


class StallingCamera(FakeCamera):
    """Textured frames; now and then a stall longer than the tolerance, so sets miss this camera."""

    def read(self):
        img = super().read()
        if img is None:
            return None
        if self.rng.random() < 0.15:
            threading.Event().wait(0.05)
        return (img.astype(np.int32) * 3 + self.rng.integers(0, 40, img.shape)).clip(0, 255).astype(np.uint8)


def live_sets(n_sets, size=(40, 30)):
    w, h = size
    cfg = CaptureConfig(sync_tolerance_s=0.012, min_cameras=1, incomplete="carve")
    rig = placeholder_rig(["cam_01", "cam_02", "cam_03"], size=size, device_ids=["usb:046d:082d:sn:A", None, None])

    class Sized(StallingCamera):
        def read(self):
            img = super().read()
            return None if img is None else np.resize(img, (h, w, 3))

    cams = [Sized(c, period=0.02, jitter=0.004, seed=11) for c in range(3)]
    with LiveBackend(rig, [lambda c=c: c for c in cams], config=cfg) as backend:
        sets = read_n(backend, n_sets)
    return rig, cfg, sets


@pytest.mark.parametrize("codec", ["ffv1", "png"])
def test_record_then_replay_gives_the_same_sets(tmp_path, codec):
    rig, cfg, sets = live_sets(40)
    assert any(not all(fs.present) for fs in sets), "the test needs incomplete sets"
    out = tmp_path / "session"
    with SessionWriter(out, rig, fps=50.0, codec=codec, sync_tolerance_s=cfg.sync_tolerance_s, source="test") as w:
        for fs in sets:
            w.write(fs)
    assert w.info.sets + w.info.trimmed == 40 and not (tmp_path / ".session.partial").exists()
    kept = sets[:w.info.sets]
    assert all(kept[-1].present) and not any(all(fs.present) for fs in sets[w.info.sets:])
    src = session_sources(out)
    with recorded.open_recording(src["rig"], src["videos"], sync_tolerance_s=src["sync_tolerance_s"]) as rec:
        assert rec.mode == "timestamps"
        replay = list(rec)
        assert [c.device_id for c in rec.rig.cameras] == ["usb:046d:082d:sn:A", None, None]
    assert len(replay) == len(kept)
    for live, back in zip(kept, replay):
        assert back.present == live.present
        assert back.t == live.t  # same grouping rule, times written at full precision
        for a, b in zip(live.images, back.images):
            if a is not None:
                assert np.array_equal(a, b), "lossless recording differs from the live frame"


def test_a_failed_recording_leaves_no_session(tmp_path):
    rig = placeholder_rig(["a", "b"], size=(8, 6))
    out = tmp_path / "s"
    img = np.zeros((6, 8, 3), np.uint8)
    with pytest.raises(RuntimeError):
        with SessionWriter(out, rig) as w:
            w.write(FrameSet(index=0, t=0.0, images=(img, img)))
            assert (tmp_path / ".s.partial" / "a.mkv").exists()
            raise RuntimeError("crash mid-recording")
    assert not out.exists() and not (tmp_path / ".s.partial").exists()
    # a hard crash leaves only the .partial folder, which is not a session
    w = SessionWriter(out, rig)
    w.write(FrameSet(index=0, t=0.0, images=(img, img)))
    with pytest.raises(SourceError, match="not a complete bodypad session"):
        session_sources(tmp_path / ".s.partial")
    with pytest.raises(SourceError, match="unfinished recording"):
        session_sources(out)
    w.abort()


def test_session_errors(tmp_path):
    rig = placeholder_rig(["a", "b"], size=(8, 6))
    img = np.zeros((6, 8, 3), np.uint8)
    with pytest.raises(SourceError, match="no frame was recorded"):
        with SessionWriter(tmp_path / "x", rig) as w:
            w.max_pending = 0
            w.write(FrameSet(index=0, t=0.0, images=(img, None)))
    assert not (tmp_path / "x").exists()
    (tmp_path / "y").mkdir()
    with pytest.raises(SourceError, match="already exists"):
        SessionWriter(tmp_path / "y", rig)
    with pytest.raises(SourceError, match="changed resolution"):
        with SessionWriter(tmp_path / "z", rig) as w:
            w.write(FrameSet(index=0, t=0.0, images=(img, img)))
            w.write(FrameSet(index=1, t=0.1, images=(np.zeros((8, 8, 3), np.uint8), img)))
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "session.json").write_text(json.dumps({"format": "other"}))
    with pytest.raises(SourceError, match="not a bodypad session"):
        session_sources(bad)
