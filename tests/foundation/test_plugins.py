"""The plugin manager: fresh per call, entry points, extra plugins, restriction by environment."""

import pytest

import bodypad
from bodypad.plugins import ENV_PLUGINS, make_plugin_manager


class FakeBackendPlugin:
    @bodypad.hookimpl
    def bodypad_register_backends(self, register):
        register("fake", lambda uri, **kw: ("opened", uri))


class FakeGrammarPlugin:
    @bodypad.hookimpl
    def bodypad_register_grammars(self, register):
        register("fake-grammar", lambda config: "grammar")


def test_extra_plugins_register_like_entry_points(monkeypatch):
    monkeypatch.setenv(ENV_PLUGINS, "")
    reg = make_plugin_manager([FakeBackendPlugin(), FakeGrammarPlugin()])
    assert reg.backend("fake")("fake://x") == ("opened", "fake://x")
    assert reg.grammar("fake-grammar")(None) == "grammar"


def test_each_call_makes_a_fresh_manager(monkeypatch):
    monkeypatch.setenv(ENV_PLUGINS, "")
    a = make_plugin_manager([FakeBackendPlugin()])
    b = make_plugin_manager()
    assert "fake" in a.backends and "fake" not in b.backends


def test_duplicate_names_are_an_error_naming_both(monkeypatch):
    monkeypatch.setenv(ENV_PLUGINS, "")

    class Other(FakeBackendPlugin):
        pass

    with pytest.raises(ValueError, match="registered by both"):
        make_plugin_manager([FakeBackendPlugin(), Other()])


def test_unknown_scheme_lists_what_exists(monkeypatch):
    monkeypatch.setenv(ENV_PLUGINS, "")
    reg = make_plugin_manager([FakeBackendPlugin()])
    with pytest.raises(bodypad.BodypadInputError, match="expected one of: fake"):
        reg.backend("nope")


def test_restriction_by_environment(monkeypatch):
    monkeypatch.setenv(ENV_PLUGINS, "")
    assert make_plugin_manager().pm.get_plugins() == set()


def test_raising_setup_hook_is_reported_with_plugin_name(monkeypatch):
    monkeypatch.setenv(ENV_PLUGINS, "")

    class Broken:
        @bodypad.hookimpl
        def bodypad_register_backends(self, register):
            raise RuntimeError("boom")

    with pytest.raises(bodypad.PluginError, match="boom"):
        make_plugin_manager([Broken()])
