"""The code in docs/first-game.md and docs/grammars.md runs and does what the page says.

The first game runs here on a fake pipeline (the real run, on the synthetic
world, is pasted into the page; ``test_synthetic_session`` covers that path).
"""

from __future__ import annotations

import re
from pathlib import Path

import bodypad
from bodypad.pipeline.grammars import CommandEngine, Observation

from .fakes import backend, fake_pipeline
from .skeletons import BOW, Y, figure

DOCS = Path(__file__).resolve().parents[2] / "docs"


def python_blocks(page: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", (DOCS / page).read_text(encoding="utf-8"), re.S)


def test_the_first_game_fits_in_20_lines_and_plays(monkeypatch, capsys):
    code = python_blocks("first-game.md")[0]
    assert len(code.strip().splitlines()) <= 20
    script = [None] * 5 + [{}] * 5 + [Y] * 12 + [{}] * 5 + [BOW] * 12 + [{}] * 10
    real_open = bodypad.open
    opened = []

    def fake_open(source, **kw):
        assert source.startswith("synthetic://")
        opened.append(source)
        return real_open(backend(script), pipeline=fake_pipeline(script), **kw)

    monkeypatch.setattr(bodypad, "open", fake_open)
    exec(compile(code, "first-game.md", "exec"), {"__name__": "first_game"})
    out = capsys.readouterr().out
    assert opened and "YES!  score = 1" in out and "bye! final score 1" in out
    assert out.index("player entered") < out.index("YES!") < out.index("bye!")


def test_the_jump_grammar_example_fires_once_per_leap():
    ns: dict = {}
    exec(python_blocks("grammars.md")[1].split("with bodypad.open")[0], ns)
    engine = CommandEngine([ns["Jump"]()])
    fired = []
    for i in range(60):
        j = figure()
        if 30 <= i < 35 or 45 <= i < 50:
            j[:, 2] += 0.2
        fired += [i for ev in engine.step(Observation(frame=i, t=i / 25, tracked=True, joints=j, pose=None))]
    assert fired == [30, 45]
