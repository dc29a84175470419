"""Intrinsic calibration of one camera from checkerboard views.

:func:`calibrate_intrinsics` detects the board in every image (views where
it is not found are reported, not fatal), fits OpenCV's pinhole model with
k1, k2, p1, p2, k3 distortion, drops views whose reprojection error is far
above the others' (a mis-detected board), refits, and reports per-view and
overall reprojection errors and how well the views cover the image (poor
coverage leaves the principal point and the distortion badly constrained).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from bodypad.calibration.board import Board, detect_corners
from bodypad.errors import BodypadInputError
from bodypad.models.camera import CameraSpec

__all__ = ["ViewResult", "IntrinsicsResult", "calibrate_intrinsics", "calibrate_from_corners", "coverage", "MIN_VIEWS",
           "K3_MIN_VIEWS"]

log = logging.getLogger(__name__)

MIN_VIEWS = 3
"""Fewest accepted board views a calibration is made from."""

K3_MIN_VIEWS = 12
"""Fewest board views for which k3 is fitted by default."""


@dataclass(frozen=True)
class ViewResult:
    """One image of the board: where it came from, what was found, how well it fits.

    ``corners``: (N, 2) float64 detected pixels or None; ``reprojected``: (N, 2)
    pixels of the fitted model or None; ``rms_px``: root-mean-square distance
    between them, pixels; ``status``: "used", "not found" or "rejected: …".
    """

    source: str
    status: str
    corners: np.ndarray | None = None
    reprojected: np.ndarray | None = None
    rms_px: float = float("nan")
    rvec: np.ndarray | None = None
    tvec: np.ndarray | None = None

    @property
    def used(self) -> bool:
        return self.status == "used"


@dataclass(frozen=True)
class IntrinsicsResult:
    """A calibrated camera (intrinsics only) and the evidence for it."""

    camera: CameraSpec
    views: list[ViewResult]
    rms_px: float
    coverage: float
    warnings: list[str] = field(default_factory=list)

    @property
    def used_views(self) -> list[ViewResult]:
        return [v for v in self.views if v.used]


def coverage(corners: Sequence[np.ndarray], size: tuple[int, int], *, cells: int = 4) -> float:
    """Fraction of a ``cells`` × ``cells`` grid over the image that holds at least one detected corner."""
    w, h = size
    hit = np.zeros((cells, cells), bool)
    for c in corners:
        ix = np.clip((c[:, 0] / w * cells).astype(int), 0, cells - 1)
        iy = np.clip((c[:, 1] / h * cells).astype(int), 0, cells - 1)
        hit[iy, ix] = True
    return float(hit.mean())


def calibrate_intrinsics(
    images: Sequence[np.ndarray | str | Path],
    board: Board,
    *,
    name: str = "cam_01",
    sources: Sequence[str] | None = None,
    min_views: int = MIN_VIEWS,
    outlier_factor: float = 3.0,
    outlier_floor_px: float = 1.0,
    fix_k3: bool | None = None,
) -> IntrinsicsResult:
    """Calibrate one camera's intrinsics from checkerboard images.

    Parameters
    ----------
    images:
        (H, W[, 3]) uint8 images or image paths, all the same size.
    board:
        The board shown in them.
    name:
        The camera's name in the result.
    sources:
        A label per image for the report (default: the paths, or ``image N``).
    min_views:
        Fewest views the calibration needs after rejection; fewer is a
        :class:`BodypadInputError`.
    outlier_factor, outlier_floor_px:
        A view is dropped (and the camera refitted) while its RMS error exceeds
        both ``outlier_factor`` × the median view's and ``outlier_floor_px``.
    fix_k3:
        True: fit k1, k2, p1, p2 only (k3 = 0); False: fit k3 too; None (the
        default): fit k3 only with at least :data:`K3_MIN_VIEWS` views covering
        at least 3/4 of the image — with fewer, k3 is unconstrained where the
        board never was and makes absurd distortion at the image corners (the
        Pose2Sim demo's cam03 from 7 views: 12 % at the corners with k3, 1 %
        without; the Qualisys calibration says 0.5 %).

    Returns
    -------
    IntrinsicsResult with a :class:`CameraSpec` without extrinsics.
    """
    labels = list(sources) if sources is not None else [
        str(im) if isinstance(im, (str, Path)) else f"image {i}" for i, im in enumerate(images)]
    size: tuple[int, int] | None = None
    corners: list[np.ndarray | None] = []
    for i, im in enumerate(images):
        arr = _read(im, labels[i])
        h, w = arr.shape[:2]
        if size is None:
            size = (w, h)
        elif size != (w, h):
            raise BodypadInputError("all images of one camera must have the same size", file=labels[i],
                                    expected=f"{size[0]}x{size[1]}", got=f"{w}x{h}")
        corners.append(detect_corners(arr, board))
        if corners[-1] is None:
            log.warning("%s: board %dx%d not found; view skipped", labels[i], board.cols, board.rows)
    if size is None:
        raise BodypadInputError("no images given", field="--images", expected="at least one image", got="none")
    return calibrate_from_corners(corners, size, board, name=name, sources=labels, min_views=min_views,
                                  outlier_factor=outlier_factor, outlier_floor_px=outlier_floor_px, fix_k3=fix_k3)


def calibrate_from_corners(
    corners: Sequence[np.ndarray | None],
    size: tuple[int, int],
    board: Board,
    *,
    name: str = "cam_01",
    sources: Sequence[str] | None = None,
    min_views: int = MIN_VIEWS,
    outlier_factor: float = 3.0,
    outlier_floor_px: float = 1.0,
    fix_k3: bool | None = None,
) -> IntrinsicsResult:
    """:func:`calibrate_intrinsics` from already detected corners.

    ``corners[k]``: (N, 2) float64 pixels of view k (``detect_corners``), or
    None where the board was not found; ``size`` = (w, h) of the images. For
    streams of views too large to hold in memory (videos).
    """
    labels = list(sources) if sources is not None else [f"image {i}" for i in range(len(corners))]
    views = [ViewResult(labels[i], "used" if c is not None else "not found", c) for i, c in enumerate(corners)]
    found = [(i, c) for i, c in enumerate(corners) if c is not None]
    active = [i for i, _ in found]
    by_view = dict(found)
    if fix_k3 is None:
        cov_all = coverage([c for _, c in found], size)
        fix_k3 = not (len(found) >= K3_MIN_VIEWS and cov_all >= 0.75)
        log.info("camera %r: %s k3 (%d views, coverage %.0f%%)", name, "fixing" if fix_k3 else "fitting",
                 len(found), 100 * cov_all)
    flags = cv2.CALIB_FIX_K3 if fix_k3 else 0
    obj = board.object_points().astype(np.float32)
    rejected: dict[int, str] = {}
    while True:
        if len(active) < min_views:
            raise BodypadInputError(
                f"too few usable board views for camera {name!r}", field="--images",
                expected=f"at least {min_views} views with the whole {board.cols}x{board.rows} board",
                got=f"{len(active)} of {len(views)}")
        rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(
            [obj] * len(active), [by_view[i].astype(np.float32).reshape(-1, 1, 2) for i in active],
            size, None, None, flags=flags)
        per_view = []
        for k, i in enumerate(active):
            proj, _ = cv2.projectPoints(obj.astype(np.float64), rvecs[k], tvecs[k], K, dist)
            per_view.append(float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - by_view[i]) ** 2, axis=1)))))
        worst = int(np.argmax(per_view))
        median = float(np.median(per_view))
        if (per_view[worst] > max(outlier_factor * median, outlier_floor_px) and len(active) > min_views):
            i = active.pop(worst)
            rejected[i] = f"rejected: {per_view[worst]:.2f} px RMS (median {median:.2f} px)"
            log.warning("%s: %s; refitting without it", labels[i], rejected[i])
            continue
        break

    out_views = []
    fit = {i: k for k, i in enumerate(active)}
    for i, v in enumerate(views):
        if i in fit:
            k = fit[i]
            proj, _ = cv2.projectPoints(obj.astype(np.float64), rvecs[k], tvecs[k], K, dist)
            out_views.append(ViewResult(v.source, "used", v.corners, proj.reshape(-1, 2), per_view[k],
                                        rvecs[k].ravel(), tvecs[k].ravel()))
        elif i in rejected:
            out_views.append(ViewResult(v.source, rejected[i], v.corners))
        else:
            out_views.append(v)

    cov = coverage([by_view[i] for i in active], size)
    warnings = []
    if cov < 0.5:
        msg = (f"camera {name!r}: the board covered only {cov:.0%} of the image; the principal point and "
               "distortion are badly constrained — add views with the board near the edges and corners")
        log.warning(msg)
        warnings.append(msg)
    spec = CameraSpec(name=name, size=size, matrix=K.tolist(), distortions=np.asarray(dist).ravel()[:5].tolist())
    return IntrinsicsResult(camera=spec, views=out_views, rms_px=float(rms), coverage=cov, warnings=warnings)


def _read(im: np.ndarray | str | Path, label: str) -> np.ndarray:
    if isinstance(im, (str, Path)):
        arr = cv2.imread(str(im), cv2.IMREAD_GRAYSCALE)
        if arr is None:
            raise BodypadInputError("cannot read the image", file=str(im), expected="an image file OpenCV reads",
                                    got="unreadable or missing file")
        return arr
    arr = np.asarray(im)
    if arr.dtype != np.uint8 or arr.ndim not in (2, 3):
        raise BodypadInputError("an image must be (H, W) or (H, W, 3) uint8", field=label,
                                expected="uint8 (H, W[, 3])", got=f"{arr.dtype} {arr.shape}")
    return arr
