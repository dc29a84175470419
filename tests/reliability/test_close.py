"""Row 11: Ctrl-C or close() during capture → every thread joined; a recording being written is closed valid.

Threads are waited for with a generous timeout (30 s) — what is tested is
that they end, not how fast.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import bodypad
from bodypad.capture.live import LiveBackend
from bodypad.capture.record import session_sources
from bodypad.pipeline.grammars import CallbackGrammar
from bodypad_recorded.recording import open_recording
from bodypad.synthetic.rig import make_rig
from .scenes import bodypad_threads, null_pipeline, wait_no_bodypad_threads

SOURCE = "synthetic://?cameras=2&width=64&height=48&seconds=60&realtime=1"


def test_close_during_a_live_stream_joins_every_thread():
    before = threading.active_count()
    pad = bodypad.open(SOURCE, pipeline=null_pipeline())
    while pad.state.frames_processed < 5:
        pad.wait(timeout=1.0)
    assert bodypad_threads()  # capture and processing are running
    pad.close()
    assert wait_no_bodypad_threads() == []
    assert threading.active_count() == before
    assert pad.state.running is False
    with pytest.raises(bodypad.DeviceClosedError):
        pad.poll()
    pad.close()  # idempotent


def test_ctrl_c_in_the_game_loop_closes_the_pad():
    tick = CallbackGrammar(lambda obs, h: "tick", name="every-frame")  # an event per frame to iterate over
    with pytest.raises(KeyboardInterrupt):
        with bodypad.open(SOURCE, grammar=[tick], pipeline=null_pipeline()) as pad:
            for ev in pad:
                if ev.type == "command" and ev.frame >= 3:
                    raise KeyboardInterrupt
    assert pad.closed
    assert wait_no_bodypad_threads() == []


class BlockingCamera:
    """A camera whose read blocks (a stalled USB device) unless frames are released."""

    def __init__(self) -> None:
        self.go = threading.Event()
        self.closed = False

    def read(self):
        self.go.wait(0.5)  # a read that takes its time, like a camera's timeout
        return np.zeros((48, 64, 3), np.uint8) if not self.closed else None

    def close(self) -> None:
        self.closed = True


def test_close_with_live_cameras_mid_read_joins_their_threads():
    rig = make_rig(2, (64, 48))
    cams = [BlockingCamera(), BlockingCamera()]
    backend = LiveBackend(rig, [lambda c=c: c for c in cams])
    pad = bodypad.open(backend, pipeline=null_pipeline())
    time.sleep(0.3)
    pad.close()
    backend.close()  # the pad does not own a backend object it was given
    assert wait_no_bodypad_threads() == []
    assert all(c.closed for c in cams)


def _record_cmd(out: Path) -> list[str]:
    code = ("import sys; from bodypad.cli import main; "
            f"sys.exit(main(['record', '--source', {SOURCE!r}, '--out', {str(out)!r}, '--codec', 'png']))")
    return [sys.executable, "-c", code]


def _wait_partial_frames(partial: Path, n: int, proc: subprocess.Popen, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        if partial.is_dir() and all(len(list(d.glob("*.png"))) >= n for d in partial.iterdir() if d.is_dir()) \
                and any(d.is_dir() for d in partial.iterdir()):
            return
        time.sleep(0.1)
    raise AssertionError("the recording did not start")


def test_ctrl_c_during_bodypad_record_finishes_a_valid_session(tmp_path):
    out = tmp_path / "session"
    proc = subprocess.Popen(_record_cmd(out), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_partial_frames(tmp_path / ".session.partial", 5, proc)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    assert "Traceback" not in stderr
    manifest = json.loads((out / "session.json").read_text())
    assert manifest["sets"] >= 5
    assert not (tmp_path / ".session.partial").exists()
    # the session replays: every set it says it holds, through the recorded backend
    src = session_sources(out)
    backend = open_recording(src["rig"], src["videos"], sync_tolerance_s=src["sync_tolerance_s"])
    with backend, bodypad.open(backend, pipeline=null_pipeline()) as pad:
        while not pad.ended:
            pad.wait(timeout=1.0)
        assert pad.state.frames_processed == manifest["sets"]


def test_killed_recording_leaves_no_complete_looking_session(tmp_path):
    """A crash (SIGKILL) mid-write leaves only the hidden .partial folder, which replay refuses by name."""
    out = tmp_path / "session"
    proc = subprocess.Popen(_record_cmd(out), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_partial_frames(tmp_path / ".session.partial", 3, proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=60)
    assert not out.exists()
    assert (tmp_path / ".session.partial").is_dir()
    assert not (tmp_path / ".session.partial" / "session.json").exists()
    for path in (out, tmp_path / ".session.partial"):
        with pytest.raises(bodypad.SourceError, match="not a complete bodypad session"):
            session_sources(path)
