"""Row 9: a plugin that raises in a hook, or a grammar that raises or is slow.

Documented behaviour: an observer or grammar that raises is disabled for that
pad and reported once (``plugin_disabled`` naming it, and a log warning); the
pad keeps running. A slow grammar slows processing only: on a live source the
capture thread keeps reading and stale sets are dropped and counted
(``frames_dropped``, reason ``stale``); its cost shows in ``bodypad bench``.
A plugin whose *setup* hook (registering backends/grammars) raises makes
``open`` fail with a :class:`bodypad.PluginError` naming it.
"""

from __future__ import annotations

import time

import pytest

import bodypad
from bodypad.capture.memory import MemoryBackend
from bodypad.errors import PluginError
from bodypad.pipeline.grammars import CallbackGrammar
from .scenes import null_pipeline, tiny_frames


def run_all(pad, timeout_s: float = 60.0) -> list:
    out, deadline = [], time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ev = pad.wait(timeout=1.0)
        if ev is None and pad.ended:
            out.extend(pad.poll())
            return out
        if ev is not None:
            out.append(ev)
    raise AssertionError("the pad did not finish")


class ExplodingObserver:
    """Raises on the 5th event it sees."""

    def __init__(self) -> None:
        self.seen = 0

    @bodypad.hookimpl
    def bodypad_on_event(self, event, pad) -> None:
        self.seen += 1
        if self.seen == 5:
            raise RuntimeError("observer bug")


class FrameCounter:
    def __init__(self) -> None:
        self.frames = 0

    @bodypad.hookimpl
    def bodypad_on_frame(self, result, pad) -> None:
        self.frames += 1


def ticking(name: str = "ticker"):
    return CallbackGrammar(lambda obs, h: "tick" if obs.frame % 10 == 0 else None, name=name)


def test_observer_that_raises_is_disabled_and_reported_once_others_keep_running():
    rig, frames = tiny_frames(100)
    bad, good = ExplodingObserver(), FrameCounter()
    with bodypad.open(MemoryBackend(rig, frames), grammar=[ticking()], plugins=[bad, good],
                      pipeline=null_pipeline()) as pad:
        events = run_all(pad)
    disabled = [e for e in events if e.type == "plugin_disabled"]
    assert len(disabled) == 1
    assert disabled[0].hook == "bodypad_on_event" and "observer bug" in disabled[0].error
    assert disabled[0].plugin  # the plugin's registered name
    assert bad.seen == 5  # never called again
    assert good.frames == 100
    assert sum(e.type == "command" for e in events) == 10  # the ticks kept coming after the failure


def test_grammar_that_raises_is_disabled_others_keep_firing(caplog):
    calls = []

    def broken(obs, h):
        calls.append(obs.frame)
        if obs.frame == 20:
            raise ZeroDivisionError("grammar bug")
        return None

    rig, frames = tiny_frames(60)
    with bodypad.open(MemoryBackend(rig, frames), grammar=[CallbackGrammar(broken, name="broken"), ticking()],
                      pipeline=null_pipeline()) as pad:
        events = run_all(pad)
    disabled = [e for e in events if e.type == "plugin_disabled"]
    assert len(disabled) == 1 and disabled[0].plugin == "broken" and "grammar bug" in disabled[0].error
    assert max(calls) == 20
    assert sum(e.type == "command" for e in events) == 6
    assert any("broken" in r.getMessage() for r in caplog.records)


class CountingBackend(MemoryBackend):
    reads = 0

    def read(self, timeout=None):
        fs = super().read(timeout)
        self.reads += fs is not None
        return fs


def test_slow_grammar_does_not_stall_a_live_capture():
    """Capture keeps reading at the camera's rate; what processing cannot keep up with is dropped and counted."""
    n = 120
    rig, frames = tiny_frames(n)
    slow = CallbackGrammar(lambda obs, h: time.sleep(0.05), name="slow")
    src = CountingBackend(rig, frames, fps=100.0, live=True, pace=True)
    with bodypad.open(src, grammar=[slow], pipeline=null_pipeline()) as pad:
        events = run_all(pad)
        processed = pad.state.frames_processed
    dropped = sum(e.count for e in events if e.type == "frames_dropped")
    assert src.reads == n  # the source was read to its end
    assert processed < n  # the grammar could not keep up ...
    # ... and every set is accounted for: processed, dropped as stale, or still queued at the end (≤ queue size)
    assert n - processed - 2 <= dropped <= n - processed
    assert {e.reason for e in events if e.type == "frames_dropped"} == {"stale"}
    assert len(slow.seen) == processed


class BrokenSetup:
    @bodypad.hookimpl
    def bodypad_register_grammars(self, register) -> None:
        raise RuntimeError("setup bug")


def test_plugin_whose_setup_hook_raises_is_named():
    rig, frames = tiny_frames(3)
    with pytest.raises(PluginError) as info:
        bodypad.open(MemoryBackend(rig, frames), plugins=[BrokenSetup()], pipeline=null_pipeline())
    assert "bodypad_register_grammars" in str(info.value) and "setup bug" in str(info.value)
    assert info.value.plugin
