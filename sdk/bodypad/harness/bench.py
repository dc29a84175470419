"""``bodypad bench``: speed measured side by side in one run, medians (never timed assertions in tests)."""

from __future__ import annotations

import os
import platform
import time
from typing import Any, Callable

import cv2
import numpy as np

__all__ = ["run_bench", "format_table", "median_ms"]


def median_ms(fn: Callable[[int], Any], n: int, warmup: int = 3) -> float:
    """Median wall time of ``fn(i)`` over ``n`` calls after ``warmup``, milliseconds."""
    for i in range(warmup):
        fn(i)
    ts = []
    for i in range(n):
        t0 = time.perf_counter()
        fn(warmup + i)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts) * 1000.0)


def machine() -> dict[str, Any]:
    return {
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "opencv": cv2.__version__,
        "platform": platform.platform(),
    }


def run_bench(*, frames: int = 200, quick: bool = False) -> dict[str, Any]:
    out: dict[str, Any] = {"machine": machine()}
    return out


def format_table(result: dict[str, Any]) -> str:
    lines = ["bodypad bench"]

    def walk(prefix: str, d: Any) -> None:
        if isinstance(d, dict):
            for k, v in d.items():
                walk(f"{prefix}.{k}" if prefix else k, v)
        else:
            v = f"{d:.3f}" if isinstance(d, float) else str(d)
            lines.append(f"  {prefix:<40} {v}")

    walk("", result)
    return "\n".join(lines)
