"""``bodypad eval``: run the pipeline on the synthetic world and compare with its truth (CONVENTIONS §6)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("eval", help="accuracy of every stage on the synthetic world, as JSON")
    p.add_argument("--json", type=Path, required=True, metavar="OUT.json", help="where to write the results")
    p.add_argument("--subject", default=None, help="one built-in subject (default: all)")
    p.add_argument("--motion", type=Path, default=None, help="a motion file (JSON) or BVH instead of the scripted sequences")
    p.add_argument("--seconds", type=float, default=None, help="limit each sequence to this many seconds")
    p.add_argument("--voxel-mm", type=float, default=20.0, help="voxel size, mm (default 20)")
    p.add_argument("--cameras", type=int, default=4, help="number of synthetic cameras (2–8)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from bodypad.harness.eval import format_table, run_eval

    result = run_eval(subject=args.subject, motion=args.motion, seconds=args.seconds,
                      voxel_m=args.voxel_mm / 1000.0, cameras=args.cameras, progress=not args.quiet)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    print(format_table(result), file=sys.stdout)
    return 0
