"""Soak run: many frames through a real pad, watching memory, threads and events.

``python -m bodypad.harness.soak --frames 100000`` plays the synthetic world
through :func:`bodypad.open` and the full pipeline, in lock-step (every frame
processed), by cycling one *loop* of cached rendered frames through a
:class:`~bodypad.capture.memory.MemoryBackend`. One loop holds:

- an empty scene (the world's empty start, held for ``--empty-s`` seconds),
- the player entering, the scripted session with its commands,
- the player leaving the volume and coming back (scenario ``leave_return``),
- a camera that delivers nothing (``None`` images) for ``--loss-s`` seconds
  while the player is in view, then comes back.

The pad is polled like a game would (every ``--poll-every`` frames, all events
counted by type). Reported (JSON on stdout, progress on stderr):

- the commands of each loop against its script's (``commands_as_expected``:
  every loop fires exactly its Y-pose's "yes" and its bow's "exit", no more);
- resident memory (``VmRSS``) after the first loop (warm-up: caches, LUTs,
  background models) and at the end → ``rss_growth_mb`` (must be < 10 MB);
- threads before :func:`bodypad.open` and after :meth:`Pad.close` (must be equal), and the
  pad's segmentation worker processes while open and after close (must be none);
  resident memory counts the workers too;
- event counts by type, and per loop; what each camera / player count should
  be from the loop's layout (``expected``), and false commands (commands
  fired on a frame whose scene has no player).

Images are 320×240 and voxels 20 mm by default. At 160×120 and 40 mm (the
first runs) a raised arm is 2–3 px wide: in a Y-pose hold the fit lost it
for up to 0.7 s and a second "yes" fired in 31 of 142 loops (16 Dec) — a
limit of fitting at that resolution, which this check would then report on
every run instead of the pad's own faults.

Exit code 0 when every check holds, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from bodypad.harness.bench import rss_mb as _own_rss_mb
from bodypad.harness.pad_memory import pad_status_mb, segment_worker_pids


def rss_mb() -> float:
    """Resident memory of this process and its children (the pad's segmentation workers), MB."""
    return float(pad_status_mb().get("VmRSS", 0.0)) or _own_rss_mb()

__all__ = ["SoakLoop", "build_loop", "run_soak", "rss_mb", "thread_count", "main", "RSS_LIMIT_MB"]

log = logging.getLogger(__name__)

RSS_LIMIT_MB = 10.0
"""Largest resident-memory growth after warm-up that passes, MB."""


def thread_count() -> int:
    """Python threads alive in this process."""
    return threading.active_count()


@dataclass
class SoakLoop:
    """One loop of cached frames and what the scene holds at each frame.

    ``frames[i]``: list (one per camera) of (H, W, 3) uint8 BGR images or
    ``None`` (the camera delivered nothing); ``present[i]``: a player is in
    the scene; ``in_volume[i]``: wholly inside the play volume;
    ``camera_missing[i]``: camera ``loss_camera`` delivers nothing;
    ``commands``: the commands the loop's script means, in order (its Y-pose
    and bow: ``("yes", "exit")``).
    """

    frames: list[list[np.ndarray | None]]
    present: np.ndarray
    in_volume: np.ndarray
    camera_missing: np.ndarray
    loss_camera: int
    fps: float
    rig: Any
    names: list[str] = field(default_factory=list)
    commands: tuple[str, ...] = ()

    def __len__(self) -> int:
        return len(self.frames)


def _script(kind: str) -> tuple[Any, ...]:
    from bodypad.synthetic.motion import Phase

    if kind == "short":  # a Y-pose and a hold; re-entry happens at each wrap of the loop
        return (Phase("arms_down", 1.0), Phase("ypose", 1.5), Phase("arms_down", 2.0))
    # a Y-pose ("yes") early, the player leaves and returns (leave_return, inserted ~45 % in), a bow ("exit")
    return (Phase("arms_down", 1.5), Phase("ypose", 2.0), Phase("arms_down", 2.0), Phase("arms_side", 1.5),
            Phase("bow", 2.0), Phase("arms_down", 3.5))


def build_loop(*, size: tuple[int, int] = (320, 240), cameras: int = 4, seed: int = 0,
               empty_s: float = 4.0, loss_camera: int = 1, loss_s: float = 2.0, script: str = "full") -> SoakLoop:
    """Render one loop of the synthetic world (see the module doc); images are shared, not copied.

    ``script="short"`` (for the default test suite): no walk out and back
    within the loop, so the loop is ~6 s instead of ~28 s.
    """
    from bodypad.synthetic import World

    world = World(subject="man", motion=list(_script(script)), cameras=cameras, size=size, seed=seed,
                  scenario=(f"empty_start:{empty_s}",) + (("leave_return",) if script == "full" else ()))
    frames: list[list[np.ndarray | None]] = []
    present, in_volume = [], []
    for i in range(world.n_frames):
        images, truth = world.render(i)
        frames.append(list(images))
        present.append(bool(truth.player_present))
        in_volume.append(bool(truth.in_volume))
    present_a, in_vol_a = np.array(present), np.array(in_volume)
    # the camera drops out for loss_s while the player is in the volume, in the last stretch of the loop
    n_loss = max(1, int(round(loss_s * world.fps)))
    inside = np.flatnonzero(in_vol_a)
    end = int(inside[-1]) - int(world.fps) if inside.size else len(frames) - 1
    start = max(0, end - n_loss)
    missing = np.zeros(len(frames), bool)
    missing[start:end] = True
    for i in np.flatnonzero(missing):
        frames[i][loss_camera] = None
    commands = tuple({"ypose": "yes", "bow": "exit"}[ph.name] for ph in _script(script) if ph.name in ("ypose", "bow"))
    return SoakLoop(frames=frames, present=present_a, in_volume=in_vol_a, camera_missing=missing,
                    loss_camera=loss_camera, fps=world.fps, rig=world.rig, names=list(world.rig.names),
                    commands=commands)


def _edges(flags: np.ndarray, *, loops: int, initial: bool) -> tuple[int, int]:
    """(rising, falling) edge counts of ``flags`` played ``loops`` times in a row after ``initial``."""
    f = np.concatenate([[initial], np.tile(np.asarray(flags, bool), loops)]).astype(np.int8)
    d = np.diff(f)
    return int((d > 0).sum()), int((d < 0).sum())


def run_soak(frames: int, *, loop: SoakLoop | None = None, voxel_m: float = 0.02, poll_every: int = 5,
             progress_every: int = 10_000, progress: Any = None, **loop_kw: Any) -> dict[str, Any]:
    """Run ``frames`` frame sets through a pad (see the module doc) → the report dict.

    ``progress``: a callable taking a one-line string (default: log at info).
    """
    import bodypad
    from bodypad.capture.memory import MemoryBackend

    say = progress or log.info
    loop = loop if loop is not None else build_loop(**loop_kw)
    L = len(loop)
    loops = -(-frames // L)
    threads_before = thread_count()
    rss_start = rss_mb()
    backend = MemoryBackend(loop.rig, loop.frames, fps=loop.fps, loops=loops)
    counts: Counter[str] = Counter()
    loop_commands: list[list[str]] = [[] for _ in range(loops)]
    false_commands: list[dict[str, Any]] = []
    log_first: list[tuple[int, str]] = []
    samples: list[tuple[int, float]] = []
    rss_warm: float | None = None
    t0 = time.perf_counter()
    done = 0
    config = {"carve": {"voxel_m": voxel_m}}

    def take(events: Sequence[Any]) -> None:
        for ev in events:
            counts[ev.type] += 1
            k = ev.frame // L if ev.frame >= 0 else 0
            if 0 <= k < loops and ev.type == "command":
                loop_commands[k].append(ev.name)
            if len(log_first) < 60 and ev.type not in ("pose_changed",):
                log_first.append((ev.frame, ev.type if ev.type != "command" else f"command:{ev.name}"))
            if ev.type == "command" and ev.frame >= 0 and not loop.present[ev.frame % L]:
                false_commands.append({"frame": ev.frame, "name": ev.name})

    with bodypad.open(backend, config=config) as pad:
        threads_open = thread_count()
        workers_open = 0  # the workers start with the first frame set: counted after the first loop
        next_report = progress_every
        while True:
            if pad.ended:
                take(pad.poll())
                break
            ev = pad.wait(timeout=1.0)
            if ev is not None:
                take([ev])
            done = pad.state.frames_processed
            if done >= poll_every:
                take(pad.poll())
            if rss_warm is None and done >= L:
                rss_warm = rss_mb()
                workers_open = len(segment_worker_pids())
                samples.append((done, rss_warm))
            if done >= next_report:
                r = rss_mb()
                samples.append((done, r))
                rate = done / max(time.perf_counter() - t0, 1e-9)
                say(f"soak: {done}/{loops * L} frames, rss {r:.1f} MB, threads {thread_count()}, "
                    f"{rate:.1f} fps, events {dict(counts)}")
                next_report += progress_every
        take(pad.poll())
        done = pad.state.frames_processed
        rss_end = rss_mb()
        state = pad.state
    time.sleep(0.2)
    threads_after = thread_count()
    workers_after = len(segment_worker_pids())
    samples.append((done, rss_end))
    elapsed = time.perf_counter() - t0
    rss_warm = rss_warm if rss_warm is not None else rss_end

    C = len(loop.names)
    cam_rise, cam_fall = _edges(~loop.camera_missing, loops=loops, initial=True)
    vol_rise, vol_fall = _edges(loop.in_volume, loops=loops, initial=False)
    expected = {
        # every camera connects once at the start; the dropped one is lost and back once per loop
        "camera_connected": C + cam_rise,
        "camera_lost": cam_fall,
        # the player enters and leaves the volume as the loop's truth says (and leaves at each wrap)
        "player_entered": vol_rise,
        "player_left": vol_fall,
    }
    checks = {
        "rss_growth_lt_limit": bool(rss_end - rss_warm < RSS_LIMIT_MB),
        "threads_joined": threads_after == threads_before,
        "workers_stopped": workers_after == 0,
        "all_frames_processed": done == loops * L,
        "camera_events_as_expected": all(counts[k] == expected[k] for k in ("camera_connected", "camera_lost")),
        "player_events_as_expected": all(counts[k] == expected[k] for k in ("player_entered", "player_left")),
        "no_false_commands": not false_commands,
        "commands_as_expected": all(c == list(loop.commands) for c in loop_commands),
        "no_events_overflow": counts["events_overflow"] == 0 and state.events_overflowed == 0,
    }
    return {
        "frames": done,
        "loop_frames": L,
        "loops": loops,
        "seconds": round(elapsed, 1),
        "fps": round(done / max(elapsed, 1e-9), 2),
        "rss_mb": {"start": round(rss_start, 1), "after_first_loop": round(rss_warm, 1), "end": round(rss_end, 1),
                   "growth_after_warmup": round(rss_end - rss_warm, 2),
                   "samples": [(n, round(r, 1)) for n, r in samples]},
        "threads": {"before": threads_before, "while_open": threads_open, "after": threads_after},
        "segment_workers": {"while_open": workers_open, "after": workers_after},
        "events": dict(sorted(counts.items())),
        "expected": expected,
        "commands_per_loop": [len(c) for c in loop_commands],
        "commands_expected_per_loop": list(loop.commands),
        "loops_with_other_commands": [(k, c) for k, c in enumerate(loop_commands) if c != list(loop.commands)][:20],
        "false_commands": false_commands[:20],
        "first_events": log_first,
        "checks": checks,
        "ok": all(checks.values()),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bodypad.harness.soak", description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=100_000, help="frame sets to process (default 100000)")
    p.add_argument("--empty-s", type=float, default=4.0, help="empty scene at the start of each loop, s (default 4)")
    p.add_argument("--loss-s", type=float, default=2.0, help="one camera delivers nothing for this long per loop, s (default 2)")
    p.add_argument("--size", default="320x240", help="image size WxH (default 320x240)")
    p.add_argument("--cameras", type=int, default=4)
    p.add_argument("--voxel-mm", type=float, default=20.0, help="voxel edge, mm (default 20)")
    p.add_argument("--json", default=None, help="also write the report here")
    p.add_argument("--progress-every", type=int, default=10_000)
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="bodypad: %(levelname)s: %(message)s")
    try:
        w, h = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        print(f"soak: error: --size: expected WxH, got {args.size!r}", file=sys.stderr)
        return 2

    def say(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    report = run_soak(args.frames, voxel_m=args.voxel_mm / 1000.0, progress=say, progress_every=args.progress_every,
                      empty_s=args.empty_s, loss_s=args.loss_s, size=(w, h), cameras=args.cameras)
    text = json.dumps(report, indent=2)
    print(text)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
    return 0 if report["ok"] else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
