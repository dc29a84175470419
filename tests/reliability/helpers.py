"""Helpers of the reliability tests (importable; fixtures are in conftest.py)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bodypad.harness.track_metrics import TRC_NAMES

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


MARKERS = list(dict.fromkeys(TRC_NAMES.values()))


def write_trc(path, frames: np.ndarray, markers: dict[str, np.ndarray]) -> None:
    """A .trc as Pose2Sim writes it: 5 header lines, then ``Frame#  Time  X Y Z …`` rows (tab-separated)."""
    names = list(markers)
    head = ["PathFileType\t4\t(X/Y/Z)\tt.trc", "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits",
            f"60\t60\t{len(frames)}\t{len(names)}\tm", "Frame#\tTime\t" + "\t\t\t".join(names),
            "\t\t" + "\t".join(f"{a}{k + 1}" for k in range(len(names)) for a in "XYZ")]
    rows = []
    for i, f in enumerate(frames):
        cells = [str(f + 1), f"{f / 60.0}"]
        for n in names:
            p = markers[n][i]
            cells += ["" if not np.isfinite(v) else repr(float(v)) for v in p]
        rows.append("\t".join(cells))
    path.write_text("\n".join(head + rows) + "\n", encoding="utf-8")
