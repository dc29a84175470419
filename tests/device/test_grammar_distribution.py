"""A separately installed distribution adds a grammar through the ``bodypad`` entry-point group."""

from __future__ import annotations

import importlib
import textwrap

import bodypad

from .fakes import backend, fake_pipeline

PLUGIN = '''
import bodypad
from bodypad.pipeline.grammars import load_grammar

SPEC = {"name": "arms-out", "commands": [
    {"name": "fly", "pattern": {"left_arm": "side", "right_arm": "side"}, "hold_s": 0.2}]}

@bodypad.hookimpl
def bodypad_register_grammars(register):
    register("arms-out", lambda config=None: load_grammar(SPEC, config=config))
'''


def install_fake_distribution(root):
    """A minimal installed distribution: a module plus a .dist-info with entry_points.txt."""
    (root / "arms_out_grammar.py").write_text(PLUGIN)
    info = root / "arms_out_grammar-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: arms-out-grammar\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[bodypad]\narms_out = arms_out_grammar\n")
    (info / "RECORD").write_text("")


def test_an_installed_grammar_distribution_is_discovered_by_the_pad(tmp_path, monkeypatch):
    assert "arms-out" not in bodypad.make_plugin_manager().grammars
    install_fake_distribution(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    reg = bodypad.make_plugin_manager()
    assert reg.grammars["arms-out"][1] == "arms_out"  # named by its entry point
    script = [{}] * 5 + [dict(left_arm=(0, 0), right_arm=(0, 0))] * 10
    with bodypad.open(backend(script), grammar="arms-out", pipeline=fake_pipeline(script)) as pad:
        fired = [(e.name, e.frame, e.grammar) for e in pad if e.type == "command"]
    assert fired == [("fly", 5 + 5, "arms-out")]


def test_the_plugin_filter_can_leave_it_out(tmp_path, monkeypatch):
    install_fake_distribution(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("BODYPAD_PLUGINS", "default_grammar")
    importlib.invalidate_caches()
    assert set(bodypad.make_plugin_manager().grammars) == {"default", "wave"}
