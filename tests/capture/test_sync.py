"""Software sync with simulated per-camera jitter, drops, and misbehaving frames."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.capture.sync import DROP_REASONS, Synchronizer, TimedFrame
from bodypad.models.config.capture import CaptureConfig

IMG = np.zeros((2, 2, 3), np.uint8)


def simulate(n_cams, n_ticks, *, fps=30.0, offsets, jitter_sd, jitter_clip, drop_p, seed):
    """Frames (camera, tick, arrival t) of free-running cameras, in arrival order, and the dropped ticks."""
    rng = np.random.default_rng(seed)
    frames, dropped = [], {c: set() for c in range(n_cams)}
    for c in range(n_cams):
        for i in range(n_ticks):
            if rng.random() < drop_p:
                dropped[c].add(i)
                continue
            j = float(np.clip(rng.normal(0, jitter_sd), -jitter_clip, jitter_clip))
            frames.append(TimedFrame(camera=c, seq=i, t=1.0 + i / fps + offsets[c] + j, image=IMG))
    frames.sort(key=lambda f: f.t)
    return frames, dropped


def run(sync, frames, delay=0.001):
    out = []
    for f in frames:
        sync.push(f)
        out.extend(sync.pop_ready(f.t + delay))
    out.extend(sync.flush())
    return out


def check_conservation(sync):
    for c, st in enumerate(sync.stats):
        assert st.frames_in == st.frames_used + sum(st.drops.values()) + sync.buffered(c)


@pytest.mark.parametrize("seed", range(5))
def test_small_jitter_groups_each_tick_and_counts_every_drop(seed):
    cfg = CaptureConfig(sync_tolerance_s=0.02, incomplete="carve", min_cameras=1)
    frames, dropped = simulate(3, 300, offsets=(0.0, 0.003, 0.006), jitter_sd=0.001, jitter_clip=0.003,
                               drop_p=0.05, seed=seed)
    sync = Synchronizer(3, cfg)
    sets = run(sync, frames)
    assert all(s.spread <= cfg.sync_tolerance_s for s in sets)
    for s in sets:  # each set holds one tick of every camera present
        assert len({f.seq for f in s.frames if f is not None}) == 1
    all_gone = set.intersection(*dropped.values())  # a tick no camera delivered forms no set
    for c in range(3):
        assert sync.stats[c].missing == len(dropped[c] - all_gone) > 0
        assert sync.stats[c].frames_used == 300 - len(dropped[c])
    assert [s.index for s in sets] == list(range(len(sets)))
    check_conservation(sync)


@pytest.mark.parametrize("seed", range(5))
def test_heavy_jitter_never_mixes_frames_further_apart_than_tolerance(seed):
    cfg = CaptureConfig(sync_tolerance_s=0.015, incomplete="carve", min_cameras=2)
    frames, _ = simulate(4, 300, offsets=(0.0, 0.008, -0.006, 0.012), jitter_sd=0.01, jitter_clip=0.05,
                         drop_p=0.1, seed=seed)
    sync = Synchronizer(4, cfg)
    sets = run(sync, frames)
    assert sets, "no set formed"
    assert max(s.spread for s in sets) <= cfg.sync_tolerance_s
    assert sum(sync.stats[c].missing for c in range(4)) > 0
    assert all(sum(s.present) >= 2 for s in sets)
    check_conservation(sync)
    used = [f for s in sets for f in s.frames if f is not None]
    assert len(used) == len({(f.camera, f.seq) for f in used}), "a frame was used twice"


def test_drop_mode_drops_every_incomplete_set():
    cfg = CaptureConfig(incomplete="drop")
    frames, dropped = simulate(3, 200, offsets=(0.0, 0.002, 0.004), jitter_sd=0.001, jitter_clip=0.002,
                               drop_p=0.05, seed=7)
    sync = Synchronizer(3, cfg)
    sets = run(sync, frames)
    bad_ticks = set().union(*dropped.values()) - set.intersection(*dropped.values())
    gone = set.intersection(*dropped.values())
    assert all(all(s.present) for s in sets)
    assert len(sets) == 200 - len(bad_ticks) - len(gone)
    assert sync.sets_dropped == len(bad_ticks)
    assert sum(st.drops["incomplete"] for st in sync.stats) > 0
    check_conservation(sync)


def test_late_out_of_order_and_duplicate_frames_are_dropped_and_counted():
    cfg = CaptureConfig(sync_tolerance_s=0.02, sync_margin_s=0.0, min_cameras=1)
    sync = Synchronizer(2, cfg)
    sync.push(TimedFrame(0, 0, 1.000, IMG))
    assert sync.push(TimedFrame(0, 0, 1.001, IMG)) == "duplicate"
    sets = sync.pop_ready(1.05)  # camera 1 never came: window [1.00, 1.02] closes on timeout
    assert len(sets) == 1 and sets[0].present == (True, False)
    assert sync.push(TimedFrame(1, 0, 1.010, IMG)) == "late"  # stamped inside the closed window
    sync.push(TimedFrame(1, 1, 1.100, IMG))
    assert sync.push(TimedFrame(1, 2, 1.090, IMG)) == "out_of_order"
    assert sync.push(TimedFrame(1, 0, 1.200, IMG)) == "out_of_order"  # sequence went backwards
    sync.push(TimedFrame(0, 1, 1.105, IMG))
    sets = sync.pop_ready(1.106)
    assert len(sets) == 1 and [f.seq for f in sets[0].frames] == [1, 1]
    d0, d1 = sync.stats[0].drops, sync.stats[1].drops
    assert d0["duplicate"] == 1 and d1["late"] == 1 and d1["out_of_order"] == 2
    check_conservation(sync)
    assert set(d0) == set(DROP_REASONS)


def test_a_window_waits_for_a_slow_camera_until_tolerance_and_margin():
    cfg = CaptureConfig(sync_tolerance_s=0.02, sync_margin_s=0.01)
    sync = Synchronizer(2, cfg)
    sync.push(TimedFrame(0, 0, 1.0, IMG))
    assert sync.pop_ready(1.025) == []  # still within tolerance + margin
    sync.push(TimedFrame(1, 0, 1.018, IMG))
    (s,) = sync.pop_ready(1.026)
    assert s.present == (True, True) and s.spread == pytest.approx(0.018)


def test_buffer_overflow_drops_oldest():
    cfg = CaptureConfig(buffer_frames=3, min_cameras=2)
    sync = Synchronizer(2, cfg)
    for i in range(5):  # camera 1 silent, nobody pops
        sync.push(TimedFrame(0, i, 1.0 + i * 0.001, IMG))
    assert sync.stats[0].drops["overflow"] == 2 and sync.buffered(0) == 3
    check_conservation(sync)
    assert [f.seq for s in sync.flush() for f in s.frames if f is not None] == []  # min_cameras=2: all dropped
    assert sync.stats[0].drops["incomplete"] == 3


def test_stats_report_fps_and_skew():
    cfg = CaptureConfig(min_cameras=1)
    frames, _ = simulate(2, 120, fps=30.0, offsets=(0.0, 0.005), jitter_sd=0.0, jitter_clip=0.0, drop_p=0.0, seed=0)
    sync = Synchronizer(2, cfg)
    run(sync, frames)
    d0, d1 = sync.camera_stats(0), sync.camera_stats(1)
    assert d0["fps"] == pytest.approx(30.0, rel=1e-3)
    assert d0["skew_s"] == pytest.approx(-0.0025, abs=2e-4) and d1["skew_s"] == pytest.approx(0.0025, abs=2e-4)
    assert d0["drops"] == 0 and d0["missing"] == 0
