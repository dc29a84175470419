"""The built-in ``synthetic`` backend comes in through its entry point and opens ``synthetic://`` URIs."""

from __future__ import annotations

import numpy as np
import pytest

import bodypad
from bodypad.capture.backend import Backend, FrameSet
from bodypad.errors import BodypadInputError, SourceError


def test_plugin_manager_finds_synthetic_via_its_entry_point(monkeypatch) -> None:
    from importlib.metadata import entry_points

    eps = {ep.name: ep.value for ep in entry_points(group="bodypad")}
    assert eps.get("synthetic") == "bodypad_synthetic.plugin"
    monkeypatch.setenv("BODYPAD_PLUGINS", "synthetic")
    reg = bodypad.make_plugin_manager()
    assert set(reg.backends) == {"synthetic"}
    factory, plugin_name = reg.backends["synthetic"]
    assert plugin_name == "synthetic"
    monkeypatch.setenv("BODYPAD_PLUGINS", "")
    assert "synthetic" not in bodypad.make_plugin_manager().backends


def test_uri_options_reach_the_world() -> None:
    open_uri = bodypad.make_plugin_manager().backend("synthetic")
    b = open_uri("synthetic://?subject=broad_man&motion=poses&cameras=3&seed=5&width=160&height=120"
                 "&seconds=2&fps=20&scenario=none")
    assert isinstance(b, Backend) and not b.live and b.fps == 20.0 and len(b.rig) == 3
    with b:
        sets = list(b)
    assert len(sets) == 40 and all(isinstance(fs, FrameSet) for fs in sets)
    assert [fs.index for fs in sets] == list(range(40)) and sets[1].t == pytest.approx(0.05)
    assert sets[0].images[0].shape == (120, 160, 3) and len(sets[0].images) == 3
    # scenario=none: the player is there from frame 0 (the images differ from an empty-start world)
    e = open_uri("synthetic://?subject=broad_man&motion=poses&cameras=3&seed=5&width=160&height=120&seconds=2&fps=20")
    assert not np.array_equal(e.read().images[0], sets[0].images[0])
    assert b.read() is None, "closed"


def test_defaults_and_realtime() -> None:
    open_uri = bodypad.make_plugin_manager().backend("synthetic")
    b = open_uri("synthetic://?width=160&height=120&seconds=0.2&realtime=1&fps=25")
    assert b.live and len(b.rig) == 4 and b.rig.cameras[0].size == (160, 120)
    fs = [b.read() for _ in range(5)]
    assert fs[-1].arrival - fs[0].arrival >= 0.1, "realtime paces the frames"
    assert b.read() is None


@pytest.mark.parametrize("uri", [
    "synthetic://?subject=ghost", "synthetic://?cameras=12", "synthetic://?cameras=two", "synthetic://?colour=red",
    "synthetic://?motion=tango", "synthetic://?scenario=flood", "synthetic://?width=10&height=10",
    "synthetic://?motion=missing.bvh",
])
def test_bad_uris_are_source_errors(uri: str) -> None:
    open_uri = bodypad.make_plugin_manager().backend("synthetic")
    with pytest.raises(BodypadInputError) as e:
        open_uri(uri)
    assert isinstance(e.value, SourceError) and e.value.field and e.value.field.startswith("source")
