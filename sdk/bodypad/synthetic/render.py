"""The renderer: background, shadow, actor, lighting and sensor noise, per camera.

Per frame and camera (all OpenCV, no per-pixel Python):

1. copy the precomputed background (:mod:`bodypad.synthetic.room`);
2. darken the floor by the player's soft shadow: the body's ellipsoids are
   projected from the ceiling lamp onto the floor into a 2 cm floor raster
   (darker for parts near the floor: 60 % under and around the feet, a
   contact shadow 1.5× the foot's footprint), blurred (σ 4 cm),
   and looked up through each floor pixel's floor coordinates (``cv2.remap``
   on the shadow's bounding box only);
3. draw the body parts far to near (painter's order): each solid's exact
   silhouette is the convex hull of its ellipsoids' silhouettes — for an
   ellipsoid, the projection of its circle of tangency seen from the camera
   centre (a 32-gon circumscribing it) — filled with ``cv2.fillConvexPoly`` at 1/16 pixel,
   with a darker rim and a lit core; the same fills write the part labels;
4. multiply by the illumination gain (slow flicker, lighting step, camera
   dark) and add zero-mean Gaussian sensor noise (σ = 4 grey levels) from a
   precomputed tile at a random offset.

The player mask is exactly the set of pixels the player's fills wrote and
no other solid covered afterwards. Fills are conservative: a pixel is filled
when its square touches the silhouette (the hull is grown by the pixel
square before filling), so the pixel of every point of the body's
projection is in the mask.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Sequence

import cv2
import numpy as np

from bodypad.camera import Camera
from bodypad.synthetic.actor import ActorGeometry
from bodypad.synthetic.room import LIGHT_POS, Background, render_background

__all__ = ["Renderer", "RenderedFrame", "silhouette_points", "NOISE_SIGMA", "SHADOW_MAX"]

NOISE_SIGMA = 4.0
"""Standard deviation of the per-pixel sensor noise, grey levels."""
SHADOW_MAX = 0.6
"""Darkening of the floor right under the feet (fraction of the lit floor's brightness)."""
SHADOW_MASK_LEVEL = 0.08
"""Floor pixels darkened by at least this fraction are in the truth's shadow mask."""

_K = 32
_SHIFT = 4
_RES = 0.02          # shadow raster, metres per cell
_HALF = 1.4          # shadow raster half-size, metres
_PAD = 48            # noise tile margin, pixels
_PIXEL_SQUARE = np.array([[-8, -8], [8, -8], [8, 8], [-8, 8]], np.int32)  # ±½ pixel at 1/16-pixel units


@dataclass
class RenderedFrame:
    """One frame set's output: per camera, image (H, W, 3) uint8 BGR or None (not drawn),
    part labels (H, W) int8 (−1 background), shadow mask (H, W) bool."""

    images: list[np.ndarray | None]
    labels: list[np.ndarray]
    shadows: list[np.ndarray]


@functools.lru_cache(maxsize=16)
def _background_cached(key: tuple) -> Background:
    name, size, K, dist, R, t = key
    cam = Camera.from_parts(name=name, size=size, K=np.array(K), dist=np.array(dist), R=np.array(R), t=np.array(t))
    return render_background(cam)


def background_for(camera: Camera) -> Background:
    """The camera's background, computed once per distinct camera (cached in memory)."""
    key = (camera.name, tuple(camera.size), tuple(map(tuple, camera.K)), tuple(camera.dist),
           tuple(map(tuple, camera.R)), tuple(camera.t))
    return _background_cached(key)


def silhouette_points(camera: Camera, geom: ActorGeometry, Ainv: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Exact silhouettes of every ellipsoid of ``geom`` in ``camera``.

    ``Ainv`` (E, 3, 3) the inverse axes, if already computed. Returns ((E, K, 2)
    float64 pixels, (E,) bool valid); an ellipsoid is invalid when the camera
    is inside it or any tangent point lies behind it.
    """
    C = camera.centre
    A = geom.axes
    if Ainv is None:
        Ainv = np.linalg.inv(A)
    o = np.einsum("eij,ej->ei", Ainv, C - geom.centres)
    n2 = np.sum(o * o, axis=1)
    valid = n2 > 1.0 + 1e-6
    n2c = np.where(valid, n2, 2.0)
    oh = o / np.sqrt(n2c)[:, None]
    ref = np.where(np.abs(oh[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    e1 = np.cross(oh, ref)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(oh, e1)
    th = np.linspace(0, 2 * math.pi, _K, endpoint=False)
    # the polygon circumscribes the circle of tangency, so its projection contains the exact silhouette
    rho = np.sqrt(1.0 - 1.0 / n2c) / math.cos(math.pi / _K)
    p = (o / n2c[:, None])[:, None, :] + rho[:, None, None] * (
        np.cos(th)[None, :, None] * e1[:, None, :] + np.sin(th)[None, :, None] * e2[:, None, :])
    X = geom.centres[:, None, :] + np.einsum("eij,ekj->eki", A, p)
    uv, z = camera.project(X.reshape(-1, 3), return_depth=True)
    uv = uv.reshape(len(A), _K, 2)
    valid &= np.all(z.reshape(len(A), _K) > 0.02, axis=1)
    return uv, valid


@dataclass(frozen=True)
class _Raster:
    """The shadow on the floor: ``dark`` (N, N) float32 darkening in [0, SHADOW_MAX], cell (0, 0) centred at
    ``origin`` (x, y) metres, 2 cm cells (rows along y); ``bbox_xy`` the floor box where it is non-zero."""

    dark: np.ndarray
    origin: np.ndarray
    bbox_xy: tuple[tuple[float, float], tuple[float, float]]


def _shadow_raster(geom: ActorGeometry, centre_xy: np.ndarray) -> _Raster:
    """The player's soft floor shadow from the ceiling lamp, on a raster around ``centre_xy``."""
    centre_xy = np.round(np.asarray(centre_xy, float) / _RES) * _RES
    n = int(round(2 * _HALF / _RES))
    ras = np.zeros((n, n), np.float32)
    L = LIGHT_POS
    dirs = np.array([[math.cos(a), math.sin(a), 0.0] for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)]
                    + [[0, 0, 1.0], [0, 0, -1.0]] + [[0.6 * math.cos(a), 0.6 * math.sin(a), s * 0.8]
                                                       for a in (0.5, 2.6, 4.7) for s in (1, -1)])
    pts = geom.centres[:, None, :] + np.einsum("eij,kj->eki", geom.axes, dirs)  # (E, D, 3)
    z = np.clip(pts[..., 2], 0.0, L[2] - 0.05)
    s = L[2] / (L[2] - z)
    fl = L[:2] + (pts[..., :2] - L[:2]) * s[..., None]
    cells = (fl - (centre_xy - _HALF)) / _RES
    order = []
    for idx in geom.groups:
        low = float(np.min(geom.centres[idx, 2] - np.abs(geom.axes[idx, 2, :]).sum(axis=1)))
        dark = SHADOW_MAX * math.exp(-max(low, 0.0) / 0.45) + 0.1 * math.exp(-max(low, 0.0) / 2.0)
        order.append((min(dark, SHADOW_MAX), idx))
    order.sort(key=lambda x: x[0])
    for dark, idx in order:
        hull = cv2.convexHull((cells[idx].reshape(-1, 2) * (1 << _SHIFT)).astype(np.int32))
        cv2.fillConvexPoly(ras, hull, float(dark), lineType=cv2.LINE_8, shift=_SHIFT)
    # contact shadow: parts touching the floor occlude the ambient light around them too
    for dark, idx in order:
        if dark < 0.9 * SHADOW_MAX:
            continue
        c = geom.centres[idx, :2].mean(axis=0)
        grown = c + 1.5 * (pts[idx, :, :2].reshape(-1, 2) - c)
        hull = cv2.convexHull((((grown - (centre_xy - _HALF)) / _RES) * (1 << _SHIFT)).astype(np.int32))
        cv2.fillConvexPoly(ras, hull, SHADOW_MAX, lineType=cv2.LINE_8, shift=_SHIFT)
    ras = cv2.GaussianBlur(ras, (0, 0), 2.0)
    origin = centre_xy - _HALF
    ys, xs = np.nonzero(ras > 0.004)
    if len(xs) == 0:
        bbox = ((float(origin[0]), float(origin[1])), (float(origin[0]), float(origin[1])))
    else:
        bbox = ((float(origin[0] + (xs.min() - 1) * _RES), float(origin[1] + (ys.min() - 1) * _RES)),
                (float(origin[0] + (xs.max() + 1) * _RES), float(origin[1] + (ys.max() + 1) * _RES)))
    return _Raster(dark=ras, origin=origin, bbox_xy=bbox)


class Renderer:
    """Renders frame sets of the room, the player and a bystander for a camera group.

    ``noise_sigma`` grey levels of sensor noise; ``seed`` makes the noise tiles.
    """

    def __init__(self, cameras: list[Camera], *, seed: int = 0, noise_sigma: float = NOISE_SIGMA) -> None:
        self.cameras = list(cameras)
        self.backgrounds = [background_for(c) for c in self.cameras]
        self.bg_u8 = [np.round(b.image).astype(np.uint8) for b in self.backgrounds]
        self.floor_maps = [np.nan_to_num(b.floor_xy, nan=-1e4).astype(np.float32) for b in self.backgrounds]
        sizes = {c.size for c in self.cameras}
        w = max(s[0] for s in sizes)
        h = max(s[1] for s in sizes)
        rng = np.random.default_rng([seed, 99])
        noise = np.round(rng.normal(0.0, noise_sigma, size=(h + _PAD, w + _PAD, 3)))
        self._noise_pos = np.clip(noise, 0, 255).astype(np.uint8)
        self._noise_neg = np.clip(-noise, 0, 255).astype(np.uint8)

    def render(self, *, player: ActorGeometry | None, bystander: "ActorGeometry | Sequence[ActorGeometry] | None",
               gains: list[float], rng: np.random.Generator, images: bool = True) -> RenderedFrame:
        """Render every camera. ``gains`` (C,) illumination multipliers; ``images=False`` draws truth only.

        ``bystander``: other people (one geometry or several); they are drawn but
        are not in the player's labels, and cast no shadow.
        """
        others = [] if bystander is None else [bystander] if isinstance(bystander, ActorGeometry) else list(bystander)
        ras = None
        if player is not None:
            ras = _shadow_raster(player, player.centres[:, :2].mean(axis=0))
        out_im: list[np.ndarray | None] = []
        out_lab: list[np.ndarray] = []
        out_sh: list[np.ndarray] = []
        actors = [(g, p, np.linalg.inv(g.axes)) for g, p in ((player, True), *((o, False) for o in others))
                  if g is not None]
        for c, cam in enumerate(self.cameras):
            w, h = cam.size
            g = float(gains[c])
            lab = np.full((h, w), -1, np.int8)
            img = None
            if images:
                # the background under this frame's light (the gain is applied to everything drawn)
                img = cv2.convertScaleAbs(self.bg_u8[c], alpha=g) if abs(g - 1.0) > 1e-6 else self.bg_u8[c].copy()
            shadow = np.zeros((h, w), bool)
            dark_roi = self._apply_shadow(c, img, ras) if ras is not None else None
            draws: list[tuple[float, np.ndarray, int, np.ndarray | None]] = []
            scale = float(1 << _SHIFT)
            for geom, is_player, Ainv in actors:
                uv, valid = silhouette_points(cam, geom, Ainv)
                pts = (np.clip(np.nan_to_num(uv), -1e5, 1e5) * scale).astype(np.int32)
                zc = cam.to_camera(geom.centres)[:, 2]
                ns = geom.n_solids
                cnt = np.bincount(geom.solid, minlength=ns)
                depth = np.bincount(geom.solid, zc, minlength=ns) / cnt
                ok = np.bincount(geom.solid, valid, minlength=ns) == cnt
                cols = geom.colours.astype(np.float64) * g
                for s, idx in enumerate(geom.groups):
                    if ok[s]:
                        label = int(geom.labels[s]) if is_player else -1
                        hull = cv2.convexHull(pts[idx].reshape(-1, 2))[:, 0, :]
                        # conservative: every pixel the silhouette touches (hull ⊕ the pixel square)
                        grown = cv2.convexHull((hull[:, None, :] + _PIXEL_SQUARE[None]).reshape(-1, 2))
                        draws.append((float(depth[s]), grown, label, cols[s]))
            draws.sort(key=lambda d: -d[0])
            for _, hull, label, col in draws:
                cv2.fillConvexPoly(lab, hull, label, lineType=cv2.LINE_8, shift=_SHIFT)
                if img is not None:
                    cv2.fillConvexPoly(img, hull, (col * 0.78).tolist(), lineType=cv2.LINE_8, shift=_SHIFT)
                    hf = hull[:, 0, :]
                    lo, hi = hf.min(axis=0), hf.max(axis=0)
                    m = (lo + hi) * 0.5 - (0.0, 0.08 * (hi[1] - lo[1]))
                    core = (m + 0.62 * (hf - (lo + hi) * 0.5)).astype(np.int32)
                    cv2.fillConvexPoly(img, core, np.minimum(col * 1.04, 255).tolist(), lineType=cv2.LINE_8,
                                       shift=_SHIFT)
            if dark_roi is not None:
                (y0, y1, x0, x1), dark = dark_roi
                shadow[y0:y1, x0:x1] = (dark >= SHADOW_MASK_LEVEL) & (lab[y0:y1, x0:x1] < 0)
            if img is not None:
                oy, ox = (int(v) for v in rng.integers(0, _PAD, size=2))
                cv2.add(img, self._noise_pos[oy:oy + h, ox:ox + w], dst=img)
                cv2.subtract(img, self._noise_neg[oy:oy + h, ox:ox + w], dst=img)
            out_im.append(img)
            out_lab.append(lab)
            out_sh.append(shadow)
        return RenderedFrame(images=out_im, labels=out_lab, shadows=out_sh)

    def _apply_shadow(self, c: int, img: np.ndarray | None, ras: "_Raster"):
        """Darken ``img`` (if any) in place by the floor raster; returns ((y0, y1, x0, x1), darkness ROI) or None."""
        cam = self.cameras[c]
        w, h = cam.size
        (cx0, cy0), (cx1, cy1) = ras.bbox_xy
        corners = np.array([[x, y, 0.0] for x in (cx0, cx1) for y in (cy0, cy1)])
        uv, z = cam.project(corners, return_depth=True)
        if np.any(z <= 0) or np.any(~np.isfinite(uv)):
            x0, y0, x1, y1 = 0, 0, w, h
        else:
            x0 = int(max(0, np.floor(uv[:, 0].min()) - 6))
            x1 = int(min(w, np.ceil(uv[:, 0].max()) + 6))
            y0 = int(max(0, np.floor(uv[:, 1].min()) - 6))
            y1 = int(min(h, np.ceil(uv[:, 1].max()) + 6))
        if x1 <= x0 or y1 <= y0:
            return None
        fm = self.floor_maps[c][y0:y1, x0:x1]
        mx = (fm[..., 0] - np.float32(ras.origin[0])) * np.float32(1.0 / _RES)
        my = (fm[..., 1] - np.float32(ras.origin[1])) * np.float32(1.0 / _RES)
        dark = cv2.remap(ras.dark, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
        if img is not None:
            keep = cv2.cvtColor(cv2.convertScaleAbs(dark, alpha=-255.0, beta=255.0), cv2.COLOR_GRAY2BGR)
            roi = img[y0:y1, x0:x1]
            cv2.multiply(roi, keep, dst=roi, scale=1.0 / 255.0)
        return (y0, y1, x0, x1), dark
