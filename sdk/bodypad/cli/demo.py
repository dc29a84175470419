"""``bodypad demo``: the bundled game "Pose Says" on the synthetic world (CONVENTIONS §6).

Runs with no camera and no display and exits by itself with a summary: a
scripted player makes a Y to start, plays the rounds (with a few mistakes
and a late reaction) and bows to quit. ``--video`` writes the rendered view,
``--serve`` shows it live in a browser, ``--source`` plays on a recording or
live cameras instead (then you are the player).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help='play the demo game "Pose Says" (synthetic player by default)',
                       description=__doc__.split("\n\n", 1)[1] if __doc__ else None)
    p.add_argument("--subject", default="man", choices=("woman", "man", "broad_man"),
                   help="the synthetic player (default man)")
    p.add_argument("--seed", type=int, default=0, help="seed of the game's rounds and the player's script (default 0)")
    p.add_argument("--rounds", type=int, default=None, help="rounds in a game (default: the game's own, 5)")
    p.add_argument("--source", default=None, metavar="URI",
                   help="play on this source instead of the synthetic world (a recording or live cameras)")
    p.add_argument("--config", type=Path, default=None, metavar="PAD.toml",
                   help="a pad configuration file (TOML/JSON) instead of the game's own")
    p.add_argument("--video", type=Path, default=None, metavar="OUT.mp4", help="write the rendered view as a video")
    p.add_argument("--serve", action="store_true", help="serve the live view in a browser while playing")
    p.add_argument("--host", default="127.0.0.1", help="interface for --serve (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=8765, help="port for --serve (default 8765; 0 = any free port)")
    p.add_argument("--linger", type=float, default=None, metavar="S",
                   help="with --serve: keep the page up S seconds after the game (default 10)")
    p.add_argument("--realtime", action=argparse.BooleanOptionalAction, default=None,
                   help="pace the synthetic world to 25 fps (default: on with --serve, else as fast as it goes)")
    p.add_argument("--json", type=Path, default=None, metavar="OUT.json", help="also write the summary as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from bodypad.errors import BodypadInputError
    from bodypad_demo.app import DemoOptions, format_summary, run_demo
    from bodypad_demo.game import Rules

    if args.rounds is not None and args.rounds < 1:
        raise BodypadInputError("a game needs at least one round", field="--rounds", expected=">= 1", got=str(args.rounds))
    if args.video is not None and args.video.suffix.lower() != ".mp4":
        raise BodypadInputError("the video is written as MP4", file=args.video, expected="a .mp4 path",
                                got=args.video.suffix or "no suffix")
    config = None
    if args.config is not None:
        from bodypad.models.config import load_config

        config = load_config(args.config)
    opts = DemoOptions(config=config, subject=args.subject, seed=args.seed, source=args.source, video=args.video,
                       serve=args.serve, host=args.host, port=args.port, realtime=args.realtime,
                       linger_s=(10.0 if args.linger is None else args.linger) if args.serve else 0.0,
                       rules=Rules(rounds=args.rounds) if args.rounds is not None else Rules())
    try:
        result = run_demo(opts, on_event=lambda line: print(line, flush=True))
    except OSError as exc:  # e.g. the port for --serve is taken
        raise BodypadInputError(f"cannot serve the live view: {exc.strerror or exc}", field="--port",
                                got=str(args.port)) from None
    print(format_summary(result))
    if args.video is not None:
        print(f"  video      : {args.video}")
    if args.json is not None:
        args.json.write_text(json.dumps(result.as_dict(), indent=2) + "\n", encoding="utf-8")
    return 0
