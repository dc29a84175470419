"""Shared fixtures: where the real data is, and small synthetic objects."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def data_dir() -> Path | None:
    """../shared/data (beside the repo) or $BODYPAD_DATA, if present."""
    env = os.environ.get("BODYPAD_DATA")
    for cand in ([Path(env)] if env else []) + [ROOT.parent / "shared" / "data"]:
        if cand.is_dir():
            return cand
    return None


@pytest.fixture(scope="session")
def shared_data() -> Path:
    d = data_dir()
    if d is None:
        pytest.skip("real data not found: put it in ../shared/data or set $BODYPAD_DATA")
    return d


@pytest.fixture(scope="session")
def pose2sim_demo(shared_data: Path) -> Path:
    d = shared_data / "pose2sim-demo"
    if not d.is_dir():
        pytest.skip(f"{d} not found")
    return d


@pytest.fixture(scope="session")
def mocap_dir(shared_data: Path) -> Path:
    d = shared_data / "mocap"
    if not d.is_dir():
        pytest.skip(f"{d} not found")
    return d
