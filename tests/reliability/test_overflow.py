"""Row 10: the game stops polling → the event queue stays bounded, the overflow is counted, memory is flat."""

from __future__ import annotations

import time

import bodypad
from bodypad.capture.memory import MemoryBackend
from bodypad.harness.soak import rss_mb
from bodypad.pipeline.grammars import CallbackGrammar
from .scenes import null_pipeline, tiny_frames

CAP = 16


def test_unpolled_pad_keeps_the_newest_events_and_says_how_many_were_lost():
    n = 20_000
    rig, frames = tiny_frames(n)
    every = CallbackGrammar(lambda obs, h: "tick", name="every-frame")  # one command per frame
    with bodypad.open(MemoryBackend(rig, frames), grammar=[every], config={"event_queue_size": CAP},
                      pipeline=null_pipeline()) as pad:
        rss = []
        longest = 0
        while not pad.ended:  # the game is "busy": it only looks, never takes
            longest = max(longest, len(pad.peek()))
            if pad.state.frames_processed > n // 10:
                rss.append(rss_mb())
            time.sleep(0.01)
        assert pad.state.frames_processed == n
        events = pad.poll()
        assert pad.poll() == []
    assert longest <= CAP
    assert events[0].type == "events_overflow"
    total = n + len(rig.names)  # a tick per frame + each camera's camera_connected
    assert events[0].count == total - CAP
    assert pad.state.events_overflowed == total - CAP
    kept = events[1:]
    assert len(kept) == CAP
    assert [e.frame for e in kept] == list(range(n - CAP, n))  # the newest were kept, in order
    assert max(rss) - min(rss) < 10.0  # flat: nothing accumulates while nobody polls


def test_overflow_is_reported_by_wait_too():
    n = 200
    rig, frames = tiny_frames(n)
    every = CallbackGrammar(lambda obs, h: "tick", name="every-frame")
    with bodypad.open(MemoryBackend(rig, frames), grammar=[every], config={"event_queue_size": CAP},
                      pipeline=null_pipeline()) as pad:
        while not pad.ended:
            time.sleep(0.01)
        first = pad.wait(timeout=1.0)
        assert first is not None and first.type == "events_overflow" and first.count == n + 2 - CAP
        rest = []
        while (ev := pad.wait(timeout=0.1)) is not None:
            rest.append(ev)
    assert len(rest) == CAP
