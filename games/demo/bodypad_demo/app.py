"""Run a session of "Pose Says" on a pad: the loop behind ``bodypad demo``.

The loop is an ordinary game loop over bodypad's public API: open a pad
with the game's grammar, each turn take the pad's events (``poll``) and
feed them to the game, advance the game's clock to the pad's time, and —
if someone is watching — draw the latest frame with the game's HUD into a
video and/or the live browser view. It never blocks on the pad.

By default the source is the synthetic world with the scripted player of
:mod:`bodypad_demo.player`; with ``source=`` it is any source URI (a
recording, live cameras) and a person plays.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import bodypad
from bodypad.capture import Backend

from bodypad_demo import grammar as grammar_plugin
from bodypad_demo.game import GameEvent, PoseSays, Rules
from bodypad_demo.player import Plan, plan_session, to_phases
from bodypad_demo.tap import ImageTap, ResultTap

__all__ = ["DemoOptions", "DemoResult", "run_demo", "format_summary", "overlay_for", "PAD_CONFIG"]

log = logging.getLogger(__name__)

PAD_CONFIG: dict[str, Any] = {"segment": {"adapt_rate": 0.0}}
"""The pad configuration the game asks for (a :class:`bodypad.PadConfig` as a dict).

"Pose Says" learns the empty scene at the start and then freezes the
background model (``segment.adapt_rate = 0``; sudden lighting changes are
still relearnt, ``relight_*``). It is no longer needed for correctness —
the default adaptation keeps a pose held for 31 s segmented
(tests/segment/test_accuracy.py), and the scripted session plays the same
game either way (score 574, 4/5 rounds, the same 9 commands) — but the
slow background teaching costs CPU that a game in a fixed room does not
need: on 2 cores the default session took 45.6 s frozen and 56.8 s adapting.
"""


@dataclass
class DemoOptions:
    """What ``bodypad demo`` was asked for.

    ``source`` None = the synthetic world with the scripted player (``subject``,
    ``seed``, ``cameras``); ``video`` a path to write the rendered view to;
    ``serve`` to serve the live view on ``host``:``port``; ``realtime`` paces
    a finite source to its frame rate (default: when serving);
    ``linger_s`` keeps the live view up that long after the game ends;
    ``stills`` maps frame indices to PNG paths to save the rendered view of
    those frames to; ``max_seconds`` stops at that pad time; ``config`` is
    the pad configuration (default :data:`PAD_CONFIG`).
    """

    subject: str = "man"
    seed: int = 0
    source: str | None = None
    video: Path | None = None
    serve: bool = False
    host: str = "127.0.0.1"
    port: int = 8765
    realtime: bool | None = None
    linger_s: float = 0.0
    cameras: int = 4
    width: int = 1280
    rules: Rules = field(default_factory=Rules)
    max_seconds: float | None = None
    stills: dict[int, Path] = field(default_factory=dict)
    config: "bodypad.PadConfig | None" = None


@dataclass
class DemoResult:
    """How a session went: the game's summary plus the pad's counters (plain data)."""

    summary: dict[str, Any]
    events: list[GameEvent]
    frames: int
    wall_s: float
    plan: Plan | None = None
    url: str | None = None

    @property
    def fps(self) -> float:
        return self.frames / self.wall_s if self.wall_s > 0 else 0.0

    def as_dict(self) -> dict[str, Any]:
        return {**self.summary, "frames": self.frames, "wall_s": round(self.wall_s, 2), "fps": round(self.fps, 1)}


def overlay_for(game: PoseSays, t: float, recent: list[str]) -> "Any":
    """The view's HUD contents for the game at pad time ``t`` (seconds)."""
    from bodypad.view import Overlay

    hud = game.hud(t)
    timer = None
    if hud.phase == "round":
        timer = hud.time_left_s / game.rules.window_s
    big = hud.target or {"waiting": "MAKE A Y TO START", "countdown": f"GET READY {hud.time_left_s:.0f}",
                         "finished": "BOW TO QUIT", "over": "GAME OVER", "gap": ""}.get(hud.phase, "")
    accent = {"round": (60, 230, 255), "finished": (120, 255, 120), "over": (200, 200, 200)}.get(hud.phase,
                                                                                                 (255, 200, 120))
    stats = (f"score {hud.score}", f"streak {hud.streak}", f"round {hud.round}/{hud.rounds}")
    return Overlay(title="POSE SAYS", big=big, stats=stats, timer=timer, log=tuple(recent[-9:]), accent=accent)


