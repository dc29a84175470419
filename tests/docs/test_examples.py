"""The code in docs/plugins.md works as written."""

from __future__ import annotations

import re
import types
from pathlib import Path

import cv2
import numpy as np

import bodypad
from bodypad.models.camera import CameraSpec

DOCS = Path(__file__).resolve().parents[2] / "docs"


def _block(page: str, marker: str) -> str:
    for code in re.findall(r"```python\n(.*?)```", (DOCS / page).read_text(encoding="utf-8"), re.S):
        if marker in code:
            return code
    raise AssertionError(f"no python block with {marker!r} in docs/{page}")


def _module(code: str, name: str) -> types.ModuleType:
    mod = types.ModuleType(name)
    exec(compile(code, f"docs/plugins.md:{name}", "exec"), mod.__dict__)
    return mod


def test_the_grammar_plugin_example_registers_a_working_grammar() -> None:
    mod = _module(_block("plugins.md", "bodypad_register_grammars"), "doc_grammar")
    reg = bodypad.make_plugin_manager(extra_plugins=[mod])
    grammar = reg.grammar("pose-says")(None)
    assert isinstance(grammar, bodypad.Grammar)
    obs = bodypad.Observation(frame=0, t=0.0, tracked=True, joints=None, pose=bodypad.Y_POSE)
    later = bodypad.Observation(frame=10, t=0.4, tracked=True, joints=None, pose=bodypad.Y_POSE)
    assert grammar.update(obs, None) == []
    assert [c.name for c in grammar.update(later, None)] == ["yes"]


def test_the_backend_plugin_example_plays_a_folder_of_stills(tmp_path: Path) -> None:
    mod = _module(_block("plugins.md", "bodypad_register_backends"), "doc_stills")
    rig = bodypad.Rig(cameras=[CameraSpec(name=n, size=(8, 6), matrix=[[10, 0, 4], [0, 10, 3], [0, 0, 1]])
                               for n in ("cam_a", "cam_b")])
    for c, cam in enumerate(("cam_a", "cam_b")):
        (tmp_path / cam).mkdir()
        for i in range(3):
            cv2.imwrite(str(tmp_path / cam / f"{i:04d}.png"), np.full((6, 8, 3), 10 * i + c, np.uint8))
    reg = bodypad.make_plugin_manager(extra_plugins=[mod])
    backend = reg.backend("stills")(f"stills://{tmp_path}?fps=10", rig=rig, config=None)
    sets = list(backend)
    assert [fs.index for fs in sets] == [0, 1, 2] and sets[2].t == 0.2
    assert sets[1].images[1][0, 0, 0] == 11 and sets[1].images[0].shape == (6, 8, 3)
