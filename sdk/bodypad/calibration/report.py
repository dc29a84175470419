"""Reprojection reports: a text summary and a picture per camera.

The picture shows one of the camera's images, dimmed, with every detected
corner (green circle) and the calibrated model's reprojection of it (red
cross), the error drawn as a yellow line magnified ``gain`` times, so a good
calibration shows red crosses sitting in green circles and short lines.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from bodypad.calibration.extrinsics import ExtrinsicsResult
from bodypad.calibration.intrinsics import IntrinsicsResult

__all__ = ["intrinsics_text", "extrinsics_text", "draw_reprojection", "write_intrinsics_report",
           "write_extrinsics_report"]


def intrinsics_text(result: IntrinsicsResult) -> str:
    """Multi-line report: the camera, each view's status and RMS error, coverage, warnings."""
    cam = result.camera
    K = cam.K
    lines = [
        f"camera {cam.name}: {cam.size[0]}x{cam.size[1]} px",
        f"  fx {K[0, 0]:.2f}  fy {K[1, 1]:.2f}  cx {K[0, 2]:.2f}  cy {K[1, 2]:.2f} px",
        "  distortion (k1 k2 p1 p2 k3): " + " ".join(f"{d:+.5f}" for d in cam.distortions),
        f"  overall RMS reprojection error {result.rms_px:.3f} px over {len(result.used_views)} of "
        f"{len(result.views)} views; image coverage {result.coverage:.0%}",
    ]
    for v in result.views:
        err = f"{v.rms_px:.3f} px" if v.used else "-"
        lines.append(f"    {v.source}: {v.status} {err}")
    lines += [f"  warning: {w}" for w in result.warnings]
    return "\n".join(lines) + "\n"


def extrinsics_text(result: ExtrinsicsResult, *, sources: Sequence[Sequence[str]] | None = None) -> str:
    """Multi-line report: each camera's position (world, metres), RMS and per-view errors."""
    from bodypad.camera import Camera

    lines = [f"world: floor board frame (z up, metres); {'chained + bundle-adjusted' if result.chained else 'floor board seen by every camera'}"]
    for c, spec in enumerate(result.rig.cameras):
        centre = Camera.from_spec(spec).centre
        lines.append(f"camera {spec.name}: at ({centre[0]:+.3f}, {centre[1]:+.3f}, {centre[2]:+.3f}) m, "
                     f"RMS {result.rms_px[spec.name]:.3f} px")
        for (v, cc), e in sorted(result.errors.items()):
            if cc != c:
                continue
            label = sources[c][v] if sources is not None else f"view {v}"
            lines.append(f"    {label}: RMS {np.sqrt(np.mean(e ** 2)):.3f} px, max {e.max():.3f} px")
    lines += [f"warning: {w}" for w in result.warnings]
    return "\n".join(lines) + "\n"


def draw_reprojection(image: np.ndarray, detected: Sequence[np.ndarray], reprojected: Sequence[np.ndarray], *,
                      title: str = "", gain: float = 20.0, max_side: int = 1000) -> np.ndarray:
    """(H, W[, 3]) uint8 image + lists of (N, 2) detected / reprojected pixels → BGR uint8 picture.

    Scaled so that its longer side is at most ``max_side`` pixels.
    """
    img = image if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    img = (img.astype(np.float32) * 0.55).astype(np.uint8)
    s = min(1.0, max_side / max(img.shape[:2]))
    if s < 1.0:
        img = cv2.resize(img, None, fx=s, fy=s, interpolation=cv2.INTER_AREA)
    r = max(3, int(round(6 * s + 2)))
    for det, rep in zip(detected, reprojected):
        for p, q in zip(np.asarray(det) * s, np.asarray(rep) * s):
            if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
                continue
            end = p + (q - p) * gain
            cv2.line(img, _pt(p), _pt(end), (0, 230, 255), 1, cv2.LINE_AA)
            cv2.circle(img, _pt(p), r, (60, 220, 60), 1, cv2.LINE_AA)
            cv2.drawMarker(img, _pt(q), (40, 40, 255), cv2.MARKER_CROSS, r + 2, 1, cv2.LINE_AA)
    y = 22
    for line in [title, f"green o detected, red + reprojected, yellow error x{gain:g}"]:
        if line:
            cv2.putText(img, line, (8, y), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 3, cv2.LINE_AA)
            cv2.putText(img, line, (8, y), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 1, cv2.LINE_AA)
            y += 22
    return img


def _pt(p: np.ndarray) -> tuple[int, int]:
    return int(round(float(p[0]))), int(round(float(p[1])))


def write_intrinsics_report(result: IntrinsicsResult, image: np.ndarray, directory: Path) -> list[Path]:
    """Write ``<name>-intrinsics.txt`` and ``<name>-intrinsics.png`` (all used views on ``image``)."""
    directory.mkdir(parents=True, exist_ok=True)
    name = result.camera.name
    txt = directory / f"{name}-intrinsics.txt"
    txt.write_text(intrinsics_text(result), encoding="utf-8")
    used = result.used_views
    pic = draw_reprojection(image, [v.corners for v in used], [v.reprojected for v in used],
                            title=f"{name}: {len(used)} views, RMS {result.rms_px:.2f} px")
    png = directory / f"{name}-intrinsics.png"
    cv2.imwrite(str(png), pic)
    return [txt, png]


def write_extrinsics_report(result: ExtrinsicsResult, images: Sequence[np.ndarray | None], directory: Path, *,
                            sources: Sequence[Sequence[str]] | None = None) -> list[Path]:
    """Write ``extrinsics.txt`` and ``<name>-extrinsics.png`` per camera (its views on ``images[c]``)."""
    directory.mkdir(parents=True, exist_ok=True)
    txt = directory / "extrinsics.txt"
    txt.write_text(extrinsics_text(result, sources=sources), encoding="utf-8")
    out = [txt]
    for c, spec in enumerate(result.rig.cameras):
        if images[c] is None:
            continue
        keys = sorted(k for k in result.errors if k[1] == c)
        pic = draw_reprojection(images[c], [result.detected[k] for k in keys], [result.reprojected[k] for k in keys],
                                title=f"{spec.name}: RMS {result.rms_px[spec.name]:.2f} px")
        p = directory / f"{spec.name}-extrinsics.png"
        cv2.imwrite(str(p), pic)
        out.append(p)
    return out
