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


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The soak runs (``@pytest.mark.soak``, hours long) only when a ``-m`` expression names them (``-m soak``).

    pyproject's ``addopts`` used to say ``-m 'not soak'``, but a ``-m`` on the command line replaces that one:
    ``pytest -m "not slow"`` ran the 100,000-frame soak and timed out. Deselecting here holds for every ``-m``."""
    if "soak" in (config.getoption("markexpr") or ""):
        return
    soak = [it for it in items if it.get_closest_marker("soak") is not None]
    if soak:
        config.hook.pytest_deselected(items=soak)
        items[:] = [it for it in items if it.get_closest_marker("soak") is None]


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
