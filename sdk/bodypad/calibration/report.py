"""Reprojection reports: a text summary and a picture per camera.

The picture shows each board view the camera used, dimmed, with every
detected corner (green circle) and the calibrated model's reprojection of it
(red cross), the error drawn as a yellow line magnified ``gain`` times, and a
residual plot of all corners' errors in pixels: a good calibration shows
crosses in circles, short lines and a tight blob well inside the 0.5 px ring.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from bodypad.calibration.extrinsics import ExtrinsicsResult
from bodypad.calibration.intrinsics import IntrinsicsResult

__all__ = ["intrinsics_text", "extrinsics_text", "reprojection_picture", "thumbnail", "write_intrinsics_report",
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


def reprojection_picture(images: Sequence[np.ndarray | None], detected: Sequence[np.ndarray],
                         reprojected: Sequence[np.ndarray], *, title: str = "", info: Sequence[str] = (),
                         gain: float = 40.0, tile_height: int = 420,
                         axes: Sequence[np.ndarray | None] | None = None,
                         labels: Sequence[str] | None = None,
                         size: tuple[int, int] | None = None) -> np.ndarray:
    """One picture per camera: a tile per view plus a residual plot → (H, W, 3) BGR uint8.

    ``images[k]`` (H, W[, 3]) uint8 (or None: a blank tile) is view ``k``, with
    ``detected[k]`` / ``reprojected[k]`` (N, 2) pixels. Tiles show detected
    corners (green circles), reprojections (red crosses) and each error as a
    yellow line ``gain`` times as long; the residual plot shows every corner's
    error vector (reprojected − detected) in pixels, rings at 0.25, 0.5, 1 px.
    ``axes[k]``, if given, is (4, 2) pixels of the world origin and the tips of
    its x, y, z axes, drawn as red, green and blue arrows on tile ``k``.
    ``labels[k]`` is written on tile ``k``; a view whose ``reprojected[k]`` is
    None (rejected) shows its detected corners only, framed in red.
    ``size`` = (w, h) of the camera's images, when ``images`` are reduced copies
    (the pixel coordinates refer to full-size images).
    """
    axes = list(axes) if axes is not None else [None] * len(images)
    labels = list(labels) if labels is not None else [""] * len(images)
    tiles = [_tile(im, det, rep, gain, tile_height, ax, lab, size)
             for im, det, rep, ax, lab in zip(images, detected, reprojected, axes, labels)]
    panel = _residual_panel([r - d for d, r in zip(detected, reprojected) if r is not None], tile_height)
    tiles.append(panel)
    per_row = max(1, min(len(tiles), int(np.ceil(np.sqrt(len(tiles) * 2.0)))))
    rows = []
    for i in range(0, len(tiles), per_row):
        row = tiles[i : i + per_row]
        rows.append(np.hstack(row))
    body = np.vstack([_pad_width(r, max(x.shape[1] for x in rows)) for r in rows])
    header = np.full((26 + 22 * (len(info) + 1), body.shape[1], 3), 255, np.uint8)
    lines = [title, *info, f"green o detected, red + reprojected, yellow = error x{gain:g}"]
    for k, line in enumerate(lines):
        cv2.putText(header, line, (8, 22 + 22 * k), cv2.FONT_HERSHEY_SIMPLEX, 0.55 if k else 0.65, (20, 20, 20),
                    2 if k == 0 else 1, cv2.LINE_AA)
    return np.vstack([header, body])


def thumbnail(image: np.ndarray, height: int = 420) -> np.ndarray:
    """A reduced copy of ``image`` for the reports (keeps memory small with many large views)."""
    if image.shape[0] <= height:
        return image
    s = height / image.shape[0]
    return cv2.resize(image, (max(1, int(round(image.shape[1] * s))), height), interpolation=cv2.INTER_AREA)


def _pad_width(img: np.ndarray, w: int) -> np.ndarray:
    if img.shape[1] >= w:
        return img
    return np.hstack([img, np.full((img.shape[0], w - img.shape[1], 3), 255, np.uint8)])


def _tile(image: np.ndarray | None, det: np.ndarray, rep: np.ndarray | None, gain: float, th: int,
          axes: np.ndarray | None = None, label: str = "", size: tuple[int, int] | None = None) -> np.ndarray:
    if image is None:
        w = th * 3 // 4 if size is None else max(1, int(round(size[0] * th / size[1])))
        return np.full((th, w, 3), 40, np.uint8)
    img = image if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    full_w, full_h = size if size is not None else (img.shape[1], img.shape[0])
    s = th / full_h
    img = cv2.resize(img, (max(1, int(round(full_w * s))), th), interpolation=cv2.INTER_AREA)
    img = (img.astype(np.float32) * 0.5).astype(np.uint8)
    if rep is None:
        for p in np.asarray(det) * s:
            cv2.circle(img, _pt(p), 4, (60, 220, 60), 1, cv2.LINE_AA)
        cv2.rectangle(img, (1, 1), (img.shape[1] - 2, img.shape[0] - 2), (40, 40, 255), 3)
    for p, q in zip(np.asarray(det) * s, np.asarray(rep) * s) if rep is not None else ():
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
            continue
        cv2.line(img, _pt(p), _pt(p + (q - p) * gain), (0, 230, 255), 1, cv2.LINE_AA)
        cv2.circle(img, _pt(p), 4, (60, 220, 60), 1, cv2.LINE_AA)
        cv2.drawMarker(img, _pt(q), (60, 60, 255), cv2.MARKER_CROSS, 6, 1, cv2.LINE_AA)
    if axes is not None and np.all(np.isfinite(axes)):
        o = np.asarray(axes[0]) * s
        for tip, colour, name in zip(np.asarray(axes[1:]) * s, ((40, 40, 255), (40, 200, 40), (255, 120, 40)), "xyz"):
            cv2.arrowedLine(img, _pt(o), _pt(tip), colour, 2, cv2.LINE_AA, tipLength=0.15)
            cv2.putText(img, name, _pt(tip + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv2.LINE_AA)
    for k, line in enumerate(label.split("\n") if label else []):
        y = img.shape[0] - 10 - 18 * (len(label.split("\n")) - 1 - k)
        cv2.putText(img, line, (6, y), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(img, line, (6, y), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return img


def _residual_panel(residuals: Sequence[np.ndarray], size: int) -> np.ndarray:
    img = np.full((size, size, 3), 255, np.uint8)
    c = size // 2
    all_r = np.concatenate([np.asarray(r) for r in residuals]) if residuals else np.zeros((0, 2))
    extent = max(1.0, float(np.nanmax(np.abs(all_r))) * 1.1) if all_r.size else 1.0
    scale = (size / 2 - 20) / extent
    for ring in (0.25, 0.5, 1.0, 2.0, 4.0):
        if ring <= extent:
            cv2.circle(img, (c, c), int(ring * scale), (200, 200, 200), 1, cv2.LINE_AA)
            cv2.putText(img, f"{ring:g} px", (c + int(ring * scale * 0.71) + 2, c - int(ring * scale * 0.71)),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.4, (120, 120, 120), 1, cv2.LINE_AA)
    cv2.line(img, (c, 10), (c, size - 10), (220, 220, 220), 1)
    cv2.line(img, (10, c), (size - 10, c), (220, 220, 220), 1)
    colours = [(200, 80, 30), (30, 140, 30), (30, 30, 200), (160, 30, 160), (30, 160, 190), (120, 120, 0),
               (0, 90, 200), (90, 0, 90)]
    for k, r in enumerate(residuals):
        for d in np.asarray(r):
            if np.all(np.isfinite(d)):
                cv2.circle(img, (int(c + d[0] * scale), int(c + d[1] * scale)), 2, colours[k % len(colours)], -1,
                           cv2.LINE_AA)
    cv2.putText(img, "residuals (reprojected - detected), px", (8, size - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.42,
                (60, 60, 60), 1, cv2.LINE_AA)
    return img


def _pt(p: np.ndarray) -> tuple[int, int]:
    return int(round(float(p[0]))), int(round(float(p[1])))


def write_intrinsics_report(result: IntrinsicsResult, images: Sequence[np.ndarray | None],
                            directory: Path) -> list[Path]:
    """Write ``<name>-intrinsics.txt`` and ``<name>-intrinsics.png``.

    ``images[k]`` is ``result.views[k]``'s image, or a reduced copy of it (see :func:`thumbnail`).
    """
    directory.mkdir(parents=True, exist_ok=True)
    cam = result.camera
    txt = directory / f"{cam.name}-intrinsics.txt"
    txt.write_text(intrinsics_text(result), encoding="utf-8")
    shown = [k for k, v in enumerate(result.views) if v.corners is not None and images[k] is not None]
    used = [k for k, v in enumerate(result.views) if v.used]
    K = cam.K
    pic = reprojection_picture(
        [images[k] for k in shown], [result.views[k].corners for k in shown],
        [result.views[k].reprojected for k in shown],
        labels=[_view_label(result.views[k]) for k in shown], size=cam.size,
        title=f"{cam.name}: intrinsics from {len(used)} of {len(result.views)} views, RMS {result.rms_px:.3f} px",
        info=[f"fx {K[0, 0]:.1f}  fy {K[1, 1]:.1f}  cx {K[0, 2]:.1f}  cy {K[1, 2]:.1f} px; "
              f"k1 {cam.distortions[0]:+.4f} k2 {cam.distortions[1]:+.4f}; coverage {result.coverage:.0%}"])
    png = directory / f"{cam.name}-intrinsics.png"
    cv2.imwrite(str(png), pic)
    return [txt, png]


def _view_label(v) -> str:
    name = Path(v.source).name
    return f"{name}: {v.rms_px:.2f} px" if v.used else f"{name}\n{v.status}"


def write_extrinsics_report(result: ExtrinsicsResult, images: Sequence[Sequence[np.ndarray | None]],
                            directory: Path, *, sources: Sequence[Sequence[str]] | None = None,
                            axis_m: float = 0.5) -> list[Path]:
    """Write ``extrinsics.txt`` and ``<name>-extrinsics.png`` per camera.

    ``images[c][v]`` is camera c's view v, or a reduced copy of it (see :func:`thumbnail`).

    The pictures show the world axes (``axis_m`` metres long) from the origin.
    """
    from bodypad.camera import Camera

    directory.mkdir(parents=True, exist_ok=True)
    txt = directory / "extrinsics.txt"
    txt.write_text(extrinsics_text(result, sources=sources), encoding="utf-8")
    out = [txt]
    for c, spec in enumerate(result.rig.cameras):
        keys = sorted(k for k in result.errors if k[1] == c)
        if not keys:
            continue
        cam = Camera.from_spec(spec)
        centre = cam.centre
        axes_px = cam.project(np.array([[0, 0, 0], [axis_m, 0, 0], [0, axis_m, 0], [0, 0, axis_m]], float))
        n = len(keys)
        pic = reprojection_picture(
            [images[c][v] for v, _ in keys], [result.detected[k] for k in keys], [result.reprojected[k] for k in keys],
            labels=[(Path(sources[c][v]).name if sources is not None else f"view {v}") +
                    f": {np.sqrt(np.mean(result.errors[(v, c)] ** 2)):.2f} px" for v, _ in keys],
            title=f"{spec.name}: extrinsics, {n} view{'s' if n != 1 else ''}, RMS {result.rms_px[spec.name]:.3f} px",
            info=[f"camera at ({centre[0]:+.3f}, {centre[1]:+.3f}, {centre[2]:+.3f}) m; world = floor board, "
                  f"arrows: x red, y green, z blue, {axis_m:g} m"],
            axes=[axes_px] * n, size=spec.size)
        p = directory / f"{spec.name}-extrinsics.png"
        cv2.imwrite(str(p), pic)
        out.append(p)
    return out