def _synthetic_backend(opts: DemoOptions, plan: Plan) -> Backend:
    """The default synthetic world (empty start, then the scripted player) as a frames-only backend."""
    from bodypad.synthetic import World
    from bodypad_synthetic.plugin import SyntheticBackend  # the bundled synthetic:// plugin's backend

    world = World(subject=opts.subject, motion=to_phases(plan), cameras=opts.cameras, seed=opts.seed)
    return SyntheticBackend(world)


def _open_uri(uri: str, registry: Any, config: "bodypad.PadConfig") -> Backend:
    scheme = uri.split("://", 1)[0].lower() if "://" in uri else ""
    if not scheme:
        raise bodypad.SourceError("a source is a URI like 'recorded://…' or 'camera://0'", field="--source",
                                  expected="scheme://…", got=uri)
    try:
        return registry.backend(scheme)(uri, rig=None, config=config)
    except bodypad.BodypadError:
        raise
    except (OSError, ValueError) as exc:
        raise bodypad.SourceError(f"cannot open source: {exc}", field="--source", got=uri) from exc


def run_demo(opts: DemoOptions, *, on_event: Callable[[str], None] | None = None,
             backend: Backend | None = None, pipeline: Callable[..., Any] | None = None) -> DemoResult:
    """Play one session; returns when the player bows ("exit"), or the source ends.

    ``on_event`` receives each game event's text line as it happens (for a
    console log). ``backend`` and ``pipeline`` are for tests: a ready source
    instead of ``opts.source`` / the synthetic world, and a pipeline factory
    as ``bodypad.open(pipeline=...)`` takes. Raises
    :class:`bodypad.BodypadInputError` for a bad source or output path.
    """
    config = opts.config if opts.config is not None else bodypad.PadConfig.model_validate(PAD_CONFIG)
    every_frame = opts.video is not None or bool(opts.stills)
    watching = every_frame or opts.serve
    realtime = opts.serve if opts.realtime is None else opts.realtime
    results = ResultTap(keep=4096 if every_frame else 64)
    registry = bodypad.make_plugin_manager(extra_plugins=[grammar_plugin, results])
    plan: Plan | None = None
    if backend is not None:
        inner = backend
    elif opts.source is None:
        plan = plan_session(opts.rules, opts.seed)
        inner = _synthetic_backend(opts, plan)
        if pipeline is None:
            # The synthetic world renders its images on this machine's cores, beside the pad's
            # two pipelined threads; a second segmentation thread then only contends for them
            # (measured on 2 cores: the default session in 49.8 s with one, 57.8 s with two). This only
            # matters with segment.processes = 0: by default the pad segments in worker processes
            # (the session in 32.3 s against 43.6 s on threads, 16 Dec).
            from functools import partial

            from bodypad.pipeline.run import Pipeline

            pipeline = partial(Pipeline, workers=1)
    else:
        inner = _open_uri(opts.source, registry, config)
    tap = ImageTap(inner, keep=8, realtime=realtime, max_ahead=32 if every_frame else None)

    session = _Session(PoseSays(opts.rules, seed=opts.seed), on_event)
    sink = None
    frames = 0
    t_start = time.perf_counter()
    try:
        if opts.video is not None:
            from bodypad.view import VideoSink

            sink = VideoSink(opts.video, fps=tap.fps)
        if opts.serve:
            from bodypad.view import LiveServer

            session.server = LiveServer(host=opts.host, port=opts.port).start()
            if on_event is not None:
                on_event(f"live view at {session.server.url} (Ctrl-C to stop)")
        cameras = bodypad.CameraGroup.from_rig(tap.rig) if watching else None
        with bodypad.open(tap, grammar=grammar_plugin.GRAMMAR_NAME, config=config, registry=registry,
                          pipeline=pipeline) as pad:
            while True:
                ev = pad.wait(timeout=0.02 if watching else 0.2)
                session.pending += ([ev] if ev is not None else []) + pad.poll()
                if watching:  # the game moves with the frames drawn, so the HUD matches the images
                    batch = results.take()
                    for k, res in enumerate(batch):
                        if session.game.done:
                            break
                        session.play_until(res.index, res.t)
                        _draw(res, tap, cameras, session, sink, stills=opts.stills, latest=k == len(batch) - 1,
                              width=opts.width)
                else:
                    session.play_until(pad.state.frame, pad.state.t)
                frames = pad.state.frames_processed
                if session.game.done or (ev is None and pad.ended and not session.pending):
                    break
                if opts.max_seconds is not None and pad.state.t > opts.max_seconds:
                    break
                if ev is None and pad.ended:
                    session.play_until(pad.state.frame, pad.state.t)
            frames = pad.state.frames_processed
        wall = time.perf_counter() - t_start
        if session.server is not None and opts.linger_s > 0:
            time.sleep(opts.linger_s)
        game = session.game
        return DemoResult(game.summary(), list(game.log), frames, wall, plan,
                          session.server.url if session.server else None)
    finally:
        if sink is not None:
            sink.close()
        if session.server is not None:
            session.server.close()
        tap.close()


