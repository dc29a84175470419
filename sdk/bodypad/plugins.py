"""The plugin manager factory and the registries it fills.

No manager exists at import time: :func:`make_plugin_manager` makes a fresh
one, loads the ``bodypad`` entry points (the bundled plugins come in exactly
like third-party ones), registers any extra plugins given, and collects what
the setup hooks register into a :class:`Registry`.

Set ``BODYPAD_PLUGINS`` to a comma-separated list of entry-point names to
load only those (``BODYPAD_PLUGINS=synthetic,default_grammar``); set it to
an empty string to load none.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from typing import Any, Callable, Iterable

import pluggy

from bodypad import hookspecs
from bodypad.errors import BodypadInputError, PluginError

__all__ = ["Registry", "make_plugin_manager", "ENV_PLUGINS", "ENTRY_POINT_GROUP"]

log = logging.getLogger(__name__)
ENV_PLUGINS = "BODYPAD_PLUGINS"
ENTRY_POINT_GROUP = "bodypad"


@dataclass
class Registry:
    """What the plugins registered: name → (factory, plugin name), per kind."""

    pm: pluggy.PluginManager
    backends: dict[str, tuple[Callable[..., Any], str]] = field(default_factory=dict)
    grammars: dict[str, tuple[Callable[..., Any], str]] = field(default_factory=dict)
    foreground: dict[str, tuple[Callable[..., Any], str]] = field(default_factory=dict)

    def backend(self, scheme: str) -> Callable[..., Any]:
        """The factory registered for URI ``scheme``."""
        return _lookup(self.backends, scheme, what="camera backend for scheme", field="source")

    def grammar(self, name: str) -> Callable[..., Any]:
        """The grammar factory registered as ``name``."""
        return _lookup(self.grammars, name, what="grammar named", field="grammar")

    def foreground_factory(self, name: str) -> Callable[..., Any]:
        """The foreground-extractor factory registered as ``name``."""
        return _lookup(self.foreground, name, what="foreground extractor named", field="segment.method")


def _lookup(table: dict[str, tuple[Callable[..., Any], str]], name: str, *, what: str, field: str) -> Callable[..., Any]:
    try:
        return table[name][0]
    except KeyError:
        known = ", ".join(sorted(table)) or "none"
        raise BodypadInputError(f"no {what} {name!r}", field=field, expected=f"one of: {known}", got=name) from None


def _allowed() -> set[str] | None:
    raw = os.environ.get(ENV_PLUGINS)
    if raw is None:
        return None
    return {p.strip() for p in raw.split(",") if p.strip()}


def make_plugin_manager(extra_plugins: Iterable[Any] = ()) -> Registry:
    """A fresh plugin manager with entry points loaded, plus ``extra_plugins``; its registries filled.

    Raises :class:`PluginError` when a plugin's entry point cannot be imported
    or a setup hook raises (naming the plugin), and ``ValueError`` when two
    plugins register the same name.
    """
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    allowed = _allowed()
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if allowed is not None and ep.name not in allowed:
            continue
        if pm.get_plugin(ep.name) is not None or pm.is_blocked(ep.name):
            continue
        try:
            plugin = ep.load()
        except Exception as exc:  # a broken third-party plugin must not break bodypad
            log.warning("bodypad plugin %r could not be loaded: %s", ep.name, exc)
            continue
        pm.register(plugin, name=ep.name)
    for plugin in extra_plugins:
        pm.register(plugin)
    pm.check_pending()

    reg = Registry(pm=pm)
    for kind, hook in (("backends", "bodypad_register_backends"),
                       ("grammars", "bodypad_register_grammars"),
                       ("foreground", "bodypad_register_foreground")):
        table = getattr(reg, kind)
        for impl in getattr(pm.hook, hook).get_hookimpls():
            pname = impl.plugin_name

            def register(name: str, factory: Callable[..., Any], *, _t=table, _p=pname, _k=kind) -> None:
                if name in _t:
                    raise ValueError(f"{_k} name {name!r} registered by both {_t[name][1]!r} and {_p!r}")
                _t[name] = (factory, _p)

            try:
                impl.function(**({"register": register} if "register" in impl.argnames else {}))
            except ValueError:
                raise
            except Exception as exc:
                raise PluginError(pname, hook, exc) from exc
    return reg
