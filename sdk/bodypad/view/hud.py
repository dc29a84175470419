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

    ``status`` is the pad's line (frame, time, tracking, pose), drawn at the
    bottom. Text scales with the strip's height (designed at 240 px).
    """
    w, h = size
    k = h / 240.0
    img = np.full((h, w, 3), 32, np.uint8)
    ov = overlay or Overlay()
    left_w = int(w * 0.62)
    if ov.title:
        _text(img, ov.title, (int(16 * k), int(32 * k)), 0.8 * k, (255, 255, 255), max(1, round(2 * k)))
    x = int(16 * k)
    for s in ov.stats:
        _text(img, s, (x, int(64 * k)), 0.6 * k, (230, 230, 230), 1)
        x += cv2.getTextSize(s, cv2.FONT_HERSHEY_SIMPLEX, 0.6 * k, 1)[0][0] + int(28 * k)
    if ov.big:
        thick = max(1, round(3 * k))
        scale = 1.9 * k
        while scale > 0.4 and cv2.getTextSize(ov.big, cv2.FONT_HERSHEY_DUPLEX, scale, thick)[0][0] > left_w - 32 * k:
            scale -= 0.05
        (tw, th), _ = cv2.getTextSize(ov.big, cv2.FONT_HERSHEY_DUPLEX, scale, thick)
        org = (int(16 * k + (left_w - 32 * k - tw) / 2), int(128 * k + th / 2))
        cv2.putText(img, ov.big, org, cv2.FONT_HERSHEY_DUPLEX, scale, ov.accent, thick, cv2.LINE_AA)
    if ov.timer is not None:
        frac = float(np.clip(ov.timer, 0.0, 1.0))
        y0, y1 = int(h - 58 * k), int(h - 42 * k)
        x0, x1 = int(16 * k), int(left_w - 16 * k)
        cv2.rectangle(img, (x0, y0), (x1, y1), (80, 80, 80), 1)
        colour = (60, 200, 60) if frac > 0.5 else (40, 200, 230) if frac > 0.25 else (50, 50, 230)
        cv2.rectangle(img, (x0 + 1, y0 + 1), (x0 + 1 + int((x1 - x0 - 2) * frac), y1 - 1), colour, -1)
    # the event log on the right, newest at the bottom
    cv2.line(img, (left_w, 8), (left_w, h - 8), (70, 70, 70), 1)
    _text(img, "events", (left_w + int(12 * k), int(24 * k)), 0.5 * k, (160, 160, 160), 1)
    step = max(8, int(20 * k))
    lines = list(ov.log)[-max(1, (h - int(40 * k)) // step):]
    for i, s in enumerate(lines):
        age = len(lines) - 1 - i
        grey = int(255 - min(age, 8) * 18)
        _text(img, s[:48], (left_w + int(12 * k), int(46 * k) + step * i), 0.5 * k, (grey, grey, grey), 1)
    line = status or ov.status
    if line:
        _text(img, line, (int(16 * k), int(h - 14 * k)), 0.5 * k, (170, 170, 170), 1)
    return img
