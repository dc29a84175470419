"""The pad device on a fake pipeline: verbs, events, queue bounds, dropping, plugin isolation."""

from __future__ import annotations

import threading
import time

import pytest

import bodypad
from bodypad.errors import DeviceClosedError, SourceError
from bodypad.models.config import PadConfig

from .fakes import backend, fake_pipeline
from .skeletons import BOW, Y

SCRIPT = [None] * 5 + [{}] * 10 + [Y] * 15 + [{}] * 10 + [BOW] * 15 + [None] * 5


def open_pad(script=SCRIPT, **kw):
    pipe = kw.pop("pipeline", None) or fake_pipeline(script)
    src = kw.pop("source", None) or backend(script)
    return bodypad.open(src, pipeline=pipe, **kw)


def test_a_session_gives_typed_events_in_order_then_ends():
    with open_pad() as pad:
        events = list(pad)
        assert pad.ended and pad.state.frames_processed == len(SCRIPT)
    kinds = [(e.type, getattr(e, "name", None)) for e in events]
    assert [k for k in kinds if k[0] == "command"] == [("command", "yes"), ("command", "exit")]
    order = [k[0] for k in kinds if k[0] != "pose_changed"]
    assert order == ["camera_connected", "camera_connected", "player_entered", "tracking_acquired",
                     "command", "command", "tracking_lost", "player_left"]
    yes = next(e for e in events if e.type == "command")
    assert yes.pose == bodypad.Y_POSE and yes.grammar == "default" and yes.frame == 15 + 8
    assert all(e.frame >= 0 and e.t == pytest.approx(e.frame / 25.0) for e in events)
    with pytest.raises(Exception):
        yes.name = "no"  # events are frozen


def test_poll_never_blocks_and_state_is_latest():
    gate = threading.Event()

    class Slow(fake_pipeline(SCRIPT)):
        def process(self, fs):
            gate.wait(5)
            return super().process(fs)

    with open_pad(pipeline=Slow) as pad:
        assert pad.poll() == []  # nothing processed yet, and poll returned at once
        assert pad.wait(timeout=0.05) is None
        assert pad.state.frame == -1 and pad.state.tracking == "starting"
        gate.set()
        got = []
        while not pad.ended:
            ev = pad.wait(timeout=1.0)
            if ev is not None:
                got.append(ev)
        got += pad.poll()
        assert pad.state.frame == len(SCRIPT) - 1 and pad.state.skeleton is not None
    assert sum(e.type == "command" for e in got) == 2


def test_state_has_skeleton_pose_tracking_and_cameras():
    script = [{}] * 3 + [Y] * 12
    with open_pad(script) as pad:
        list(pad)
        s = pad.state
    assert s.pose == bodypad.Y_POSE and s.tracked and s.player_present
    assert set(s.joints) == set(bodypad.JOINT_NAMES) and s.joints["head"][2] > s.joints["pelvis"][2]
    assert s.cameras == {"cam0": {"connected": True}, "cam1": {"connected": True}}


def test_closed_pad_refuses_verbs_and_close_is_idempotent():
    pad = open_pad()
    pad.close()
    pad.close()
    for verb in (pad.poll, pad.peek, lambda: pad.wait(0)):
        with pytest.raises(DeviceClosedError):
            verb()
    assert not pad.state.running and pad.closed


def test_overflow_is_counted_and_reported_never_silent():
    # Y-pose then rest alternating: a pose_changed event nearly every frame
    script = ([Y] * 2 + [{}] * 2) * 40
    with open_pad(script, config=PadConfig(event_queue_size=16)) as pad:
        while not pad.ended:  # the game does not poll while the session plays
            time.sleep(0.01)
        events = pad.poll()
        again = pad.poll()
    made = 2 + 1 + 1 + 80  # cameras, player, tracking, and a pose change every second frame (no hold: no commands)
    assert events[0].type == "events_overflow" and again == []
    assert len(events) - 1 == 16  # the newest 16 survived
    assert events[0].count == made - 16 and pad.state.events_overflowed == events[0].count


def test_live_sources_drop_stale_frames_and_say_so():
    script = [{}] * 60
    src = backend(script, live=True)
    with open_pad(script, source=src, pipeline=fake_pipeline(script, delay_s=0.01)) as pad:
        events = list(pad)
        s = pad.state
    drops = [e for e in events if e.type == "frames_dropped"]
    assert drops and all(e.reason == "stale" for e in drops)
    assert sum(e.count for e in drops) == s.frames_dropped
    assert s.frames_processed + s.frames_dropped == len(script)


def test_recorded_sources_are_lock_step_every_frame_processed():
    script = [{}] * 40
    pipe = fake_pipeline(script, delay_s=0.005)
    with open_pad(script, pipeline=pipe) as pad:
        events = list(pad)
        assert pad.state.frames_processed == 40 and pad.state.frames_dropped == 0
    assert not any(e.type == "frames_dropped" for e in events)


def test_a_camera_that_stops_delivering_is_lost_then_connected_again():
    script = [{}] * 30
    src = backend(script, missing=lambda i, c: c == 1 and 10 <= i < 20)
    with open_pad(script, source=src) as pad:
        events = [e for e in pad if e.type.startswith("camera")]
    assert [(e.type, e.camera, e.frame) for e in events] == [
        ("camera_connected", "cam0", 0), ("camera_connected", "cam1", 0),
        ("camera_lost", "cam1", 12), ("camera_connected", "cam1", 20)]


class Observer:
    def __init__(self):
        self.events, self.frames = [], 0

    @bodypad.hookimpl
    def bodypad_on_event(self, event):
        self.events.append(event)

    @bodypad.hookimpl
    def bodypad_on_frame(self, result, pad):
        self.frames += 1


class Broken:
    @bodypad.hookimpl
    def bodypad_on_event(self, event):
        if event.type == "tracking_acquired":
            raise ZeroDivisionError("bad plugin")


def test_observer_plugins_see_everything_and_a_raising_one_is_disabled_once():
    good, bad = Observer(), Broken()
    with open_pad(plugins=[good, bad]) as pad:
        events = list(pad)
    disabled = [e for e in events if e.type == "plugin_disabled"]
    assert len(disabled) == 1 and "ZeroDivisionError" in disabled[0].error
    assert disabled[0].hook == "bodypad_on_event" and disabled[0].plugin
    assert [e.type for e in events if e.type == "command"] == ["command", "command"]  # pad kept running
    assert good.frames == len(SCRIPT)
    assert [e for e in good.events] == [e for e in events if e.type != "plugin_disabled"]


def test_a_pipeline_failure_reaches_the_game_thread():
    with open_pad(pipeline=fake_pipeline(SCRIPT, fail_at=12)) as pad:
        with pytest.raises(RuntimeError, match="exploded"):
            for _ in range(1000):
                pad.wait(1.0)
        assert pad.ended


def test_bad_sources_are_clear_input_errors():
    with pytest.raises(SourceError, match="scheme"):
        bodypad.open("no-scheme-here")
    with pytest.raises(bodypad.BodypadInputError) as ei:
        bodypad.open("nosuch://x")
    assert "nosuch" in str(ei.value)
    with pytest.raises(bodypad.GrammarError):
        open_pad(grammar="no-such-grammar")
