"""Hull cleanup for recordings: keep the player's part of the hull, and make the silhouettes agree with it.

Silhouettes of a recording with no clean background plate carry leftovers
(a bystander, glossy floor, ghosts of a background estimated from the clip).
Where leftovers of different views happen to intersect they carve blobs of
their own, apart from the player; where one view's leftover has no partner
in the other views, it carves nothing, yet it stays in that view's mask.
Two steps, using only the cameras and the images:

- :func:`select_body`: the connected parts of the hull (26-connected
  voxels); the player is the largest part (or, once known, the part nearest
  the previous frame's body), plus the smaller parts close to it (a hand
  or foot the carving cut off).
- :func:`project_hull` / :func:`consistent_masks`: the kept voxels,
  projected back into every view, give each view the region where *all*
  views agree; a mask pixel outside it is dropped (the "hull's own
  consistency" across views).

See docs/tracking-recordings.md for the measurements on the Pose2Sim demo.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

from bodypad.pipeline.types import Hull

__all__ = ["BodySelector", "select_body", "project_hull", "consistent_masks"]

_CONN = np.ones((3, 3, 3), bool)


def select_body(hull: Hull, grid_shape: tuple[int, int, int], *, near: np.ndarray | None = None,
                attach_m: float = 0.15, min_part_voxels: int = 30,
                max_jump_m: float = 0.5) -> tuple[Hull, np.ndarray | None]:
    """The player's voxels of ``hull``: its main connected part and the small parts next to it.

    :param grid_shape: (nx, ny, nz) of the grid ``hull.indices`` index.
    :param near: (3,) where the body was last frame (its centroid), or None: the
        main part is then the largest; else the largest part whose centroid lies
        within ``max_jump_m`` of ``near`` (the largest overall if none does).
    :param attach_m: other parts with at least ``min_part_voxels`` voxels are
        kept when some voxel of theirs is within this distance of the main part.
    :return: the kept hull (same voxel order) and its centroid (None if empty).
    """
    if len(hull) == 0:
        return hull, None
    occ = np.zeros(grid_shape, bool)
    ijk = hull.indices
    occ[ijk[:, 0], ijk[:, 1], ijk[:, 2]] = True
    lab, n = ndimage.label(occ, structure=_CONN)
    vlab = lab[ijk[:, 0], ijk[:, 1], ijk[:, 2]]
    sizes = np.bincount(vlab, minlength=n + 1)
    sizes[0] = 0
    main = int(sizes.argmax())
    if near is not None and n > 1:
        sums = np.zeros((n + 1, 3))
        np.add.at(sums, vlab, hull.centres)
        cents = sums / np.maximum(sizes, 1)[:, None]
        ok = (np.linalg.norm(cents - near, axis=1) <= max_jump_m) & (sizes >= min_part_voxels)
        if ok.any():
            main = int(np.flatnonzero(ok)[sizes[ok].argmax()])
    keep_lab = np.zeros(n + 1, bool)
    keep_lab[main] = True
    if n > 1 and attach_m > 0:
        r = max(1, int(np.ceil(attach_m / hull.voxel_m)))
        grown = ndimage.binary_dilation(lab == main, structure=_CONN, iterations=r)
        touching = np.unique(lab[grown & (lab > 0)])
        keep_lab[touching[sizes[touching] >= min_part_voxels]] = True
    keep = keep_lab[vlab]
    out = Hull(indices=hull.indices[keep], centres=hull.centres[keep], views=hull.views[keep],
               n_views=hull.n_views, voxel_m=hull.voxel_m)
    return out, (out.centres.mean(axis=0) if len(out) else None)


@dataclass
class BodySelector:
    """:func:`select_body` frame after frame: the main part is the one nearest the last body kept."""

    grid_shape: tuple[int, int, int]
    attach_m: float = 0.15
    max_jump_m: float = 0.5
    centre: np.ndarray | None = None

    def __call__(self, hull: Hull) -> Hull:
        out, c = select_body(hull, self.grid_shape, near=self.centre, attach_m=self.attach_m,
                             max_jump_m=self.max_jump_m)
        self.centre = c
        return out

    def reset(self) -> None:
        self.centre = None


def project_hull(centres: np.ndarray, voxel_m: float, cameras, sizes: list[tuple[int, int]], *,
                 work_px: int = 160_000, grow: float = 1.5) -> list[np.ndarray]:
    """(M, 3) voxel centres → per view an (H, W) bool image of the voxels' projection.

    Each voxel covers a disc of ``grow`` × its projected edge. Drawn at about
    ``work_px`` pixels per view (speed), then resized to the view's (W, H) in ``sizes``.
    """
    out = []
    for cam, (w, h) in zip(cameras, sizes):
        s = min(1.0, float(np.sqrt(work_px / float(w * h))))
        ww, hh = max(8, int(round(w * s))), max(8, int(round(h * s)))
        img = np.zeros((hh, ww), np.uint8)
        if len(centres):
            uv, z = cam.project(centres, return_depth=True)
            ok = np.isfinite(uv).all(axis=1) & (z > 0)
            if ok.any():
                px = np.round(uv[ok] * s).astype(np.int64)
                inb = (px[:, 0] >= 0) & (px[:, 0] < ww) & (px[:, 1] >= 0) & (px[:, 1] < hh)
                img[px[inb, 1], px[inb, 0]] = 255
                foot = grow * float(cam.K[0, 0]) * voxel_m * s / float(np.median(z[ok]))
                k = max(3, int(np.ceil(foot)) | 1)
                img = cv2.dilate(img, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
        out.append(cv2.resize(img, (w, h), interpolation=cv2.INTER_LINEAR) > 127)
    return out


def consistent_masks(masks: list[np.ndarray | None], hull: Hull, cameras) -> list[np.ndarray | None]:
    """Each mask AND the projection of ``hull`` into its view (None stays None)."""
    sizes = [(m.shape[1], m.shape[0]) if m is not None else (8, 8) for m in masks]
    proj = project_hull(hull.centres, hull.voxel_m, cameras, sizes)
    return [None if m is None else (m & p) for m, p in zip(masks, proj)]
