"""Hook specifications: what a bodypad plugin can implement.

A plugin is any module or object with functions named like these specs and
decorated with :data:`bodypad.hookimpl`; bundled plugins and third-party
ones are registered alike, through the ``bodypad`` entry-point group. A hook
implementation may accept fewer arguments than its spec, so specs can grow
without breaking plugins.

Hooks are grouped by phase. **Setup hooks** run once when a plugin manager is
made and take a ``register`` callback; **observer hooks** run on the pad's
worker thread and must return quickly. Nothing here is on the per-frame hot
path except the observers; the per-frame loop calls plain typed objects.
"""

from __future__ import annotations

from typing import Any, Callable

import pluggy

__all__ = ["hookspec", "hookimpl", "PROJECT"]

PROJECT = "bodypad"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


# --- setup: register what the plugin brings -------------------------------------------


@hookspec
def bodypad_register_backends(register: Callable[..., None]) -> None:
    """Register camera backends (frame sources).

    Called once per plugin manager, when it is made.

    :param register: ``register(scheme, factory)`` where ``scheme`` is the URI
        scheme the backend serves (``"synthetic"`` for ``synthetic://…``) and
        ``factory(uri: str, *, rig, config) -> bodypad.capture.Backend`` opens it.
        Registering a scheme twice is an error naming both plugins.
    :return: nothing; all results are collected through ``register``.
    """


@hookspec
def bodypad_register_grammars(register: Callable[..., None]) -> None:
    """Register pose grammars (pose → command semantics).

    Called once per plugin manager, when it is made.

    :param register: ``register(name, factory)`` where ``factory(config) ->
        bodypad.interpret.Grammar`` makes a fresh grammar object for one pad.
        A code grammar sees each frame's pose and skeleton history and returns
        commands; a declarative grammar file is loaded by
        ``bodypad.load_grammar`` and needs no plugin.
    :return: nothing.
    """


@hookspec
def bodypad_register_foreground(register: Callable[..., None]) -> None:
    """Register foreground (silhouette) extractors.

    Called once per plugin manager, when it is made.

    :param register: ``register(name, factory)`` where ``factory(camera,
        config) -> bodypad.pipeline.segment.ForegroundExtractor`` makes one extractor
        per camera. ``SegmentConfig.method`` selects one by name.
    :return: nothing.
    """


# --- observers: called by a running pad -------------------------------------------------


@hookspec
def bodypad_on_event(event: Any, pad: Any) -> None:
    """Called for every event a pad emits, before it enters the pad's queue.

    Runs on the pad's worker thread, once per event; must return quickly. A
    plugin that raises is reported once (a ``plugin_disabled`` event naming
    it), disabled for this pad, and the pad keeps running.

    :param event: the frozen event model (see ``bodypad.models.events``).
    :param pad: the :class:`bodypad.Pad` emitting it.
    :return: ignored.
    """


@hookspec
def bodypad_on_frame(result: Any, pad: Any) -> None:
    """Called once per processed frame set with its :class:`bodypad.pipeline.FrameResult`.

    Runs on the pad's worker thread; must return quickly (its cost shows in
    ``bodypad bench``). Isolated like :func:`bodypad_on_event`.

    :return: ignored.
    """
