"""Pictures of the synthetic world: every camera of one frame with the true skeleton drawn (for docs and eyes).

>>> from bodypad.synthetic import World
>>> from bodypad.synthetic.preview import contact_sheet
>>> w = World("woman", motion="poses", seconds=6.0)            # doctest: +SKIP
>>> cv2.imwrite("sheet.png", contact_sheet(w, 100))             # doctest: +SKIP
"""

from __future__ import annotations

import cv2
import numpy as np

from bodypad.camera import Camera
from bodypad.models.skeleton import BONES, JOINT_INDEX

__all__ = ["draw_skeleton", "contact_sheet"]

_EXTRA_LINES = (("neck", "left_shoulder"), ("neck", "right_shoulder"), ("pelvis", "left_hip"), ("pelvis", "right_hip"))


def draw_skeleton(image: np.ndarray, camera: Camera, joints: np.ndarray) -> np.ndarray:
    """A copy of ``image`` (H, W, 3) uint8 BGR with ``joints`` (15, 3) metres, world, drawn as seen by ``camera``."""
    out = image.copy()
    if not np.all(np.isfinite(joints)):
        return out
    uv = camera.project(joints)
    pts = {n: (int(round(uv[i, 0])), int(round(uv[i, 1]))) for n, i in JOINT_INDEX.items()}
    for a, b in list(BONES.values()) + list(_EXTRA_LINES):
        side = (0, 220, 255) if a.startswith("left") or b.startswith("left") else (
            (255, 160, 0) if a.startswith("right") or b.startswith("right") else (0, 255, 0))
        cv2.line(out, pts[a], pts[b], side, 1, cv2.LINE_AA)
    for n, p in pts.items():
        cv2.circle(out, p, 3, (0, 0, 255), -1, cv2.LINE_AA)
    return out


def contact_sheet(world, i: int, *, columns: int = 2, label: bool = True) -> np.ndarray:
    """Every camera's image of frame ``i`` with the true joints drawn, tiled ``columns`` wide (uint8 BGR)."""
    images, truth = world.render(i)
    tiles = []
    for c, cam in enumerate(world.cameras):
        im = draw_skeleton(images[c], cam, truth.joints)
        if label:
            text = f"{cam.name}  {world.subject.name}  t={truth.t:.2f}s  {truth.phase}"
            (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.5, 1)
            cv2.rectangle(im, (4, 4), (12 + tw, 12 + th), (0, 0, 0), -1)
            cv2.putText(im, text, (8, 8 + th), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
        tiles.append(im)
    while len(tiles) % columns:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[r:r + columns]) for r in range(0, len(tiles), columns)]
    return np.vstack(rows)


def write_subject_sheets(out_dir, *, seed: int = 0) -> list:
    """Write ``subject_<name>.png`` for each built-in subject: the middle of its first held Y-pose in the
    session, every camera, true joints drawn. Returns the paths written."""
    from pathlib import Path

    from bodypad.synthetic.subjects import SUBJECT_NAMES
    from bodypad.synthetic.world import World

    out = []
    for name in SUBJECT_NAMES:
        w = World(name, motion="session", seed=seed, seconds=60.0)
        phases = w.truth_phases()
        start = next(i for i, p in enumerate(phases) if p == "ypose")
        end = next(i for i in range(start, len(phases)) if phases[i] != "ypose")
        path = Path(out_dir) / f"subject_{name}.png"
        cv2.imwrite(str(path), contact_sheet(w, (start + end) // 2))
        out.append(path)
    return out