class _Session:
    """The game plus what is shown of it: pending pad events, the recent-lines log, the live server."""

    def __init__(self, game: PoseSays, on_event: Callable[[str], None] | None) -> None:
        self.game = game
        self.on_event = on_event
        self.pending: list[Any] = []
        self.recent: list[str] = []
        self.server: Any = None

    def play_until(self, frame: int, t: float) -> None:
        """Feed the pending events of frames up to ``frame``, then move the game's clock to ``t``."""
        keep = []
        for e in self.pending:
            if getattr(e, "frame", -1) > frame:
                keep.append(e)
                continue
            if self.server is not None:
                self.server.publish_event(e)
            if getattr(e, "type", "") == "command":
                self.recent.append(f"{e.t:6.2f} s  command {e.name}")
            for g in self.game.feed(e):
                self._note(g)
        self.pending = keep
        for g in self.game.advance(t):
            self._note(g)

    def _note(self, g: GameEvent) -> None:
        line = f"{g.t:6.2f} s  {g.text}"
        self.recent.append(line)
        del self.recent[:-50]
        if self.server is not None:
            self.server.publish_event({"type": "game", "kind": g.kind, "t": g.t, "text": g.text, "points": g.points})
        if self.on_event is not None:
            self.on_event(line)


def _draw(res: Any, tap: ImageTap, cameras: Any, session: _Session, sink: Any, *, stills: dict[int, Path],
          latest: bool, width: int) -> None:
    """Render one result if anyone needs it: the video (every frame), a still, the live view (the latest)."""
    live = session.server is not None and latest
    if sink is not None or res.index in stills or live:
        images = tap.images(res.index)
        if images is not None:
            import cv2

            from bodypad.view import render_view

            frame = render_view(images, res, cameras, overlay=overlay_for(session.game, res.t, session.recent),
                                width=width)
            if sink is not None:
                sink.write(frame)
            if res.index in stills:
                cv2.imwrite(str(stills[res.index]), frame)
            if live:
                session.server.publish_frame(frame)
    tap.release(res.index)


def format_summary(result: DemoResult) -> str:
    """The console summary of a session (a few lines)."""
    s = result.summary
    counts: dict[str, int] = {}
    for c in s["commands"]:
        counts[c] = counts.get(c, 0) + 1
    seen = ", ".join(f"{k} x{v}" for k, v in counts.items()) or "none"
    started = s["started_on"] or '(never started: no "yes" seen)'
    ended = s["ended_on"] or '(the source ended before an "exit")'
    lines = [
        "Pose Says - summary",
        f"  started on : {started}",
        f"  ended on   : {ended}",
        f"  score      : {s['score']}  ({s['rounds_matched']}/{s['rounds_played']} rounds matched, "
        f"{s['rounds_missed']} missed, {s['mistakes']} wrong pose{'' if s['mistakes'] == 1 else 's'}, "
        f"best streak {s['best_streak']})",
        f"  commands   : {len(s['commands'])} seen: {seen}",
        f"  frames     : {result.frames} in {result.wall_s:.1f} s ({result.fps:.1f} fps)",
    ]
    if s.get("mean_reaction_s") is not None:
        lines.insert(4, f"  reaction   : {s['mean_reaction_s']:.2f} s mean to a match")
    return "\n".join(lines)
