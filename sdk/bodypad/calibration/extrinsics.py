"""Extrinsic calibration: where the cameras are, in a world defined by a floor board.

The world frame (CONVENTIONS §1) is the frame of one board view, the
**floor view**: a board lying on the floor, its first corner at the origin,
world x along the board's first count, z up (towards the cameras, see
:mod:`bodypad.calibration.board`), floor z = 0, metres.

Every camera needs its intrinsics. Observations are given per board view:
``views[v][c]`` is the (N, 2) corner array camera ``c`` saw in view ``v``
(missing or ``None`` when it did not see that view). When every camera sees
the floor view that alone fixes the rig; otherwise cameras are **chained**:
camera → shared view → camera, outward from the floor view, and then all
camera poses and board poses are refined jointly by **bundle adjustment**
(``scipy.optimize.least_squares`` on every corner's reprojection error,
robust loss, sparse Jacobian), the floor view held fixed as the world.
"""

from __future__ import annotations

import logging
from collections import deque
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import cv2
import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import lil_matrix

from bodypad.calibration.board import Board, ordering_is_unique
from bodypad.camera import Camera
from bodypad.errors import BodypadInputError
from bodypad.models.camera import CameraSpec, Rig

__all__ = ["ExtrinsicsResult", "calibrate_extrinsics", "board_pose"]

log = logging.getLogger(__name__)

Observations = Sequence[Mapping[int, np.ndarray | None]]


@dataclass(frozen=True)
class ExtrinsicsResult:
    """The calibrated rig and its reprojection evidence.

    ``detected[(v, c)]``: (N, 2) float64 corners camera ``c`` detected in view
    ``v``; ``errors[(v, c)]``: (N,) pixel distances between them and the final
    model's reprojection;
    ``reprojected[(v, c)]``: (N, 2) those reprojections; ``board_poses[v]``:
    (R (3, 3), t (3,)) board → world, metres, for every view that was placed.
    """

    rig: Rig
    detected: dict[tuple[int, int], np.ndarray]
    errors: dict[tuple[int, int], np.ndarray]
    reprojected: dict[tuple[int, int], np.ndarray]
    board_poses: dict[int, tuple[np.ndarray, np.ndarray]]
    rms_px: dict[str, float]
    chained: bool
    warnings: list[str] = field(default_factory=list)


