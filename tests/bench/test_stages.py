"""Stage functions under pytest-benchmark, so that regressions show up (``pytest tests/bench``).

Timings are reported, never asserted (the machine is shared); each test
checks that what it timed did the real work and, for a faster path, that it
equals the plain one. Compare runs with ``--benchmark-autosave`` and
``--benchmark-compare``.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from bodypad.capture.backend import FrameSet
from bodypad.models.config import PadConfig
from bodypad.models.grid import VoxelGridSpec

ROUNDS = dict(rounds=8, iterations=1, warmup_rounds=1)


def _grid(world, voxel_m):
    lo, hi = world.play_volume
    return VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=voxel_m)


def _trained_segmenter(seq):
    from bodypad.pipeline.segment import Segmenter
    from bodypad.plugins import make_plugin_manager

    seg = Segmenter(seq.world.rig, PadConfig().segment, make_plugin_manager())
    for f in seq.frames[: seq.skip]:
        seg.apply(list(f))
    return seg


def _cycle(items):
    """Each round takes the next moving frame set (timing a repeated frame would flatter the stages)."""
    return itertools.cycle(items)


@pytest.mark.parametrize("workers,processes", [(1, 0), (2, 0), (2, 2)], ids=["1-thread", "2-threads", "2-processes"])
def test_segment_4_views(benchmark, moving_sequence, workers, processes):
    from bodypad.pipeline.run import Pipeline
    from bodypad.plugins import make_plugin_manager

    seq = moving_sequence
    pipe = Pipeline(seq.world.rig, PadConfig(), make_plugin_manager(), grid=_grid(seq.world, 0.02), workers=workers,
                    processes=processes)
    assert getattr(pipe.segmenter, "processes", 0) == processes
    for f in seq.frames[: seq.skip]:
        pipe.segment_images(f)
    moving = iter(range(seq.skip, seq.held))
    got = {}

    def one():
        i = next(moving)
        got[i] = pipe.segment_images(seq.frames[i])

    benchmark.pedantic(one, **ROUNDS)
    pipe.close()
    for i, masks in got.items():  # the same silhouettes as the plain pipeline's segmenter, whatever the threading
        assert all(np.array_equal(a, b) for a, b in zip(masks, seq.segmented[i], strict=True))
    assert any(m.any() for ms in got.values() for m in ms)


@pytest.mark.parametrize("voxel_m", [0.02])  # 10 mm: in ``bodypad bench`` (its tables take seconds to build)
def test_carve_full(benchmark, moving_sequence, voxel_m):
    from bodypad.pipeline.carve import Carver, brute_force_hull

    seq = moving_sequence
    w = seq.world
    masks = [w.truth(i).player_masks for i in range(seq.skip, seq.held)]
    carver = Carver(w.cameras, _grid(w, voxel_m))
    carver.carve(masks[0])
    frames = _cycle(masks[1:])
    carved = []  # the masks of each round: how many rounds run depends on the mode (one, under xdist)

    def one():
        carved.append(next(frames))
        return carver.carve(carved[-1])

    hull = benchmark.pedantic(one, **ROUNDS)
    assert carver.stats.last_path == "full" and len(hull) > 1000
    if voxel_m == 0.02:
        ijk, _ = brute_force_hull(w.cameras, _grid(w, voxel_m), carved[-1])  # the reference rule, no tables
        assert {tuple(v) for v in hull.indices} == {tuple(v) for v in ijk}


def test_fit(benchmark, moving_sequence):
    from bodypad.pipeline.fit import Tracker

    seq = moving_sequence
    from bodypad.camera import CameraGroup

    # the cameras as the pipeline gives them (the torso's left-right direction uses them)
    tracker = Tracker(PadConfig().fit, _grid(seq.world, 0.02), cameras=CameraGroup.from_rig(seq.world.rig))
    for r in seq.results[: seq.skip]:
        tracker.update(r.hull, r.t)
    moving = iter(seq.results[seq.skip:seq.held])
    fits = []

    def one():
        r = next(moving)
        fits.append((r, tracker.update(r.hull, r.t)))

    benchmark.pedantic(one, **ROUNDS)
    for r, fit in fits:  # deterministic: the same skeleton as in the plain pipeline's run
        assert fit.state == r.fit.state
        assert np.array_equal(fit.joints, r.fit.joints, equal_nan=True)
    assert any(fit.tracked for _, fit in fits)


def test_interpret(benchmark, moving_sequence):
    from bodypad.pipeline.interpret import make_interpreter

    seq = moving_sequence
    interp = make_interpreter(config=PadConfig())
    results = _cycle(seq.results)
    out = benchmark.pedantic(lambda: (r := next(results)) and interp.update(r.fit, r.t, r.index),
                             rounds=200, iterations=1, warmup_rounds=5)
    pose, events = out
    assert isinstance(events, list)


def test_pad_per_frame_objects(benchmark, moving_sequence):
    """The device's own per-frame cost: the skeleton model the game reads in ``pad.state``."""
    from bodypad.models.skeleton import SkeletonFrame

    r = next(r for r in moving_sequence.results if r.fit.tracked)
    conf = np.clip(np.nan_to_num(np.asarray(r.fit.confidence, dtype=float)), 0, 1)
    skel = benchmark.pedantic(lambda: SkeletonFrame.from_array(r.index, r.t, r.fit.joints, conf),
                              rounds=200, iterations=1, warmup_rounds=5)
    assert np.allclose(skel.array(), r.fit.joints)


def test_whole_frame_set_through_the_pipeline(benchmark, moving_sequence):
    """All stages of one frame set, plain and sequential: what ``latency`` is the sum of."""
    seq = moving_sequence
    pipe = seq.pipeline  # warmed up on the sets before ``held``; times the next ones in order
    moving = iter(range(seq.held, len(seq.frames)))
    got = []

    def one():
        i = next(moving)
        got.append(pipe.process(FrameSet(index=i, t=i / seq.world.fps, images=tuple(seq.frames[i]))))

    benchmark.pedantic(one, **ROUNDS)
    assert [r.index for r in got] == list(range(seq.held, seq.held + len(got)))
    assert all(len(r.hull) > 1000 for r in got) and any(r.fit.tracked for r in got)
    assert set(got[0].timings_ms) >= {"segment", "carve", "fit", "interpret"}
