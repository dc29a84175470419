"""Checkerboards: their 3D corner layout and their detection in images.

A board is named by its **inner** corner counts ``COLSxROWS`` (``4x7``) and
its square size in metres. Its own frame: the first detected corner at the
origin, x along the first count (``cols``), y along the second, z = x × y.

Detection (:func:`detect_corners`) is OpenCV's classic detector (on a copy
reduced to ~1000 px for large images, then on the full image if that fails)
with sub-pixel refinement on the full image, falling back to the
sector-based detector when the classic one fails, followed by a canonical
ordering so that **every camera numbers the corners the same way**:

1. handedness: the board's z axis points towards the camera (the printed
   side faces the viewer), so a floor board's z is up for cameras above it;
2. the 180° ambiguity: the square between corners 0, 1, cols, cols + 1 is a
   dark one. This needs one even and one odd count (``4x7``): such a board
   looks different when turned round. With two even or two odd counts the
   ordering is ambiguous between cameras and a floor board cannot define a
   world frame (:func:`ordering_is_unique` says which boards are fine).
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass

import cv2
import numpy as np

from bodypad.errors import BodypadInputError

__all__ = ["Board", "parse_board", "detect_corners", "ordering_is_unique", "to_gray"]

log = logging.getLogger(__name__)

_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 40, 1e-3)
_SB_MAX_SIDE = 1000


@dataclass(frozen=True)
class Board:
    """A planar checkerboard: ``cols`` × ``rows`` inner corners, ``square`` metres apart."""

    cols: int
    rows: int
    square: float

    def __post_init__(self) -> None:
        if self.cols < 2 or self.rows < 2:
            raise BodypadInputError("a board needs at least 2×2 inner corners", field="board",
                                    expected="COLSxROWS with both ≥ 2", got=f"{self.cols}x{self.rows}")
        if not (np.isfinite(self.square) and self.square > 0):
            raise BodypadInputError("the square size must be a positive number of metres", field="square",
                                    expected="> 0 metres", got=str(self.square))

    @property
    def pattern(self) -> tuple[int, int]:
        """OpenCV's ``patternSize``: (corners per row, rows)."""
        return (self.cols, self.rows)

    @property
    def n_corners(self) -> int:
        return self.cols * self.rows

    def object_points(self) -> np.ndarray:
        """(cols·rows, 3) float64 corner positions in the board frame, metres, row-major (x fastest)."""
        j, i = np.mgrid[0 : self.rows, 0 : self.cols]
        pts = np.zeros((self.n_corners, 3))
        pts[:, 0] = i.ravel() * self.square
        pts[:, 1] = j.ravel() * self.square
        return pts


def parse_board(text: str, square: float) -> Board:
    """``"4x7"`` and a square size in metres → :class:`Board` (BodypadInputError if malformed)."""
    m = re.fullmatch(r"\s*(\d+)\s*[xX×*]\s*(\d+)\s*", text)
    if not m:
        raise BodypadInputError("cannot read the board size", field="--board",
                                expected="COLSxROWS inner corners, e.g. 4x7", got=repr(text))
    return Board(int(m.group(1)), int(m.group(2)), float(square))


def ordering_is_unique(board: Board) -> bool:
    """True when the board looks different turned by 180° (one even, one odd count, cols ≠ rows)."""
    return (board.cols + board.rows) % 2 == 1


def to_gray(image: np.ndarray) -> np.ndarray:
    """(H, W) or (H, W, 3) BGR uint8 → (H, W) uint8 grey."""
    image = np.asarray(image)
    if image.ndim == 3:
        return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    return image


def detect_corners(image: np.ndarray, board: Board, *, canonical: bool = True,
                   thorough: bool = True) -> np.ndarray | None:
    """Find the board's inner corners in one image.

    Parameters
    ----------
    image:
        (H, W) grey or (H, W, 3) BGR uint8 image.
    board:
        The board to look for.
    canonical:
        Reorder the corners to the camera-independent order described in the
        module docstring (for intrinsics alone any order would do).
    thorough:
        Try the sector-based detector when the classic one fails (about a
        second per large image); off for long streams of video frames.

    Returns
    -------
    (cols·rows, 2) float64 pixel coordinates (OpenCV convention), in the
    order of :meth:`Board.object_points`, or ``None`` if the board is not found.
    """
    gray = to_gray(image)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_FAST_CHECK
    s = min(1.0, _SB_MAX_SIDE / max(gray.shape))
    ok = False
    if s < 1.0:  # large image: the classic detector on a reduced copy (4× faster), corners refined full-size
        small = cv2.resize(gray, None, fx=s, fy=s, interpolation=cv2.INTER_AREA)
        ok, corners = cv2.findChessboardCorners(small, board.pattern, flags=flags)
        if ok:
            corners = (corners.astype(np.float64) + 0.5) / s - 0.5
    if not ok:
        ok, corners = cv2.findChessboardCorners(gray, board.pattern, flags=flags)
    if ok:
        pts = corners.reshape(-1, 2).astype(np.float32)
        half = _subpix_half_window(pts, board)
        pts = cv2.cornerSubPix(gray, pts.reshape(-1, 1, 2), (half, half), (-1, -1), _SUBPIX_CRITERIA)
        pts = pts.reshape(-1, 2).astype(np.float64)
    elif not thorough:
        return None
    else:
        # the sector-based detector, on an image at most ~1000 px across (it is slow on large ones),
        # its corners then refined on the full image
        small = cv2.resize(gray, None, fx=s, fy=s, interpolation=cv2.INTER_AREA) if s < 1.0 else gray
        ok, corners = cv2.findChessboardCornersSB(small, board.pattern,
                                                  flags=cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY)
        if not ok:
            return None
        log.debug("board found by the sector-based detector after the classic one failed")
        pts = (corners.reshape(-1, 2).astype(np.float64) + 0.5) / s - 0.5
        if s < 1.0:
            pts = _sb_full_resolution(gray, pts, board)
    return canonical_order(gray, pts, board) if canonical else pts


