"""Entry point ``synthetic`` (group ``bodypad``): the synthetic world as a camera backend, scheme ``synthetic``.

URI form (every key optional)::

    synthetic://?subject=man&motion=session&cameras=4&seed=0&width=640&height=480&seconds=30&realtime=0
               &fps=25&scenario=empty_start,bystander

``subject`` woman | man | broad_man; ``motion`` a script name (session,
poses, commands, locomotion) or a path to a motion .json / .bvh file;
``scenario`` comma-separated (default ``empty_start``; ``none`` for none);
``realtime=1`` paces frames at ``fps`` on the monotonic clock and makes the
backend live (a pad may then drop stale frames).

The backend yields :class:`~bodypad.capture.FrameSet` objects with images
only: the world's truth never travels through it (eval reads the truth from
:class:`bodypad.synthetic.World` directly).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, unquote, urlsplit

import bodypad
from bodypad.capture.backend import Backend, FrameSet
from bodypad.errors import BodypadInputError, SourceError
from bodypad.synthetic import World

__all__ = ["bodypad_register_backends", "open_synthetic_uri", "SyntheticBackend"]

_KEYS = {"subject", "motion", "cameras", "seed", "width", "height", "seconds", "realtime", "fps", "scenario"}


@bodypad.hookimpl
def bodypad_register_backends(register) -> None:
    register("synthetic", open_synthetic_uri)


class SyntheticBackend(Backend):
    """Frame sets rendered from a :class:`~bodypad.synthetic.World`, in order, then ``None`` at its end."""

    def __init__(self, world: World, *, realtime: bool = False) -> None:
        self._world = world
        self.rig = world.rig
        self.fps = world.fps
        self.live = bool(realtime)
        self._next = 0
        self._t0: float | None = None
        self._closed = False

    def read(self, timeout: float | None = None) -> FrameSet | None:
        if self._closed or self._next >= self._world.n_frames:
            return None
        i = self._next
        t = i / self.fps
        images = self._world.frame(i)
        if self.live:
            # paced on the monotonic clock from the first frame on; a late frame is not waited for
            now = time.perf_counter()
            if self._t0 is None:
                self._t0 = now - t
            wait = self._t0 + t - now
            if wait > 0:
                if timeout is not None and wait > timeout:
                    time.sleep(timeout)
                    raise TimeoutError(f"no synthetic frame within {timeout} s")
                time.sleep(wait)
        self._next += 1
        return FrameSet(index=i, t=t, images=tuple(images), arrival=time.perf_counter())

    def close(self) -> None:
        self._closed = True


def _num(q: dict[str, list[str]], key: str, default, kind: type = float):
    """Option ``key`` of the query as ``kind`` (int or float), or ``default`` when absent."""
    if key not in q:
        return default
    try:
        return kind(q[key][0])
    except ValueError:
        raise SourceError(f"{key} must be {'a whole number' if kind is int else 'a number'}", field=f"source.{key}",
                          expected=kind.__name__, got=q[key][0]) from None


def open_synthetic_uri(uri: str, *, rig: Any = None, config: Any = None) -> SyntheticBackend:
    """Open a ``synthetic://?…`` URI (see the module docstring) → :class:`SyntheticBackend`."""
    parts = urlsplit(uri)
    if parts.scheme != "synthetic":
        raise SourceError("not a synthetic:// URI", field="source", expected="synthetic://?…", got=uri)
    q = parse_qs(parts.query, keep_blank_values=False)
    unknown = sorted(set(q) - _KEYS)
    if unknown:
        raise SourceError(f"unknown option {unknown[0]!r}", field="source", expected=", ".join(sorted(_KEYS)), got=uri)
    motion: str | Path = unquote(q.get("motion", ["session"])[0])
    if str(motion).endswith((".json", ".bvh")):
        motion = Path(motion)
    scen_raw = q.get("scenario", ["empty_start"])[0]
    scenario = () if scen_raw == "none" else tuple(s for s in scen_raw.split(",") if s)
    try:
        world = World(
            q.get("subject", ["man"])[0], motion=motion, cameras=_num(q, "cameras", 4, int),
            size=(_num(q, "width", 640, int), _num(q, "height", 480, int)), seed=_num(q, "seed", 0, int),
            fps=_num(q, "fps", 25.0), seconds=_num(q, "seconds", None), scenario=scenario,
        )
    except SourceError:
        raise
    except BodypadInputError as exc:
        raise SourceError(f"synthetic world: {exc.message}", field=f"source.{exc.field}" if exc.field else "source",
                          expected=exc.expected, got=exc.got) from None
    return SyntheticBackend(world, realtime=_num(q, "realtime", 0, int) != 0)
