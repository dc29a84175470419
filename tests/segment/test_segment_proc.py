"""Segmentation in worker processes (bodypad.pipeline.segment_proc): the plain segmenter's masks, bit for bit,
clear errors, and workers that go away with their owner."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.errors import BodypadInputError
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment import Segmenter
from bodypad.pipeline.segment_proc import ProcessSegmenter, SegmentWorkerError, can_run_in_processes


@pytest.fixture(scope="module")
def frames():
    from bodypad.synthetic import World

    world = World("woman", motion="commands", cameras=3, size=(160, 120), seed=3, seconds=3.0)
    return world, [list(world.frame(i)) for i in range(world.n_frames)]


@pytest.fixture
def proc(frames):
    world, _ = frames
    ps = ProcessSegmenter(world.rig, SegmentConfig(), processes=2)
    yield ps
    ps.close()


def test_worker_processes_give_the_plain_segmenters_masks_bit_for_bit(frames, proc):
    world, sets = frames
    plain = Segmenter(world.rig, SegmentConfig())
    assert proc.processes == 2 and proc._split == [[0, 2], [1]]  # camera c in worker c % 2
    seen = shadowed = 0
    for i, images in enumerate(sets):
        if i == 40:  # a camera that delivers nothing for a frame, and the lifecycle calls, go through too
            images = [images[0], None, images[2]]
        if i == 50:
            proc.freeze(True), plain.freeze(True)
        if i == 60:
            proc.freeze(False), plain.freeze(False)
        a, b = proc.apply(images), plain.apply(images)
        for c, (x, y) in enumerate(zip(a, b, strict=True)):
            assert (x is None) == (y is None)
            if x is not None:
                assert x.dtype == bool and x.shape == (120, 160) and np.array_equal(x, y), f"frame {i}"
                seen += int(x.sum())
                sx, sy = proc.last_shadow(c), plain.last_shadow(c)  # the cross-view check's input too
                assert (sx is None) == (sy is None), f"frame {i}"
                if sx is not None:
                    assert sx.dtype == bool and np.array_equal(sx, sy) and not (sx & x).any(), f"frame {i}"
                    shadowed += int(sx.sum())
    assert seen > 1000  # a player was segmented, not an empty scene
    assert shadowed > 100  # and his shadow removed
    assert proc.frame == plain.frame == len(sets)
    assert [proc.path_counts(c) for c in range(3)] == [plain.path_counts(c) for c in range(3)]
    proc.relearn(), plain.relearn()
    for images in sets[:5]:
        assert all(np.array_equal(x, y) for x, y in zip(proc.apply(images), plain.apply(images)))


def test_a_paced_source_gets_the_plain_masks_while_the_teaching_is_held_back(frames, proc):
    # sets 30 ms apart (a 25-33 fps camera): the workers hold their deferred teaching back after each answer
    # (_TeachingClock) and still teach every camera before its next frame: the plain segmenter's masks
    import time

    world, sets = frames
    plain = Segmenter(world.rig, SegmentConfig())
    for i, images in enumerate(sets[:45]):
        t0 = time.perf_counter()
        a, b = proc.apply(images), plain.apply(images)
        assert all(np.array_equal(x, y) for x, y in zip(a, b)), f"frame {i}"
        time.sleep(max(0.0, 0.03 - (time.perf_counter() - t0)))


def test_the_teaching_is_held_back_only_when_the_next_frame_leaves_room():
    from bodypad.pipeline.segment_proc import _TeachingClock

    clock = _TeachingClock(hold_s=0.010, margin_s=0.002)
    assert clock.hold() == 0.0                       # nothing measured yet: teach at once
    for _ in range(20):
        clock.taught(0.0016), clock.next_frame(0.031)    # 25 fps: the next frame comes 31 ms after an answer
    assert clock.hold() == pytest.approx(0.010)
    for _ in range(40):
        clock.taught(0.0016), clock.next_frame(0.0017)   # lock-step: the next frame waits while it teaches
    assert clock.hold() == 0.0
    for _ in range(60):
        clock.taught(0.002), clock.next_frame(0.012)     # a gap just above the teaching: hold only what fits
    assert clock.hold() == pytest.approx(0.012 - 0.002 - 0.002, abs=1e-6)
    assert _TeachingClock(hold_s=0.0).hold() == 0.0


def test_sets_submitted_ahead_come_back_in_order_with_the_plain_segmenters_masks(frames, proc):
    """Two sets in the workers' hands at once (no barrier between the workers): each camera is still
    segmented in frame order by its own worker, so every set's masks and shadows are those of the plain
    segmenter, and nothing else may be asked of the workers while answers are due."""
    from bodypad.pipeline.segment_proc import SLOTS

    world, sets = frames
    plain = Segmenter(world.rig, SegmentConfig())
    expected = []
    for images in sets:
        expected.append((plain.apply(images), [plain.last_shadow(c) for c in range(3)]))
    assert SLOTS == 2
    got, i = [], 0
    while len(got) < len(sets):
        while i < len(sets) and proc.pending < SLOTS:  # keep the workers two sets ahead
            proc.submit(sets[i])
            i += 1
        if proc.pending == SLOTS:
            with pytest.raises(SegmentWorkerError, match="already in hand"):
                proc.submit(sets[0])
            with pytest.raises(SegmentWorkerError, match="not collected"):
                proc.apply(sets[0])
            with pytest.raises(SegmentWorkerError, match="not collected"):
                proc.path_counts(0)
        got.append((proc.collect(), [proc.last_shadow(c) for c in range(3)]))
    shadowed = 0
    for n, ((a, sa), (b, sb)) in enumerate(zip(got, expected, strict=True)):
        for c in range(3):
            assert np.array_equal(a[c], b[c]), f"set {n} camera {c}"
            assert (sa[c] is None) == (sb[c] is None) and (sa[c] is None or np.array_equal(sa[c], sb[c])), \
                f"set {n} camera {c}"
            shadowed += 0 if sa[c] is None else int(sa[c].sum())
    assert shadowed > 100 and sum(int(m.sum()) for m in got[-1][0]) > 100  # a real player and his shadow
    assert proc.frame == plain.frame == len(sets)
    with pytest.raises(SegmentWorkerError, match="without a submitted"):
        proc.collect()
    bad = list(sets[0])
    bad[1] = bad[1][..., :2]
    with pytest.raises(BodypadInputError, match=r"images\[1\]"):
        proc.submit(bad)
    assert proc.pending == 0  # nothing was sent for the bad set; the workers go on
    assert all(np.array_equal(x, y) for x, y in zip(proc.apply(sets[5]), plain.apply(sets[5])))


def test_bad_input_is_a_typed_error_naming_the_image_and_the_workers_go_on(frames, proc):
    world, sets = frames
    before = proc.apply(sets[0])
    with pytest.raises(BodypadInputError, match=r"images\[1\].*\(H, W, 3\) uint8"):
        proc.apply([sets[1][0], sets[1][1][..., 0], sets[1][2]])
    with pytest.raises(BodypadInputError, match="wrong number of images"):
        proc.apply(sets[1][:2])
    with pytest.raises(BodypadInputError, match="camera index"):
        proc.path_counts(7)
    plain = Segmenter(world.rig, SegmentConfig())
    plain.apply(sets[0])
    assert all(np.array_equal(x, y) for x, y in zip(proc.apply(sets[1]), plain.apply(sets[1])))  # nothing lost
    assert len(before) == 3


def test_an_error_raised_in_a_worker_comes_back_with_its_type_and_fields():
    from bodypad.errors import RigError
    from bodypad.pipeline.segment_proc import _error_payload, _raise_payload

    with pytest.raises(RigError) as e:
        _raise_payload(_error_payload(RigError("bad", file="r.json", field="cam.k", expected="3x3", got="2x2")))
    assert (e.value.file, e.value.field, e.value.expected, e.value.got) == ("r.json", "cam.k", "3x3", "2x2")
    try:
        raise KeyError("nope")
    except KeyError as exc:
        payload = _error_payload(exc)
    with pytest.raises(SegmentWorkerError, match=r"(?s)raised KeyError: 'nope'.*Traceback"):
        _raise_payload(payload)


def test_a_camera_whose_image_size_changes_is_relearnt_in_its_worker(frames):
    world, sets = frames
    ps = ProcessSegmenter(world.rig, SegmentConfig(), processes=1)
    plain = Segmenter(world.rig, SegmentConfig())
    try:
        for k, images in enumerate(sets[:30]):
            if k >= 10:  # from frame 10 on, camera 1 sends a quarter-size image (a new shared buffer)
                images = [images[0], np.ascontiguousarray(images[1][:60, :80]), images[2]]
            out, ref = ps.apply(images), plain.apply(images)
            assert [m.shape for m in out] == [m.shape for m in ref]
            assert all(np.array_equal(a, b) for a, b in zip(out, ref)), f"frame {k}"
        assert out[1].shape == (60, 80)
    finally:
        ps.close()


def test_a_dead_worker_is_a_clear_error_and_close_stops_them_for_good(frames):
    world, sets = frames
    ps = ProcessSegmenter(world.rig, SegmentConfig(), processes=2)
    ps.apply(sets[0])
    procs = [w.proc for w in ps._started]
    procs[1].kill()
    procs[1].wait()
    with pytest.raises(SegmentWorkerError, match=r"worker \(cameras \[1\]\) is gone"):
        ps.apply(sets[1])
    ps.close()
    assert all(p.poll() is not None for p in procs)
    with pytest.raises(SegmentWorkerError, match="closed"):
        ps.apply(sets[2])
    ps.close()  # idempotent


def test_workers_start_on_first_use_only(frames):
    world, _ = frames
    ps = ProcessSegmenter(world.rig, SegmentConfig(), processes=2)
    ps.freeze(True)   # remembered, sent when they start
    assert ps._started is None and ps.frozen
    ps.close()
    assert ps._started == []


def test_an_extractor_from_a_plugin_object_stays_in_process(frames):
    from bodypad.hookspecs import hookimpl
    from bodypad.models.config import PadConfig
    from bodypad.pipeline.run import Pipeline
    from bodypad.plugins import make_plugin_manager

    world, sets = frames

    class Everything:
        def __init__(self, camera, config):
            pass

        def apply(self, image, *, learning_rate):
            return np.full(image.shape[:2], 255, np.uint8)

        def background(self):
            return None

        def reset(self):
            pass

    class Plugin:
        @hookimpl
        def bodypad_register_foreground(self, register):
            register("everything", Everything)

    reg = make_plugin_manager([Plugin()])
    cfg = PadConfig.model_validate({"segment": {"method": "everything", "processes": 2}})
    assert not can_run_in_processes(cfg.segment, reg)
    assert can_run_in_processes(SegmentConfig(), make_plugin_manager())
    pipe = Pipeline(world.rig, cfg, reg)
    assert isinstance(pipe.segmenter, Segmenter)  # a worker process could not load it: in-process
    assert all(m.all() for m in pipe.segment_images(sets[0]))
    pipe.close()


def test_default_processes_follow_the_config_the_cores_and_the_environment(monkeypatch):
    from bodypad.pipeline import run

    monkeypatch.delenv("BODYPAD_SEGMENT_PROCESSES", raising=False)
    monkeypatch.setattr(run.os, "cpu_count", lambda: 2)
    assert run.default_processes(4) == 2 and run.default_processes(1) == 1
    assert run.default_processes(4, 0) == 0 and run.default_processes(4, 3) == 3
    monkeypatch.setattr(run.os, "cpu_count", lambda: 1)
    assert run.default_processes(4) == 0  # one core: a worker would only compete with the fitter
    monkeypatch.setenv("BODYPAD_SEGMENT_PROCESSES", "1")
    assert run.default_processes(4, 0) == 1


def test_workers_exit_when_their_owner_dies_without_closing(tmp_path):
    import os
    import subprocess
    import sys
    import time

    script = tmp_path / "owner.py"
    script.write_text(
        "import os, sys\n"
        "from bodypad.synthetic import World\n"
        "from bodypad.models.config.segment import SegmentConfig\n"
        "from bodypad.pipeline.segment_proc import ProcessSegmenter\n"
        "w = World('man', motion='commands', cameras=2, size=(80, 60), seconds=0.2)\n"
        "ps = ProcessSegmenter(w.rig, SegmentConfig(), processes=2)\n"
        "ps.apply(list(w.frame(0)))\n"
        "print(' '.join(str(x.proc.pid) for x in ps._started), flush=True)\n"
        "os._exit(0)\n")  # no close(), no atexit: as if the game crashed
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert out.returncode == 0, out.stderr
    pids = [int(p) for p in out.stdout.split()]
    assert len(pids) == 2

    def alive(pid):
        try:
            with open(f"/proc/{pid}/status", encoding="ascii") as f:
                return "zombie" not in f.read()
        except OSError:
            return False

    deadline = time.monotonic() + 20
    while any(alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(alive(p) for p in pids), "a segmentation worker outlived its owner"


def test_ctrl_c_is_left_to_the_owner_the_workers_go_on(frames):
    import os
    import signal
    import time

    world, sets = frames
    ps = ProcessSegmenter(world.rig, SegmentConfig(), processes=2)
    plain = Segmenter(world.rig, SegmentConfig())
    try:
        ps.apply(sets[0]), plain.apply(sets[0])
        for w in ps._started:
            os.kill(w.proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C sends to the whole process group
        time.sleep(0.3)
        assert all(w.proc.poll() is None for w in ps._started)
        assert all(np.array_equal(a, b) for a, b in zip(ps.apply(sets[1]), plain.apply(sets[1])))
    finally:
        ps.close()
