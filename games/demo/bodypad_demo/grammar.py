"""The game's own grammar, registered as a bodypad plugin.

"Pose Says" needs a command per target pose, so it brings a declarative
grammar (data: a pattern over the pose 5-tuple per command, as in a grammar
file) made from :data:`bodypad_demo.targets.TARGETS`, and registers it
under the name ``"pose-says"`` through the ``bodypad_register_grammars``
hook. The demo passes this module to ``bodypad.make_plugin_manager(
extra_plugins=[...])``; an installed game would list it in its own
``bodypad`` entry points instead.
"""

from __future__ import annotations

from typing import Any, Callable

import bodypad

from bodypad_demo.targets import QUIT, TARGETS

__all__ = ["GRAMMAR_NAME", "grammar_spec", "bodypad_register_grammars"]

GRAMMAR_NAME = "pose-says"


def grammar_spec() -> dict[str, Any]:
    """The grammar as the data a grammar file holds (see docs/grammars.md)."""
    commands = [{"name": t.command, "pattern": t.pose.as_dict(), "description": t.label.lower()} for t in TARGETS]
    commands.append({"name": QUIT, "pattern": bodypad.BOW.as_dict(), "description": "bow: quit the game"})
    return {"name": GRAMMAR_NAME, "description": "Pose Says: one command per target pose, a bow quits.",
            "commands": commands}


def _make(config: Any = None) -> Any:
    load = getattr(bodypad, "load_grammar", None)
    if load is None:  # older bodypad: the loader lives with the pipeline
        from bodypad.pipeline.grammars import load_grammar as load
    return load(grammar_spec(), config=config)


@bodypad.hookimpl
def bodypad_register_grammars(register: Callable[..., None]) -> None:
    """Register the ``pose-says`` grammar."""
    register(GRAMMAR_NAME, _make)
