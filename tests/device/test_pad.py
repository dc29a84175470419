"""The pad device on a fake pipeline: verbs, events, queue bounds, dropping, plugin isolation."""

from __future__ import annotations

import threading
import time

import numpy as np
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


# --- the real pipeline on the pad's threads: the same results as the plain sequential path ---------

class Results:
    """Observer: every FrameResult the pad produced, in the order they reached the game."""

    def __init__(self):
        self.results = []

    @bodypad.hookimpl
    def bodypad_on_frame(self, result):
        self.results.append(result)


def _same_result(a, b):
    assert a.index == b.index
    assert all((x is None and y is None) or np.array_equal(x, y) for x, y in zip(a.masks, b.masks, strict=True))
    assert np.array_equal(a.hull.indices, b.hull.indices) and np.array_equal(a.hull.views, b.hull.views)
    assert a.fit.state == b.fit.state and a.fit.tracked == b.fit.tracked
    assert np.array_equal(a.fit.joints, b.fit.joints, equal_nan=True)
    assert np.array_equal(a.fit.confidence, b.fit.confidence, equal_nan=True)
    assert a.pose == b.pose
    assert [e.model_dump() for e in a.events] == [e.model_dump() for e in b.events]


@pytest.fixture(scope="module")
def synthetic_frames():
    from bodypad.synthetic import World

    world = World("man", motion="commands", cameras=4, size=(320, 240), seed=0, seconds=7.0)
    return world, [world.frame(i) for i in range(world.n_frames)]


def _pipeline_factory(workers, processes=0):
    from bodypad.pipeline.run import Pipeline

    def make(rig, config, registry, *, interpreter=None):
        return Pipeline(rig, config, registry, interpreter=interpreter, workers=workers, processes=processes)

    return make


@pytest.mark.parametrize("processes", [0, 2], ids=["segment-threads", "segment-processes"])
def test_threaded_pad_gives_the_same_results_as_the_sequential_pipeline(synthetic_frames, processes):
    from bodypad.capture.backend import FrameSet
    from bodypad.capture.memory import MemoryBackend
    from bodypad.pipeline.interpret import Interpreter
    from bodypad.pipeline.grammars import resolve_grammars
    from bodypad.plugins import make_plugin_manager

    world, frames = synthetic_frames
    cfg = PadConfig()
    reg = make_plugin_manager()
    plain = _pipeline_factory(1)(world.rig, cfg, reg,
                                 interpreter=Interpreter(cfg.interpret, resolve_grammars(None, registry=reg, config=cfg.interpret)))
    assert plain.workers == 1 and not hasattr(plain.segmenter, "processes")  # in-process, cameras in turn
    expected = [plain.process(FrameSet(index=i, t=i / world.fps, images=tuple(f))) for i, f in enumerate(frames)]

    rec = Results()
    with bodypad.open(MemoryBackend(world.rig, frames, fps=world.fps), pipeline=_pipeline_factory(2, processes),
                      plugins=[rec]) as pad:
        # the path under test: two halves, the cameras on 2 threads or in 2 worker processes
        assert pad._split and pad.pipeline.workers == 2
        assert getattr(pad.pipeline.segmenter, "processes", 0) == processes
        # worker processes get the next set while finishing this one (a recording: nothing is live)
        assert pad._ahead == (2 if processes else 1)
        events = list(pad)
        if processes:
            workers = [w.proc for w in pad.pipeline.segmenter._started]
            assert len(workers) == processes and all(p.poll() is None for p in workers)
    if processes:
        assert all(p.poll() is not None for p in workers)  # closing the pad stopped its workers
    assert len(rec.results) == len(expected) == len(frames)
    for a, b in zip(rec.results, expected):
        _same_result(a, b)
    assert sum(r.fit.tracked for r in expected) > len(frames) // 2  # a real session, not an empty scene
    if processes:  # a live source's set never waits behind another in the workers
        with bodypad.open(MemoryBackend(world.rig, frames[:2], fps=world.fps, live=True),
                          pipeline=_pipeline_factory(2, processes)) as pad:
            assert pad._split and pad._ahead == 1
        cfg1 = PadConfig(segment_ahead=1)
        with bodypad.open(MemoryBackend(world.rig, frames[:2], fps=world.fps), config=cfg1,
                          pipeline=_pipeline_factory(2, processes)) as pad:
            assert pad._ahead == 1
    assert [e.name for e in events if e.type == "command"] == [e.name for r in expected for e in r.events
                                                                if e.type == "command"]


def test_a_live_source_on_the_threaded_pad_processes_newest_sets_in_order(synthetic_frames):
    from bodypad.capture.memory import MemoryBackend

    world, frames = synthetic_frames
    rec = Results()
    src = MemoryBackend(world.rig, frames[:60], fps=200.0, live=True, pace=True)  # faster than the pad
    with bodypad.open(src, pipeline=_pipeline_factory(2), plugins=[rec]) as pad:
        events = list(pad)
        s = pad.state
    seen = [r.index for r in rec.results]
    assert seen == sorted(set(seen)) and seen[-1] == 59  # in order, none twice, the last one processed
    assert s.frames_dropped > 0 and s.frames_processed + s.frames_dropped == 60
    assert sum(e.count for e in events if e.type == "frames_dropped") == s.frames_dropped


def test_a_segmentation_failure_on_its_thread_reaches_the_game_thread():
    base = fake_pipeline(SCRIPT)

    class Split(base):
        def segment(self, fs):
            if fs.index == 7:
                raise RuntimeError("segmentation exploded")
            return fs

        def finish(self, fs):
            return self.process(fs)

    with open_pad(pipeline=Split) as pad:
        assert pad._split
        with pytest.raises(RuntimeError, match="segmentation exploded"):
            for _ in range(1000):
                pad.wait(1.0)
        assert pad.ended
        assert pad.state.frames_processed == 7  # every set before the failing one was finished


def test_a_bad_image_ahead_is_a_clear_error_after_every_set_before_it_is_processed(synthetic_frames):
    """With two sets in the workers' hands, a bad image in the later one must not cost the good set before
    it: that set is processed and reaches the game, then the error names the image."""
    from bodypad.capture.memory import MemoryBackend

    world, frames = synthetic_frames
    sets = [list(f) for f in frames[:8]]
    sets[6][1] = sets[6][1][..., :2]  # (H, W, 2): not an image
    rec = Results()
    with bodypad.open(MemoryBackend(world.rig, sets, fps=world.fps), pipeline=_pipeline_factory(2, 2),
                      plugins=[rec]) as pad:
        assert pad._ahead == 2
        with pytest.raises(bodypad.BodypadInputError, match=r"images\[1\]"):
            for _ in range(1000):
                pad.wait(1.0)
    assert [r.index for r in rec.results] == [0, 1, 2, 3, 4, 5]
