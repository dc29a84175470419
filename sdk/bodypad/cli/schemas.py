"""``bodypad schemas``: write (or check) the JSON Schemas of bodypad's models."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("schemas", help="write the JSON Schemas of bodypad's files and messages")
    p.add_argument("--out", type=Path, default=Path("schemas"), help="directory (default: ./schemas)")
    p.add_argument("--check", action="store_true", help="only check that the directory is current (exit 1 if not)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from bodypad.schemas import stale_schemas, write_schemas

    if args.check:
        stale = stale_schemas(args.out)
        for name in stale:
            print(f"stale: {args.out / name}", file=sys.stderr)
        return 1 if stale else 0
    for p in write_schemas(args.out):
        print(p)
    return 0
