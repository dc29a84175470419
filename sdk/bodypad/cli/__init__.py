"""The ``bodypad`` console script.

Each subcommand lives in its own module of this package with a
``register(subparsers)`` function that adds its parser and sets ``func``
(``func(args) -> int``). Exit codes (CONVENTIONS §6): 0 success; 2 bad input
(one line on stderr naming the file and what is wrong, no traceback); 1
anything else.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from bodypad.errors import BodypadInputError

__all__ = ["main", "COMMANDS"]

COMMANDS: tuple[str, ...] = (
    "demo",
    "track",
    "schemas",
    "eval_cmd",
    "bench_cmd",
    "calibrate",
    "cameras",
    "record",
)
"""Modules of this package that each register one subcommand (in help order)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own bad-input path: exit 2 as well
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="bodypad", description="Your body is the game controller.")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv for debug)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"bodypad.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=[logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)],
        format="bodypad: %(levelname)s: %(message)s",
    )
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except BodypadInputError as exc:
        print(f"bodypad {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"bodypad {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
