"""The camera model, in one place: world points → pixels and pixels → rays.

Conventions (CONVENTIONS §1): world frame z up, metres; camera frame x right,
y down, z forward; extrinsics map world → camera, ``x_cam = R @ X + t``;
pixel (0, 0) is the centre of the top-left pixel; OpenCV's distortion model
(k1, k2, p1, p2, k3, k4, k5, k6, s1…s4).

Arrays are camera-major where several cameras are involved: a
:class:`CameraGroup` projects (N, 3) world points to (C, N, 2) pixels.

Example
-------
>>> import numpy as np
>>> cam = Camera.from_parts(name="c", size=(640, 480), K=np.array([[500., 0, 320], [0, 500, 240], [0, 0, 1]]),
...                         dist=np.zeros(5), R=np.eye(3), t=np.array([0., 0., 2.]))
>>> cam.project(np.array([[0.0, 0.0, 0.0]]))
array([[320., 240.]])
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from bodypad.models.camera import CameraSpec, Rig

__all__ = ["Camera", "CameraGroup", "look_at"]


@dataclass(frozen=True)
class Camera:
    """A calibrated camera as plain arrays (float64).

    Attributes: ``name``; ``size`` (width, height) pixels; ``K`` (3, 3);
    ``dist`` (n,) OpenCV coefficients; ``R`` (3, 3) and ``t`` (3,) world → camera, metres.
    """

    name: str
    size: tuple[int, int]
    K: np.ndarray
    dist: np.ndarray
    R: np.ndarray
    t: np.ndarray

    @classmethod
    def from_spec(cls, spec: CameraSpec) -> "Camera":
        R, _ = cv2.Rodrigues(spec.rvec.reshape(3, 1))
        return cls(spec.name, tuple(spec.size), spec.K, spec.dist, R, spec.tvec)  # type: ignore[arg-type]

    @classmethod
    def from_parts(cls, *, name: str, size: tuple[int, int], K: np.ndarray, dist: np.ndarray,
                   R: np.ndarray, t: np.ndarray) -> "Camera":
        return cls(name, (int(size[0]), int(size[1])), np.asarray(K, float), np.asarray(dist, float),
                   np.asarray(R, float), np.asarray(t, float).reshape(3))

    def to_spec(self, *, device_id: str | None = None) -> CameraSpec:
        rvec, _ = cv2.Rodrigues(self.R)
        return CameraSpec(name=self.name, size=self.size, matrix=self.K.tolist(),
                          distortions=self.dist.tolist(), rotation=rvec.ravel().tolist(),
                          translation=self.t.tolist(), device_id=device_id)

    @property
    def centre(self) -> np.ndarray:
        """(3,) camera centre in world coordinates, metres: ``C = -Rᵀ t``."""
        return -self.R.T @ self.t

    @property
    def rvec(self) -> np.ndarray:
        return cv2.Rodrigues(self.R)[0].ravel()

    def to_camera(self, X: np.ndarray) -> np.ndarray:
        """(N, 3) world points → (N, 3) camera-frame points, metres."""
        return np.asarray(X, float) @ self.R.T + self.t

    def distort_normalised(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) ideal normalised coordinates → (N, 2) distorted normalised coordinates."""
        d = np.zeros(14)
        d[: len(self.dist)] = self.dist
        if np.any(d[12:] != 0):
            raise NotImplementedError("tilted-sensor distortion (tau) is not supported by the numpy path")
        k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4 = d[:12]
        x, y = xy[:, 0], xy[:, 1]
        r2 = x * x + y * y
        r4 = r2 * r2
        r6 = r4 * r2
        radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6)
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) + s1 * r2 + s2 * r4
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y + s3 * r2 + s4 * r4
        return np.stack([xd, yd], axis=1)

    def project(self, X: np.ndarray, *, return_depth: bool = False):
        """(N, 3) world points, metres → (N, 2) float64 pixels (OpenCV model).

        Points behind the camera (depth ≤ 0) get NaN pixels. With
        ``return_depth`` also returns (N,) depth along the optical axis, metres.
        """
        Xc = self.to_camera(np.atleast_2d(X))
        z = Xc[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            xy = Xc[:, :2] / z[:, None]
        xy = self.distort_normalised(xy)
        uv = xy @ self.K[:2, :2].T + self.K[:2, 2]
        uv[z <= 1e-9] = np.nan
        return (uv, z) if return_depth else uv

    def project_cv(self, X: np.ndarray) -> np.ndarray:
        """Same as :meth:`project` through ``cv2.projectPoints`` (reference path; no NaN for points behind)."""
        uv, _ = cv2.projectPoints(np.asarray(X, np.float64).reshape(-1, 1, 3), self.rvec, self.t, self.K, self.dist)
        return uv.reshape(-1, 2)

    def undistort_pixels(self, uv: np.ndarray) -> np.ndarray:
        """(N, 2) pixels → (N, 2) ideal normalised image coordinates (distortion removed)."""
        pts = cv2.undistortPoints(
            np.asarray(uv, np.float64).reshape(-1, 1, 2), self.K, self.dist, None, None,
            criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-10),
        )
        return pts.reshape(-1, 2)

    def rays(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Back-projection: (N, 2) pixels → (origin (3,), directions (N, 3) unit, world)."""
        xy = self.undistort_pixels(uv)
        d_cam = np.concatenate([xy, np.ones((len(xy), 1))], axis=1)
        d = d_cam @ self.R  # Rᵀ applied to row vectors
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        return self.centre, d

    def backproject(self, uv: np.ndarray, depth: np.ndarray | float) -> np.ndarray:
        """(N, 2) pixels and depth along the optical axis (metres) → (N, 3) world points."""
        xy = self.undistort_pixels(uv)
        depth = np.broadcast_to(np.asarray(depth, float), (len(xy),))
        Xc = np.concatenate([xy * depth[:, None], depth[:, None]], axis=1)
        return (Xc - self.t) @ self.R

    def in_image(self, uv: np.ndarray) -> np.ndarray:
        """(N,) bool: pixel centres that fall on the sensor (rounded to the nearest pixel)."""
        w, h = self.size
        with np.errstate(invalid="ignore"):
            return (uv[:, 0] > -0.5) & (uv[:, 0] < w - 0.5) & (uv[:, 1] > -0.5) & (uv[:, 1] < h - 0.5)


class CameraGroup:
    """Several cameras in one world frame. Arrays are camera-major."""

    def __init__(self, cameras: list[Camera]) -> None:
        if not cameras:
            raise ValueError("a camera group needs at least one camera")
        self.cameras = list(cameras)

    @classmethod
    def from_rig(cls, rig: Rig) -> "CameraGroup":
        return cls([Camera.from_spec(c) for c in rig.cameras])

    def to_rig(self, metadata: dict | None = None) -> Rig:
        return Rig(cameras=[c.to_spec() for c in self.cameras], metadata=metadata or {})

    def __len__(self) -> int:
        return len(self.cameras)

    def __iter__(self):
        return iter(self.cameras)

    def __getitem__(self, i: int) -> Camera:
        return self.cameras[i]

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.cameras]

    def project(self, X: np.ndarray) -> np.ndarray:
        """(N, 3) world points → (C, N, 2) pixels."""
        return np.stack([c.project(X) for c in self.cameras])

    def triangulate(self, uv: np.ndarray) -> np.ndarray:
        """(C, N, 2) pixels (NaN = unseen) → (N, 3) world points by linear DLT on undistorted points."""
        C, N, _ = uv.shape
        out = np.full((N, 3), np.nan)
        norm = [c.undistort_pixels(np.nan_to_num(uv[i])) for i, c in enumerate(self.cameras)]
        P = [np.hstack([c.R, c.t[:, None]]) for c in self.cameras]
        for n in range(N):
            rows = []
            for i in range(C):
                if np.any(np.isnan(uv[i, n])):
                    continue
                x, y = norm[i][n]
                rows.append(x * P[i][2] - P[i][0])
                rows.append(y * P[i][2] - P[i][1])
            if len(rows) >= 4:
                _, _, vt = np.linalg.svd(np.asarray(rows))
                out[n] = vt[-1, :3] / vt[-1, 3]
        return out

    def reprojection_error(self, X: np.ndarray, uv: np.ndarray) -> np.ndarray:
        """(N, 3) points and (C, N, 2) observed pixels → (C, N) pixel distances."""
        return np.linalg.norm(self.project(X) - uv, axis=2)


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = np.array([0.0, 0.0, 1.0])) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) world → camera for a camera at ``eye`` looking at ``target`` (OpenCV axes, image y down)."""
    eye = np.asarray(eye, float)
    z = np.asarray(target, float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, np.array([0.0, 1.0, 0.0]))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    return R, -R @ eye
