"""The heads-up display strip: what the game says, plus the pad's own status line."""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

__all__ = ["Overlay", "hud_panel"]


@dataclass(frozen=True)
class Overlay:
    """What a game wants on screen for one frame.

    ``title`` (top left, e.g. the game's name), ``big`` (the call, in large
    letters, e.g. "LEFT ARM UP"), ``stats`` (short "key value" strings such
    as "score 420"), ``timer`` (fraction of the round's clock left, 0–1, or
    None for no bar), ``log`` (recent event lines, newest last) and
    ``accent`` (BGR colour of the big text).
    """

    title: str = ""
    big: str = ""
    stats: tuple[str, ...] = ()
    timer: float | None = None
    log: tuple[str, ...] = ()
    accent: tuple[int, int, int] = (60, 230, 255)
    status: str = field(default="")


def _text(img: np.ndarray, s: str, org: tuple[int, int], scale: float, colour: tuple[int, int, int],
          thick: int = 1) -> None:
    cv2.putText(img, s, org, cv2.FONT_HERSHEY_SIMPLEX, scale, colour, thick, cv2.LINE_AA)


def hud_panel(overlay: Overlay | None, *, size: tuple[int, int], status: str = "") -> np.ndarray:
    """The HUD strip of ``size`` (width, height) pixels, (height, width, 3) uint8 BGR.

    ``status`` is the pad's line (frame, time, tracking, pose), drawn at the bottom.
    """
    w, h = size
    img = np.full((h, w, 3), 32, np.uint8)
    ov = overlay or Overlay()
    left_w = int(w * 0.62)
    if ov.title:
        _text(img, ov.title, (16, 32), 0.8, (255, 255, 255), 2)
    if ov.big:
        scale = 1.9
        while scale > 0.6 and cv2.getTextSize(ov.big, cv2.FONT_HERSHEY_DUPLEX, scale, 3)[0][0] > left_w - 32:
            scale -= 0.1
        (tw, th), _ = cv2.getTextSize(ov.big, cv2.FONT_HERSHEY_DUPLEX, scale, 3)
        org = (16 + (left_w - 32 - tw) // 2, 40 + (h // 2 + th) // 2)
        cv2.putText(img, ov.big, org, cv2.FONT_HERSHEY_DUPLEX, scale, ov.accent, 3, cv2.LINE_AA)
    if ov.timer is not None:
        frac = float(np.clip(ov.timer, 0.0, 1.0))
        y0, y1 = h - 58, h - 42
        cv2.rectangle(img, (16, y0), (left_w - 16, y1), (80, 80, 80), 1)
        colour = (60, 200, 60) if frac > 0.5 else (40, 200, 230) if frac > 0.25 else (50, 50, 230)
        cv2.rectangle(img, (17, y0 + 1), (17 + int((left_w - 34) * frac), y1 - 1), colour, -1)
    x = 16
    for s in ov.stats:
        _text(img, s, (x, 64), 0.6, (230, 230, 230), 1)
        x += cv2.getTextSize(s, cv2.FONT_HERSHEY_SIMPLEX, 0.6, 1)[0][0] + 28
    # the event log on the right, newest at the bottom
    cv2.line(img, (left_w, 8), (left_w, h - 8), (70, 70, 70), 1)
    _text(img, "events", (left_w + 12, 24), 0.5, (160, 160, 160), 1)
    lines = list(ov.log)[-((h - 60) // 20):]
    for i, s in enumerate(lines):
        age = len(lines) - 1 - i
        grey = int(255 - min(age, 8) * 18)
        _text(img, s[:48], (left_w + 12, 46 + 20 * i), 0.5, (grey, grey, grey), 1)
    line = status or ov.status
    if line:
        _text(img, line, (16, h - 14), 0.5, (170, 170, 170), 1)
    return img