def board_pose(spec: CameraSpec, corners: np.ndarray, board: Board) -> tuple[np.ndarray, np.ndarray]:
    """Board → camera pose from one view: (R (3, 3), t (3,) metres), by PnP on the undistorted corners."""
    obj = board.object_points()
    ok, rvec, tvec = cv2.solvePnP(obj, corners.reshape(-1, 1, 2), spec.K, spec.dist, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        ok, rvec, tvec = cv2.solvePnP(obj, corners.reshape(-1, 1, 2), spec.K, spec.dist)
    rvec, tvec = cv2.solvePnPRefineLM(obj, corners.reshape(-1, 1, 2), spec.K, spec.dist, rvec, tvec)
    R, _ = cv2.Rodrigues(rvec)
    return R, tvec.ravel()


def calibrate_extrinsics(
    cameras: Sequence[CameraSpec],
    views: Observations,
    board: Board,
    *,
    floor_view: int = 0,
    refine: bool = True,
    metadata: Mapping[str, object] | None = None,
) -> ExtrinsicsResult:
    """Place cameras with known intrinsics in the floor board's world frame.

    Parameters
    ----------
    cameras:
        C cameras with intrinsics (extrinsics, if any, are ignored).
    views:
        V board views; ``views[v]`` maps camera index → (N, 2) float64 detected
        corners in :meth:`Board.object_points` order (canonical order), or None.
    board:
        The board (the same physical board in every view).
    floor_view:
        Index of the view whose board lies on the floor and defines the world.
    refine:
        Run bundle adjustment after chaining (always worthwhile; off for tests).

    Returns
    -------
    ExtrinsicsResult whose rig has every camera's rotation/translation.

    Raises
    ------
    BodypadInputError
        The floor view is seen by no camera, or a camera shares no chain of
        views with it.
    """
    C = len(cameras)
    if not ordering_is_unique(board):
        raise BodypadInputError(
            "this board looks the same turned round, so cameras cannot agree on its corner order",
            field="--board", expected="one even and one odd inner-corner count (e.g. 4x7)",
            got=f"{board.cols}x{board.rows}")
    if not 0 <= floor_view < len(views):
        raise BodypadInputError("floor view out of range", field="--floor-view",
                                expected=f"0…{len(views) - 1}", got=str(floor_view))
    obs = {(v, c): np.asarray(p, float) for v, m in enumerate(views) for c, p in m.items() if p is not None}
    if not any(v == floor_view for v, _ in obs):
        raise BodypadInputError("no camera found the board in the floor view", field="--floor-view",
                                expected="the floor board visible to at least one camera", got=f"view {floor_view}")
    pnp = {(v, c): board_pose(cameras[c], p, board) for (v, c), p in obs.items()}

    cam_pose, view_pose = _chain(C, len(views), pnp, floor_view)
    missing = [cameras[c].name for c in range(C) if c not in cam_pose]
    if missing:
        raise BodypadInputError(
            "cameras share no chain of board views with the floor view", field="--images",
            expected="every camera linked to the floor board through views seen by two cameras",
            got=", ".join(missing))
    chained = any((floor_view, c) not in obs for c in range(C))
    if refine:
        cam_pose, view_pose = _bundle_adjust(cameras, board, obs, cam_pose, view_pose, floor_view)

    placed = []
    for c, spec in enumerate(cameras):
        R, t = cam_pose[c]
        placed.append(spec.model_copy(update={"rotation": cv2.Rodrigues(R)[0].ravel().tolist(),
                                              "translation": t.tolist()}))
    meta: dict[str, object] = {"up": "z", "units": "m", "world": "floor board", **(metadata or {})}
    rig = Rig(cameras=placed, metadata=meta)

    obj = board.object_points()
    errors, reproj, rms = {}, {}, {}
    for (v, c), p in obs.items():
        if v not in view_pose:
            continue
        Rb, tb = view_pose[v]
        uv = Camera.from_spec(placed[c]).project(obj @ Rb.T + tb)
        reproj[(v, c)] = uv
        errors[(v, c)] = np.linalg.norm(uv - p, axis=1)
    warnings = []
    for c, spec in enumerate(placed):
        e = np.concatenate([errors[k] for k in errors if k[1] == c]) if any(k[1] == c for k in errors) else np.array([])
        rms[spec.name] = float(np.sqrt(np.mean(e**2))) if e.size else float("nan")
        if e.size and rms[spec.name] > 2.0:
            msg = f"camera {spec.name!r}: reprojection error {rms[spec.name]:.2f} px RMS is high; check its intrinsics and views"
            log.warning(msg)
            warnings.append(msg)
        centre = Camera.from_spec(spec).centre
        if centre[2] < 0:
            msg = f"camera {spec.name!r} is below the floor (z = {centre[2]:.2f} m): was the floor board upside down?"
            log.warning(msg)
            warnings.append(msg)
    every = np.concatenate(list(errors.values())) if errors else np.zeros(0)
    if every.size:  # anipose/Pose2Sim's metadata.error: here the overall RMS reprojection error, pixels
        rig.metadata["error"] = float(np.sqrt(np.mean(every**2)))
    return ExtrinsicsResult(rig, {k: obs[k] for k in errors}, errors, reproj, view_pose, rms, chained, warnings)


def _chain(C: int, V: int, pnp: dict, floor: int):
    """Breadth-first placement over the camera–view graph, outward from the floor view.

    Returns camera poses (R, t) world → camera and view poses (R, t) board → world.
    """
    view_pose = {floor: (np.eye(3), np.zeros(3))}
    cam_pose: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    queue = deque([("v", floor)])
    while queue:
        kind, k = queue.popleft()
        if kind == "v":
            Rb, tb = view_pose[k]
            for c in range(C):
                if c not in cam_pose and (k, c) in pnp:
                    Rp, tp = pnp[(k, c)]  # board → cam;  world → cam = (board → cam)·(world → board)
                    R = Rp @ Rb.T
                    cam_pose[c] = (R, tp - R @ tb)
                    queue.append(("c", c))
        else:
            Rc, tc = cam_pose[k]
            for v in range(V):
                if v not in view_pose and (v, k) in pnp:
                    Rp, tp = pnp[(v, k)]  # board → world = (cam → world)·(board → cam)
                    view_pose[v] = (Rc.T @ Rp, Rc.T @ (tp - tc))
                    queue.append(("v", v))
    return cam_pose, view_pose


def _bundle_adjust(cameras, board, obs, cam_pose, view_pose, floor):
    """Jointly refine camera poses and non-floor board poses (intrinsics fixed)."""
    obj = board.object_points()
    cams = sorted(cam_pose)
    free_views = sorted(v for v in view_pose if v != floor)
    keys = [k for k in sorted(obs) if k[0] in view_pose]
    ci = {c: i for i, c in enumerate(cams)}
    vi = {v: len(cams) + i for i, v in enumerate(free_views)}

    def pack():
        x = []
        for c in cams:
            R, t = cam_pose[c]
            x += [*cv2.Rodrigues(R)[0].ravel(), *t]
        for v in free_views:
            R, t = view_pose[v]
            x += [*cv2.Rodrigues(R)[0].ravel(), *t]
        return np.asarray(x)

    def pose(x, i):
        return x[6 * i : 6 * i + 3], x[6 * i + 3 : 6 * i + 6]

    def residuals(x):
        out = []
        for v, c in keys:
            rc, tc = pose(x, ci[c])
            if v == floor:
                pts = obj
            else:
                rb, tb = pose(x, vi[v])
                pts = obj @ cv2.Rodrigues(rb)[0].T + tb
            uv, _ = cv2.projectPoints(pts, rc, tc, cameras[c].K, cameras[c].dist)
            out.append((uv.reshape(-1, 2) - obs[(v, c)]).ravel())
        return np.concatenate(out)

    n = obj.shape[0] * 2
    sparsity = lil_matrix((n * len(keys), 6 * (len(cams) + len(free_views))), dtype=int)
    for r, (v, c) in enumerate(keys):
        sparsity[r * n : (r + 1) * n, 6 * ci[c] : 6 * ci[c] + 6] = 1
        if v != floor:
            sparsity[r * n : (r + 1) * n, 6 * vi[v] : 6 * vi[v] + 6] = 1
    x0 = pack()
    before = float(np.sqrt(np.mean(residuals(x0) ** 2)))
    sol = least_squares(residuals, x0, jac_sparsity=sparsity, loss="huber", f_scale=1.0, x_scale="jac",
                        method="trf", max_nfev=200)
    after = float(np.sqrt(np.mean(sol.fun**2)))
    log.info("bundle adjustment: %d observations, RMS %.3f → %.3f px", len(keys), before, after)
    new_cam = {c: (cv2.Rodrigues(pose(sol.x, ci[c])[0])[0], pose(sol.x, ci[c])[1].copy()) for c in cams}
    new_view = {floor: view_pose[floor]}
    for v in free_views:
        r, t = pose(sol.x, vi[v])
        new_view[v] = (cv2.Rodrigues(r)[0], t.copy())
    return new_cam, new_view
