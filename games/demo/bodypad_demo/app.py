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

__all__ = ["DemoOptions", "DemoResult", "run_demo", "format_summary", "overlay_for"]

log = logging.getLogger(__name__)


@dataclass
class DemoOptions:
    """What ``bodypad demo`` was asked for.

    ``source`` None = the synthetic world with the scripted player (``subject``,
    ``seed``, ``cameras``); ``video`` a path to write the rendered view to;
    ``serve`` to serve the live view on ``host``:``port``; ``realtime`` paces
    a finite source to its frame rate (default: when serving);
    ``linger_s`` keeps the live view up that long after the game ends.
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
    from bodypad.synthetic import World

    world = World(subject=opts.subject, motion=to_phases(plan), cameras=opts.cameras, seed=opts.seed)
    try:
        from bodypad_synthetic.plugin import SyntheticBackend  # the bundled plugin's backend, if it takes a world
        return SyntheticBackend(world)
    except (ImportError, TypeError):
        return _WorldBackend(world)


class _WorldBackend(Backend):
    """Frame sets straight from a synthetic world's pipeline-facing frames (no truth)."""

    def __init__(self, world: Any) -> None:
        self.world = world
        self.rig = world.rig
        self.fps = float(world.fps)
        self.live = False
        self._i = 0

    def read(self, timeout: float | None = None):
        from bodypad.capture import FrameSet

        if self._i >= self.world.n_frames:
            return None
        i, self._i = self._i, self._i + 1
        return FrameSet(index=i, t=i / self.fps, images=tuple(self.world.frame(i)), arrival=time.perf_counter())


def _open_uri(uri: str, registry: Any) -> Backend:
    scheme = uri.split("://", 1)[0].lower() if "://" in uri else ""
    if not scheme:
        raise bodypad.SourceError("a source is a URI like 'recorded://…' or 'camera://0'", field="--source",
                                  expected="scheme://…", got=uri)
    try:
        return registry.backend(scheme)(uri, rig=None, config=bodypad.PadConfig())
    except bodypad.BodypadError:
        raise
    except (OSError, ValueError) as exc:
        raise bodypad.SourceError(f"cannot open source: {exc}", field="--source", got=uri) from exc


def run_demo(opts: DemoOptions, *, on_event: Callable[[str], None] | None = None) -> DemoResult:
    """Play one session; returns when the player bows ("exit"), or the source ends.

    ``on_event`` receives each game event's text line as it happens (for a
    console log). Raises :class:`bodypad.BodypadInputError` for a bad source
    or output path.
    """
    watching = opts.video is not None or opts.serve
    realtime = opts.serve if opts.realtime is None else opts.realtime
    results = ResultTap(keep=64 if opts.video is None else 4096)
    registry = bodypad.make_plugin_manager(extra_plugins=[grammar_plugin, results])
    plan: Plan | None = None
    if opts.source is None:
        plan = plan_session(opts.rules, opts.seed)
        inner = _synthetic_backend(opts, plan)
    else:
        inner = _open_uri(opts.source, registry)
    tap = ImageTap(inner, keep=8, realtime=realtime, max_ahead=32 if opts.video is not None else None)

    game = PoseSays(opts.rules, seed=opts.seed)
    recent: list[str] = []
    sink = server = None
    frames = 0
    t_start = time.perf_counter()
    try:
        if opts.video is not None:
            from bodypad.view import VideoSink

            sink = VideoSink(opts.video, fps=tap.fps)
        if opts.serve:
            from bodypad.view import LiveServer

            server = LiveServer(host=opts.host, port=opts.port).start()
            if on_event is not None:
                on_event(f"live view at {server.url} (Ctrl-C to stop)")
        cameras = bodypad.CameraGroup.from_rig(tap.rig) if watching else None
        with bodypad.open(tap, grammar=grammar_plugin.GRAMMAR_NAME, registry=registry) as pad:
            while True:
                ev = pad.wait(timeout=0.02 if watching else 0.2)
                events = ([ev] if ev is not None else []) + pad.poll()
                for e in events:
                    if server is not None:
                        server.publish_event(e)
                    for g in game.feed(e):
                        _note(g, recent, server, on_event)
                    if getattr(e, "type", "") == "command":
                        recent.append(f"{e.t:6.2f} s  command {e.name}")
                for g in game.advance(pad.state.t):
                    _note(g, recent, server, on_event)
                if watching:
                    _draw(results.take(), tap, cameras, game, recent, sink, server, video=opts.video is not None)
                frames = pad.state.frames_processed
                if game.done or (ev is None and pad.ended):
                    break
                if opts.max_seconds is not None and pad.state.t > opts.max_seconds:
                    break
            frames = pad.state.frames_processed
        wall = time.perf_counter() - t_start
        if server is not None and opts.linger_s > 0:
            time.sleep(opts.linger_s)
        return DemoResult(game.summary(), list(game.log), frames, wall, plan, server.url if server else None)
    finally:
        if sink is not None:
            sink.close()
        if server is not None:
            server.close()
        tap.close()


def _note(g: GameEvent, recent: list[str], server: Any, on_event: Callable[[str], None] | None) -> None:
    line = f"{g.t:6.2f} s  {g.text}"
    recent.append(line)
    if server is not None:
        server.publish_event({"type": "game", "kind": g.kind, "t": g.t, "text": g.text, "points": g.points})
    if on_event is not None:
        on_event(line)


def _draw(results: list[Any], tap: ImageTap, cameras: Any, game: PoseSays, recent: list[str], sink: Any,
          server: Any, *, video: bool) -> None:
    from bodypad.view import render_view

    todo = results if video else results[-1:]
    for res in todo:
        images = tap.images(res.index)
        if images is None:
            continue
        frame = render_view(images, res, cameras, overlay=overlay_for(game, res.t, recent))
        if sink is not None:
            sink.write(frame)
        if server is not None:
            server.publish_frame(frame)
    if results:
        tap.release(results[-1].index)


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
        f"{s['rounds_missed']} missed, {s['mistakes']} wrong poses, best streak {s['best_streak']})",
        f"  commands   : {len(s['commands'])} seen: {seen}",
        f"  frames     : {result.frames} in {result.wall_s:.1f} s ({result.fps:.1f} fps)",
    ]
    if s.get("mean_reaction_s") is not None:
        lines.insert(4, f"  reaction   : {s['mean_reaction_s']:.2f} s mean to a match")
    return "\n".join(lines)
