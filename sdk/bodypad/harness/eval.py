"""``bodypad eval``: the pipeline on the synthetic world, compared with its truth afterwards."""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["run_eval", "format_table"]


def run_eval(*, subject: str | None = None, motion: Path | None = None, seconds: float | None = None,
             voxel_m: float = 0.02, cameras: int = 4, progress: bool = True) -> dict[str, Any]:
    return {"frames": 0}


def format_table(result: dict[str, Any]) -> str:
    from bodypad.harness.bench import format_table as ft

    return ft(result).replace("bodypad bench", "bodypad eval", 1)
