"""Fixtures of the synthetic-world tests: small worlds shared per module (backgrounds are cached per camera)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

SMALL = (320, 240)


@pytest.fixture(scope="session")
def small() -> tuple[int, int]:
    return SMALL
