"""Draw docs/images/pose-thresholds.png: each pose value's region, from the InterpretConfig defaults.

Run: ``python docs/pose_pictures.py`` (needs only numpy and OpenCV).
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from bodypad.models.config.interpret import InterpretConfig

W, H = 420, 440
COL = {"up": (90, 180, 60), "side": (40, 150, 240), "down": (200, 120, 60), "forward": (60, 60, 220),
       "band": (200, 200, 200), "ink": (30, 30, 30)}


def sector(img, centre, r, a0, a1, colour, alpha=0.45):
    """Fill the sector between screen angles a0..a1 (degrees, 0 = right, counter-clockwise, y up)."""
    over = img.copy()
    pts = [centre] + [(int(centre[0] + r * math.cos(math.radians(a))), int(centre[1] - r * math.sin(math.radians(a))))
                      for a in np.linspace(a0, a1, 40)]
    cv2.fillPoly(over, [np.array(pts, np.int32)], colour)
    cv2.addWeighted(over, alpha, img, 1 - alpha, 0, dst=img)


def ray(img, centre, r, a, colour=COL["ink"], th=1):
    p = (int(centre[0] + r * math.cos(math.radians(a))), int(centre[1] - r * math.sin(math.radians(a))))
    cv2.line(img, centre, p, colour, th, cv2.LINE_AA)
    return p


def text(img, s, p, scale=0.5, colour=COL["ink"], th=1):
    cv2.putText(img, s, p, cv2.FONT_HERSHEY_SIMPLEX, scale, colour, th, cv2.LINE_AA)


def panel(title: str, width: int = W) -> np.ndarray:
    img = np.full((H, width, 3), 255, np.uint8)
    text(img, title, (12, 26), 0.6, th=2)
    return img


def body_front(img, cx, top):
    """A front-view stick figure; returns the left shoulder (screen right) and hip points."""
    neck, pelvis = (cx, top + 60), (cx, top + 200)
    cv2.circle(img, (cx, top + 30), 22, COL["ink"], 2, cv2.LINE_AA)
    cv2.line(img, neck, pelvis, COL["ink"], 3, cv2.LINE_AA)
    sh_r, sh_l = (cx - 40, top + 70), (cx + 40, top + 70)
    cv2.line(img, sh_r, sh_l, COL["ink"], 3, cv2.LINE_AA)
    hip_r, hip_l = (cx - 22, top + 200), (cx + 22, top + 200)
    cv2.line(img, hip_r, hip_l, COL["ink"], 3, cv2.LINE_AA)
    return sh_l, sh_r, hip_l, hip_r


def arms(c: InterpretConfig) -> np.ndarray:
    img = panel("arms (front view, trunk frame)", 500)
    sh_l, sh_r, hip_l, hip_r = body_front(img, 80, 100)
    for hip in (hip_l, hip_r):
        cv2.line(img, hip, (hip[0], hip[1] + 130), COL["ink"], 3, cv2.LINE_AA)
    r, m = 150, c.hysteresis_deg
    sector(img, sh_l, r, c.arm_up_deg, 90, COL["up"])
    sector(img, sh_l, r, c.arm_side_deg, c.arm_up_deg, COL["side"])
    sector(img, sh_l, r, -90, c.arm_side_deg, COL["down"])
    for a in (c.arm_up_deg, c.arm_side_deg):
        sector(img, sh_l, r, a - m, a + m, COL["band"], 0.5)
        ray(img, sh_l, r, a)
    text(img, f"up: > {c.arm_up_deg:+.0f} deg", (290, 90), colour=COL["up"], th=2)
    text(img, f"side: {c.arm_side_deg:+.0f}..{c.arm_up_deg:+.0f} deg", (290, 175), colour=COL["side"], th=2)
    text(img, f"  and within {c.arm_side_azimuth_deg:.0f} deg", (290, 195), 0.42)
    text(img, "  of straight out sideways", (290, 211), 0.42)
    text(img, "down: otherwise", (290, 300), colour=COL["down"], th=2)
    text(img, f"  or < {c.arm_down_gravity_deg:+.0f} deg vs gravity", (290, 320), 0.42)
    text(img, f"grey: hysteresis +-{m:.0f} deg", (160, H - 14), 0.45)
    text(img, "elevation of shoulder->hand above the trunk's horizontal", (12, 50), 0.42)
    return img


def legs(c: InterpretConfig) -> np.ndarray:
    img = panel("legs (gravity frame, body's facing)")
    m = c.hysteresis_deg
    # side view (facing right): knee raised forward
    hip = (110, 190)
    cv2.circle(img, (110, 70), 18, COL["ink"], 2, cv2.LINE_AA)
    cv2.line(img, (110, 90), hip, COL["ink"], 3, cv2.LINE_AA)
    sector(img, hip, 150, -90 + c.leg_up_deg, 60, COL["up"])
    sector(img, hip, 150, -130, -90 + c.leg_up_deg, COL["down"])
    sector(img, hip, 150, -90 + c.leg_up_deg - m, -90 + c.leg_up_deg + m, COL["band"], 0.5)
    ray(img, hip, 150, -90 + c.leg_up_deg)
    ray(img, hip, 150, -90, COL["ink"], 3)
    text(img, "side view ->", (20, 380), 0.45)
    text(img, f"up: thigh > {c.leg_up_deg:.0f} deg forward", (20, 405), colour=COL["up"], th=2)
    # front view: leg swung out sideways
    hip2 = (320, 190)
    cv2.circle(img, (320, 70), 18, COL["ink"], 2, cv2.LINE_AA)
    cv2.line(img, (320, 90), hip2, COL["ink"], 3, cv2.LINE_AA)
    sector(img, hip2, 120, -90 + c.leg_side_deg, 10, COL["side"])
    sector(img, hip2, 120, -90, -90 + c.leg_side_deg, COL["down"])
    sector(img, hip2, 120, -90 + c.leg_side_deg - m, -90 + c.leg_side_deg + m, COL["band"], 0.5)
    ray(img, hip2, 120, -90 + c.leg_side_deg)
    ray(img, hip2, 120, -90, COL["ink"], 3)
    text(img, "front view", (290, 300), 0.45)
    text(img, f"side: > {c.leg_side_deg:.0f} deg out", (230, 355), colour=COL["side"], th=2)
    text(img, "down: otherwise (standing on it)", (20, 430), colour=COL["down"], th=2)
    return img


def torso(c: InterpretConfig) -> np.ndarray:
    img = panel("torso (side view, facing right)")
    m = c.hysteresis_deg
    pelvis = (170, 260)
    sector(img, pelvis, 190, 90 - c.torso_forward_deg, 90 + 30, COL["up"])
    sector(img, pelvis, 190, -10, 90 - c.torso_forward_deg, COL["forward"])
    sector(img, pelvis, 190, 90 - c.torso_forward_deg - m, 90 - c.torso_forward_deg + m, COL["band"], 0.5)
    ray(img, pelvis, 190, 90 - c.torso_forward_deg)
    neck = ray(img, pelvis, 150, 90 - 60, COL["ink"], 3)  # a bow
    cv2.circle(img, (neck[0] + 22, neck[1] + 6), 18, COL["ink"], 2, cv2.LINE_AA)
    cv2.line(img, pelvis, (pelvis[0], pelvis[1] + 160), COL["ink"], 3, cv2.LINE_AA)
    text(img, f"forward: spine leans > {c.torso_forward_deg:.0f} deg", (20, 70), colour=COL["forward"], th=2)
    text(img, "forward of vertical (pelvis->neck)", (20, 92), 0.45)
    text(img, "up: otherwise", (20, 118), colour=COL["up"], th=2)
    return img


def main() -> Path:
    c = InterpretConfig()
    img = np.hstack([arms(c), legs(c), torso(c)])
    out = Path(__file__).resolve().parent / "images" / "pose-thresholds.png"
    cv2.imwrite(str(out), img)
    return out


if __name__ == "__main__":
    print(main())
