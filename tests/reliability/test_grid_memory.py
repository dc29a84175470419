"""Row 3: a voxel grid that would not fit in memory is refused up front, naming the estimate and the limit."""

from __future__ import annotations

import re
import threading

import pytest

import bodypad
from bodypad.errors import ResourceLimitError
from bodypad.harness.soak import rss_mb

HUGE = {"carve": {"voxel_m": 0.01, "bounds": [[-10.0, -10.0, 0.0], [10.0, 10.0, 4.0]]}}


def test_huge_grid_is_refused_by_open_before_allocating():
    threads, rss = threading.active_count(), rss_mb()
    with pytest.raises(ResourceLimitError) as info:
        bodypad.open("synthetic://?seconds=1&width=320&height=240", config=HUGE)
    msg = str(info.value)
    assert info.value.field == "carve.max_memory_mb"
    assert re.search(r"about \d+ MB", msg) and "at most 2048 MB" in msg, msg
    assert int(re.search(r"got (\d+) MB", msg).group(1)) > 2048
    assert threading.active_count() == threads  # nothing started, the source was closed
    assert rss_mb() - rss < 200  # refused from the estimate: the tables (GBs) were never allocated


def test_the_limit_is_the_configured_one(tmp_path, cli, recording):
    cfg = tmp_path / "pad.toml"
    cfg.write_text("[carve]\nmax_memory_mb = 0.01\n", encoding="utf-8")
    with pytest.raises(ResourceLimitError, match="at most 0 MB"):
        bodypad.open("synthetic://?seconds=1&width=320&height=240", config=cfg)
    out = tmp_path / "t.jsonl"
    args = ["track", "--calibration", recording.rig, "--out", out, "--config", cfg, "--quiet"]
    for v in recording.videos:
        args += ["--video", v]
    res = cli(*args)
    assert res.rc == 2 and "Traceback" not in res.err
    assert "carve.max_memory_mb" in res.err and "MB" in res.err
    assert not out.exists()


def test_a_grid_that_fits_opens():
    with bodypad.open("synthetic://?seconds=0.2&width=160&height=120", config={"carve": {"voxel_m": 0.04}}) as pad:
        assert pad.wait(timeout=30) is not None