def _sb_full_resolution(gray: np.ndarray, approx: np.ndarray, board: Board) -> np.ndarray:
    """Corners found on a reduced image → accurate full-resolution corners.

    Runs the sector-based detector again on the full-resolution crop around
    the board (its own accurate refinement); falls back to cornerSubPix.
    """
    grid = approx.reshape(board.rows, board.cols, 2)
    spacing = float(np.median(np.linalg.norm(np.diff(grid, axis=1), axis=2)))
    lo = np.maximum(np.floor(approx.min(axis=0) - 1.5 * spacing), 0).astype(int)
    hi = np.minimum(np.ceil(approx.max(axis=0) + 1.5 * spacing), [gray.shape[1], gray.shape[0]]).astype(int)
    crop = np.ascontiguousarray(gray[lo[1] : hi[1], lo[0] : hi[0]])
    ok, corners = cv2.findChessboardCornersSB(crop, board.pattern, flags=cv2.CALIB_CB_ACCURACY)
    if ok:
        return corners.reshape(-1, 2).astype(np.float64) + lo
    pts = approx.astype(np.float32)
    half = _subpix_half_window(pts, board)
    pts = cv2.cornerSubPix(gray, pts.reshape(-1, 1, 2), (half, half), (-1, -1), _SUBPIX_CRITERIA)
    return pts.reshape(-1, 2).astype(np.float64)


def _subpix_half_window(pts: np.ndarray, board: Board) -> int:
    """Half-size of cornerSubPix's search window: a third of the smallest corner spacing, 2…11 px."""
    grid = pts.reshape(board.rows, board.cols, 2)
    d = min(np.linalg.norm(np.diff(grid, axis=1), axis=2).min(), np.linalg.norm(np.diff(grid, axis=0), axis=2).min())
    return int(np.clip(d / 3.0, 2, 11))


def canonical_order(gray: np.ndarray, pts: np.ndarray, board: Board) -> np.ndarray:
    """(N, 2) corners in any of OpenCV's orders → the canonical order (see module docstring)."""
    c, r = board.cols, board.rows
    grid = pts.reshape(r, c, 2)
    ex = grid[0, 1] - grid[0, 0]
    ey = grid[1, 0] - grid[0, 0]
    # image axes: x right, y down, z into the scene; z_board toward the camera ⇔ 2-D cross < 0
    if ex[0] * ey[1] - ex[1] * ey[0] > 0:
        grid = grid[:, ::-1]
    if ordering_is_unique(board):
        first = _square_intensity(gray, grid, 0, 0)
        nxt = _square_intensity(gray, grid, 0, 1) if c >= 3 else _square_intensity(gray, grid, 1, 0)
        if first > nxt:
            grid = grid[::-1, ::-1]
    return np.ascontiguousarray(grid.reshape(-1, 2))


def _square_intensity(gray: np.ndarray, grid: np.ndarray, j: int, i: int) -> float:
    """Mean grey level near the centre of the square whose top-left inner corner is grid[j, i]."""
    quad = np.array([grid[j, i], grid[j, i + 1], grid[j + 1, i + 1], grid[j + 1, i]])
    centre = quad.mean(axis=0)
    small = quad * 0.3 + centre * 0.7  # the middle of the square, away from its edges
    mask = np.zeros(gray.shape, np.uint8)
    cv2.fillConvexPoly(mask, np.round(small).astype(np.int32), 1)
    vals = gray[mask.astype(bool)]
    if vals.size == 0:
        x, y = np.clip(np.round(centre).astype(int), 0, [gray.shape[1] - 1, gray.shape[0] - 1])
        return float(gray[y, x])
    return float(vals.mean())
