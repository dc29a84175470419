"""Small synthetic scenes for the silhouette tests: a textured background, noise, a 'player' and distractors."""

from __future__ import annotations

import numpy as np

from bodypad.models.camera import Rig

W, H = 320, 240


def background(seed: int = 0, size: tuple[int, int] = (W, H)) -> np.ndarray:
    """(H, W, 3) uint8: smooth random colour texture (walls and floor of a room, roughly)."""
    import cv2

    rng = np.random.default_rng(seed)
    w, h = size
    small = rng.uniform(40, 210, size=(h // 16 + 1, w // 16 + 1, 3)).astype(np.float32)
    return np.clip(cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC), 0, 255).astype(np.uint8)


def noisy(img: np.ndarray, rng: np.random.Generator, sigma: float = 2.5, gain: float = 1.0) -> np.ndarray:
    return np.clip(img.astype(np.float32) * gain + rng.normal(0, sigma, img.shape), 0, 255).astype(np.uint8)


def player_mask(size: tuple[int, int] = (W, H), *, x: int = 150) -> np.ndarray:
    """(H, W) bool: a stick person (head, torso, two arms out, two legs), ~90 px tall at 320×240."""
    import cv2

    w, h = size
    m = np.zeros((h, w), np.uint8)
    cv2.circle(m, (x, 60), 9, 1, -1)                    # head
    cv2.rectangle(m, (x - 12, 70), (x + 12, 130), 1, -1)  # torso
    cv2.line(m, (x - 12, 75), (x - 50, 80), 1, 5)         # arms
    cv2.line(m, (x + 12, 75), (x + 50, 80), 1, 5)
    cv2.line(m, (x - 7, 130), (x - 12, 185), 1, 8)        # legs
    cv2.line(m, (x + 7, 130), (x + 12, 185), 1, 8)
    return m > 0


def paint(img: np.ndarray, mask: np.ndarray, colour: tuple[int, int, int]) -> np.ndarray:
    out = img.copy()
    out[mask] = colour
    return out


def one_camera_rig(n: int = 1, size: tuple[int, int] = (W, H)) -> Rig:
    w, h = size
    return Rig(cameras=[dict(name=f"c{i}", size=size, matrix=[[w, 0, w / 2], [0, w, h / 2], [0, 0, 1]])
                        for i in range(n)])
