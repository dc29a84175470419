"""Helpers of the reliability tests (importable; fixtures are in conftest.py)."""

from __future__ import annotations

from dataclasses import dataclass

TINY = (64, 48)
"""Image size (width, height) of the tiny rigs and recordings."""


@dataclass
class CliResult:
    rc: int
    err: str
    out: str


def assert_input_error(res: CliResult, *names: str) -> str:
    """Exit 2, one line on stderr naming each of ``names``, no traceback; returns that line."""
    assert res.rc == 2, (res.rc, res.err)
    assert "Traceback" not in res.err
    lines = [ln for ln in res.err.splitlines() if ln.strip() and not ln.startswith("bodypad: WARNING")]
    assert len(lines) == 1, res.err
    for n in names:
        assert n in lines[0], (n, lines[0])
    return lines[0]
