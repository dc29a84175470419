"""The soak runner (bodypad.harness.soak): a short run in the default suite, the full one with ``-m soak``.

Full run (README, "Soak test"): ``python -m bodypad.harness.soak --frames 100000``.
"""

from __future__ import annotations

import pytest

from bodypad.harness.soak import RSS_LIMIT_MB, build_loop, run_soak


def test_short_soak_run_keeps_threads_memory_and_camera_events_in_order():
    loop = build_loop(script="short", empty_s=1.5, loss_s=1.0)
    report = run_soak(2 * len(loop), loop=loop)
    checks = report["checks"]
    assert report["loops"] == 2 and report["frames"] == 2 * len(loop)
    assert checks["all_frames_processed"] and checks["threads_joined"], report["threads"]
    assert report["threads"]["while_open"] > report["threads"]["before"]  # the pad really ran its threads
    from bodypad.pipeline.run import default_processes

    assert report["segment_workers"]["while_open"] == default_processes(4), report["segment_workers"]
    assert checks["workers_stopped"], report["segment_workers"]  # closing the pad stopped its worker processes
    assert checks["camera_events_as_expected"], (report["events"], report["expected"])
    assert report["expected"]["camera_lost"] == 2  # once per loop
    assert checks["no_events_overflow"]
    assert checks["no_false_commands"], report["false_commands"]
    assert report["commands_expected_per_loop"] == ["yes"]        # the short script's Y-pose
    assert checks["commands_as_expected"], report["loops_with_other_commands"]
    assert report["rss_mb"]["growth_after_warmup"] < RSS_LIMIT_MB


@pytest.mark.soak
def test_full_soak_100k_frames():
    report = run_soak(100_000)
    assert report["ok"], {k: v for k, v in report.items() if k not in ("first_events",)}
