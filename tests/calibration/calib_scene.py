"""Test helpers: render checkerboard views through known cameras (bodypad.camera).

The renderer is exact for any OpenCV distortion: every pixel's ray
(``Camera.rays``, i.e. undistortion) is intersected with the board plane and
coloured by the square it hits, at 2× supersampling, then blurred a little
and given Gaussian noise.
"""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np

from bodypad.calibration.board import Board
from bodypad.camera import Camera, look_at

BACKGROUND = 110


def make_camera(name: str, *, eye, target, f: float = 600.0, size=(640, 480), dist=(0.0, 0.0, 0.0, 0.0, 0.0),
                pp=None) -> Camera:
    w, h = size
    cx, cy = pp if pp is not None else ((w - 1) / 2.0, (h - 1) / 2.0)
    K = np.array([[f, 0, cx], [0, f * 1.001, cy], [0, 0, 1]])
    R, t = look_at(np.asarray(eye, float), np.asarray(target, float))
    return Camera.from_parts(name=name, size=size, K=K, dist=np.asarray(dist, float), R=R, t=t)


@lru_cache(maxsize=32)
def _normalised_grid(size: tuple[int, int], K_bytes: bytes, dist_bytes: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Ideal normalised coordinates (x, y) of every 2× supersample of a (w, h) image, each (2h, 2w) float64.

    Undistortion (10 fixed-point steps, converged for mild lenses) runs on the
    pixel grid only; the supersamples at ±¼ px are interpolated bilinearly
    (the distortion is smooth), which is 4× cheaper.
    """
    w, h = size
    K = np.frombuffer(K_bytes).reshape(3, 3)
    dist = np.frombuffer(dist_bytes)
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    uv = np.stack([xs.ravel(), ys.ravel()], axis=1)
    if np.any(dist != 0):
        xy = cv2.undistortPoints(uv.reshape(-1, 1, 2), K, dist, None, None,
                                 criteria=(cv2.TERM_CRITERIA_COUNT, 10, 0.0)).reshape(-1, 2)
    else:
        xy = (uv - K[:2, 2]) @ np.linalg.inv(K[:2, :2]).T
    x, y = (np.ascontiguousarray(xy[:, k].reshape(h, w)) for k in range(2))
    # cv2.resize ×2 (linear) samples source pixel (i + ½)/2 − ½: exactly the supersample positions
    return (cv2.resize(x, (2 * w, 2 * h), interpolation=cv2.INTER_LINEAR),
            cv2.resize(y, (2 * w, 2 * h), interpolation=cv2.INTER_LINEAR))


def _rays(cam: Camera):
    """Camera centre and world ray directions (three (4hw,) columns, not normalised) of every supersample."""
    x, y = _normalised_grid(tuple(cam.size), np.ascontiguousarray(cam.K, np.float64).tobytes(),
                            np.ascontiguousarray(cam.dist, np.float64).tobytes())
    x, y = x.ravel(), y.ravel()
    R = cam.R  # d = Rᵀ·(x, y, 1), as columns (fast, no matmul)
    return cam.centre, tuple(x * R[0, k] + y * R[1, k] + R[2, k] for k in range(3))


def render_board(cam: Camera, board: Board, R_bw: np.ndarray, t_bw: np.ndarray, *, rng: np.random.Generator,
                 noise: float = 2.0, blur: float = 0.6) -> np.ndarray:
    """(H, W) uint8 image of ``board`` posed board → world by (R_bw, t_bw), seen by ``cam``.

    Board layout: (cols + 1) × (rows + 1) squares around the inner corners plus
    a white margin of one square; the square between inner corners 0, 1,
    cols, cols + 1 is dark (the canonical order's convention).
    """
    o, d = _rays(cam)
    w, h = cam.size
    q = board.square
    # only the pixels near the board: the bounding box of its projected outline
    e = np.linspace(0.0, 1.0, 40)
    x0, x1, y0, y1 = -2 * q, (board.cols + 1) * q, -2 * q, (board.rows + 1) * q
    outline = np.concatenate([np.stack([x0 + (x1 - x0) * e, np.full_like(e, y), np.zeros_like(e)], 1) for y in (y0, y1)]
                             + [np.stack([np.full_like(e, x), y0 + (y1 - y0) * e, np.zeros_like(e)], 1) for x in (x0, x1)])
    uv = cam.project(outline @ R_bw.T + t_bw)
    val = np.full((h * 2, w * 2), float(BACKGROUND))
    if np.all(np.isfinite(uv)):
        lo = np.clip(np.floor(uv.min(axis=0) * 2) - 4, 0, [w * 2, h * 2]).astype(int)
        hi = np.clip(np.ceil(uv.max(axis=0) * 2) + 4, 0, [w * 2, h * 2]).astype(int)
        if np.all(hi > lo):
            rows = np.arange(lo[1], hi[1])
            idx = (rows[:, None] * (w * 2) + np.arange(lo[0], hi[0])[None, :]).ravel()
            ob = R_bw.T @ (o - t_bw)
            dx, dy, dz = (d[k][idx] for k in range(3))
            db = [dx * R_bw[0, k] + dy * R_bw[1, k] + dz * R_bw[2, k] for k in range(3)]  # Rᵀ·d
            with np.errstate(divide="ignore", invalid="ignore"):
                s = -ob[2] / db[2]
            gx = (ob[0] + s * db[0]) / q
            gy = (ob[1] + s * db[1]) / q
            inside = (s > 0) & (gx >= -2) & (gx < board.cols + 1) & (gy >= -2) & (gy < board.rows + 1)
            squares = (gx >= -1) & (gx < board.cols) & (gy >= -1) & (gy < board.rows)
            dark = (np.floor(gx).astype(np.int64) + np.floor(gy).astype(np.int64)) % 2 == 0
            sub = np.full(len(idx), float(BACKGROUND))
            sub[inside] = 235.0
            sub[inside & squares & dark] = 25.0
            val[lo[1] : hi[1], lo[0] : hi[0]] = sub.reshape(len(rows), hi[0] - lo[0])
    img = val
    img = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)
    if blur > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur)
    img = img + rng.normal(0.0, noise, img.shape)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def rot(axis, deg: float) -> np.ndarray:
    r, _ = cv2.Rodrigues(np.asarray(axis, float) / np.linalg.norm(axis) * np.radians(deg))
    return r


def rotation_angle_deg(Ra: np.ndarray, Rb: np.ndarray) -> float:
    c = (np.trace(Ra.T @ Rb) - 1) / 2
    return float(np.degrees(np.arccos(np.clip(c, -1, 1))))


def intrinsics_poses(cam: Camera, board: Board, n: int, rng: np.random.Generator):
    """``n`` varied board poses (board → world) in front of ``cam`` whose whole board stays in the image."""
    Rc, tc = cam.R, cam.t
    out = []
    centre_b = np.array([(board.cols - 1) * board.square / 2, (board.rows - 1) * board.square / 2, 0])
    tries = 0
    while len(out) < n and tries < 2000:
        tries += 1
        depth = rng.uniform(0.45, 0.9)
        u = rng.uniform(0.15, 0.85) * cam.size[0]
        v = rng.uniform(0.15, 0.85) * cam.size[1]
        xy = np.linalg.solve(cam.K, [u, v, 1.0])
        pc = xy * depth
        # board facing the camera (board z toward camera = −z_cam), tilted up to 45°
        base = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])  # board→cam with z_board = −z_cam
        tilt = rot(rng.normal(size=3), rng.uniform(10, 45)) @ rot([0, 0, 1], rng.uniform(-30, 30))
        R_bc = tilt @ base
        t_bc = pc - R_bc @ centre_b
        # board → world = (cam → world)·(board → cam)
        R_bw = Rc.T @ R_bc
        t_bw = Rc.T @ (t_bc - tc)
        corners = cam.project(board.object_points() @ R_bw.T + t_bw)
        margin = 12
        if np.all(np.isfinite(corners)) and np.all((corners > margin) & (corners < np.array(cam.size) - margin)):
            out.append((R_bw, t_bw))
    return out


# --- a ring of cameras around a floor board --------------------------------------------------
# the floor board in the renderer's world (tests' truth): turned 30° about z, its first corner at (-0.4, 0.3, 0)
R_FLOOR = rot([0, 0, 1], 30)
T_FLOOR = np.array([-0.4, 0.3, 0.0])


def ring_cameras(n=4, radius=3.0):
    cams = []
    for k in range(n):
        a = np.radians(40 + 360 / n * k + 7 * k)
        cams.append(make_camera(f"cam_{k + 1:02d}", eye=[radius * np.cos(a), radius * np.sin(a), 1.9 + 0.15 * k],
                                target=[0, 0, 0.4], f=620.0, dist=(-0.08, 0.01, 0.0, 0.0, 0.0)))
    return cams


def intrinsics_only(cams):
    return [c.to_spec().model_copy(update={"rotation": None, "translation": None}) for c in cams]


def expected_in_board_world(cam: Camera):
    """The true camera centre and world → camera rotation, expressed in the floor board's frame."""
    centre = R_FLOOR.T @ (cam.centre - T_FLOOR)
    return centre, cam.R @ R_FLOOR


def check_pose(found: Camera, truth: Camera):
    centre, R = expected_in_board_world(truth)
    dist_m = float(np.linalg.norm(found.centre - centre))
    angle = rotation_angle_deg(found.R, R)
    assert dist_m < 0.01, f"{found.name}: position off by {dist_m * 100:.2f} cm"
    assert angle < 0.2, f"{found.name}: rotation off by {angle:.3f}°"
    return dist_m, angle


