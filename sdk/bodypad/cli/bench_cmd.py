"""``bodypad bench``: performance, measured side by side in one run (medians)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="speed and memory of every stage, side by side, as JSON")
    p.add_argument("--json", type=Path, required=True, metavar="OUT.json", help="where to write the results")
    p.add_argument("--frames", type=int, default=200, help="frame sets per measurement (default 200)")
    p.add_argument("--quick", action="store_true", help="fewer frames and configurations (for tests)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from bodypad.harness.bench import format_table, run_bench

    result = run_bench(frames=args.frames, quick=args.quick)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    print(format_table(result), file=sys.stdout)
    return 0
