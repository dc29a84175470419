"""Fixtures of the reliability tests: a tiny valid recording + rig for CLI runs, and a CLI runner."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pytest

from bodypad.cli import main
from bodypad.io.rigfile import save_rig
from bodypad.synthetic.rig import make_rig

from .helpers import TINY, CliResult


@pytest.fixture
def cli(capsys):
    """Run ``bodypad.cli.main(argv)`` → CliResult (return code, stderr, stdout)."""

    def run(*argv: object) -> CliResult:
        capsys.readouterr()
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse's own errors
            rc = int(exc.code or 0)
        cap = capsys.readouterr()
        return CliResult(rc, cap.err, cap.out)

    return run


@dataclass
class Recording:
    rig: Path
    videos: list[Path]


@pytest.fixture
def recording(tmp_path) -> Recording:
    """A 2-camera rig file (64×48) and one image folder (3 frames) per camera."""
    rig = make_rig(2, TINY)
    rig_path = save_rig(rig, tmp_path / "rig.toml")
    videos = []
    for c in range(2):
        d = tmp_path / f"cam{c}"
        d.mkdir()
        for i in range(3):
            cv2.imwrite(str(d / f"{i:04d}.png"), np.full((TINY[1], TINY[0], 3), 40 * i + c, np.uint8))
        videos.append(d)
    return Recording(rig_path, videos)
