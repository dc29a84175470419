"""Stage 3: silhouettes → voxel visual hull by look-up tables (METHOD §3, Kehl et al.; docs/carving.md).

:class:`Carver` projects every voxel centre into every camera once at
start-up (:mod:`bodypad.pipeline.carve_lut`) and then carves each frame by
one of two paths that give the same hull, voxel for voxel:

- **incremental** (the paper's): XOR each mask with the one the carver's
  per-voxel vote counts were last brought up to date with; for every pixel
  that changed, add or remove that view's vote of the voxels on its LUT list.
  The count is kept as ``votes - thr`` (int8), so the hull is the voxels
  with ``count >= 0``; the sorted hull list is updated from the touched
  voxels only. A dropped frame needs nothing special: the XOR is against
  the masks the counts reflect, not against the previous frame.
- **full**: recompute from the masks alone, coarse-to-fine: cells of 8³ and
  then 2³ voxels are kept only if enough cameras have a foreground pixel in
  the pixel rectangle of the cell's voxel centres (an integral-image test,
  an upper bound of any voxel's votes, so nothing is lost); the surviving
  voxels are then voted exactly.

The rule (every path, and :func:`brute_force_hull`): a voxel's centre is
*seen* by a camera when it projects, rounded to the nearest pixel, inside
that camera's image and in front of it; a camera that does not see a voxel,
or whose mask is None (absent), abstains. With ``seen`` such cameras and
``votes`` of them foreground, the voxel is in the hull when
``votes >= max(seen - tolerance, min_views)``.

Example
-------
>>> carver = Carver(world.cameras, default_grid(world.rig, cfg), cfg)   # doctest: +SKIP
>>> hull = carver.carve(world.truth(0).player_masks)                     # doctest: +SKIP
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import cv2
import numpy as np

from bodypad.camera import CameraGroup
from bodypad.errors import BodypadInputError
from bodypad.models.camera import Rig
from bodypad.models.config.carve import CarveConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.carve_lut import LEVELS, CarveLUT, build_lut, project_pixels
from bodypad.pipeline.types import Hull

__all__ = ["Carver", "CarveStats", "default_grid", "brute_force_hull"]

log = logging.getLogger(__name__)


@dataclass
class CarveStats:
    """What the carver did on its last frame and in total (for logs and ``bodypad bench``)."""

    lut_build_s: float = 0.0
    lut_mb: float = 0.0
    state_mb: float = 0.0
    last_path: str = ""
    last_ms: float = 0.0
    last_work: int = 0
    frames: int = 0
    incremental_frames: int = 0
    full_frames: int = 0
    resets: int = 0


class _CostModel:
    """Predicts each path's time from measured times (EMA of ms per unit of work).

    Work units: incremental = voxel vote updates + hull size; full = candidate
    voxels of the last full run + hull size. The path predicted faster runs;
    a path not measured for ``refresh`` frames runs once to refresh its rate.
    """

    def __init__(self, *, alpha: float = 0.2, refresh: int = 50) -> None:
        self.rate: dict[str, float | None] = {"incremental": None, "full": None}
        self.last_run = {"incremental": -10**9, "full": -10**9}
        self.alpha = alpha
        self.refresh = refresh

    def predict(self, path: str, work: float) -> float | None:
        r = self.rate[path]
        return None if r is None else r * work

    def observe(self, path: str, ms: float, work: float, frame: int) -> None:
        r = ms / max(work, 1.0)
        old = self.rate[path]
        self.rate[path] = r if old is None else (1 - self.alpha) * old + self.alpha * r
        self.last_run[path] = frame


class Carver:
    """Carves one voxel hull per frame from one silhouette per camera.

    Parameters
    ----------
    cameras:
        The calibrated cameras, in mask order.
    grid:
        The voxel grid (world metres, z up).
    config:
        ``CarveConfig``: tolerance, min_views, memory limit, path choice.

    Raises :class:`bodypad.errors.ResourceLimitError` at construction when
    the tables would exceed ``config.max_memory_mb``.
    """

    def __init__(self, cameras: CameraGroup, grid: VoxelGridSpec, config: CarveConfig | None = None) -> None:
        self.cameras = cameras
        self.grid = grid
        self.config = config if config is not None else CarveConfig()
        if len(cameras) > 100:
            raise BodypadInputError("too many cameras for the carver", expected="at most 100", got=str(len(cameras)))
        self.lut: CarveLUT = build_lut(cameras, grid, max_memory_mb=self.config.max_memory_mb)
        n = self.lut.n_ids
        self._count = np.zeros(n, np.int8)
        self._thr = np.zeros(n, np.int8)
        self._thr_min: dict[int, np.ndarray] = {}
        self._active: tuple[bool, ...] | None = None
        self._sync = [np.zeros((t.height, t.width), np.uint8) for t in self.lut.tables]
        self._hull_ids = np.zeros(0, np.int64)
        self._flat = [np.zeros(t.width * t.height + 1, np.uint8) for t in self.lut.tables]
        self._cost = _CostModel()
        self._last_candidates = 0
        self.stats = CarveStats(lut_build_s=self.lut.build_s, lut_mb=self.lut.mb)
        self.stats.state_mb = (self._count.nbytes + self._thr.nbytes + sum(s.nbytes for s in self._sync)
                               + sum(f.nbytes for f in self._flat)) / 1e6

    # ------------------------------------------------------------------ public
    def carve(self, masks: list[np.ndarray | None], *, path: str | None = None) -> Hull:
        """One frame: (H, W) bool (or 0/nonzero uint8) mask per camera, None = absent → :class:`Hull`.

        ``path`` forces "incremental" or "full" for this frame (default:
        ``config.path``; "auto" picks the faster by the measured cost model).
        """
        ms = self._check(masks)
        active = tuple(m is not None for m in ms)
        if active != self._active:
            self._set_active(active)
        choice = path or self.config.path
        if sum(active) == 0:  # nobody looks: nothing can be carved
            self._record("none", 0.0, 0)
            return self._hull(np.zeros(0, np.int64), np.zeros(0, np.uint8), 0)
        t0 = time.perf_counter()
        changes = self._changes(ms) if choice != "full" else None
        if choice == "auto":
            choice = self._choose(changes)
        if choice == "incremental":
            work = self._incremental(ms, changes) + len(self._hull_ids)
            ids = self._hull_ids
            views = (self._count[ids] + self._thr[ids]).astype(np.uint8)
        elif choice == "full":
            ids, views, cand = self._full(ms)
            self._last_candidates = cand
            work = cand + len(ids)
        else:
            raise BodypadInputError("unknown carving path", field="path", expected="auto|incremental|full", got=str(choice))
        dt = (time.perf_counter() - t0) * 1e3
        self._cost.observe(choice, dt, work, self.stats.frames)
        self._record(choice, dt, work)
        return self._hull(ids, views, sum(active))

    def reset(self) -> None:
        """Forget the incremental state (the next frame starts from empty masks)."""
        self._active = None

    @property
    def n_cameras(self) -> int:
        return len(self.lut.tables)

    # ------------------------------------------------------------ validation
    def _check(self, masks: list[np.ndarray | None]) -> list[np.ndarray | None]:
        if len(masks) != self.n_cameras:
            raise BodypadInputError("wrong number of masks", field="masks",
                                    expected=f"{self.n_cameras} (one per camera, None = absent)", got=str(len(masks)))
        out: list[np.ndarray | None] = []
        for c, (m, t) in enumerate(zip(masks, self.lut.tables)):
            if m is None:
                out.append(None)
                continue
            m = np.asarray(m)
            if m.shape != (t.height, t.width):
                raise BodypadInputError(f"mask of camera {self.cameras[c].name!r} has the wrong size",
                                        field=f"masks[{c}]", expected=f"shape {(t.height, t.width)} (height, width)",
                                        got=f"shape {m.shape}")
            if m.dtype == np.bool_:
                m = np.ascontiguousarray(m).view(np.uint8)
            elif m.dtype == np.uint8:
                m = (m != 0).view(np.uint8) if m.max(initial=0) > 1 else np.ascontiguousarray(m)
            else:
                raise BodypadInputError("mask has the wrong dtype", field=f"masks[{c}]", expected="bool or uint8",
                                        got=str(m.dtype))
            out.append(m)
        return out

    # ----------------------------------------------------------------- state
    def _set_active(self, active: tuple[bool, ...]) -> None:
        """A new set of cameras: recompute each voxel's threshold and restart from empty masks."""
        k, mv = self.config.tolerance, self.config.min_views
        seen = np.zeros(self.lut.n_ids, np.int16)
        for a, t in zip(active, self.lut.tables):
            if a:
                seen += t.pix != t.sentinel
        np.maximum(seen - k, mv, out=seen)
        self._thr[:] = np.minimum(seen, 127)
        self._thr_min = {lv: self._thr.reshape(-1, 1 << (3 * lv)).min(axis=1) for lv in LEVELS}
        np.negative(self._thr, out=self._count)
        for s in self._sync:
            s[:] = 0
        self._hull_ids = np.zeros(0, np.int64)
        self._active = active
        self.stats.resets += 1
        if sum(active) < mv:
            log.warning("only %d camera(s) active, fewer than min_views=%d: the hull stays empty", sum(active), mv)

    # ------------------------------------------------------------ path choice
    def _changes(self, ms: list[np.ndarray | None]) -> list[tuple[np.ndarray, np.ndarray] | None]:
        """Per camera: flat pixels that turned on and off since the masks the counts reflect."""
        out: list[tuple[np.ndarray, np.ndarray] | None] = []
        for m, s, t in zip(ms, self._sync, self.lut.tables):
            if m is None:
                out.append(None)
                continue
            pts = cv2.findNonZero(cv2.bitwise_xor(m, s))
            if pts is None:
                out.append((np.zeros(0, np.int64), np.zeros(0, np.int64)))
                continue
            pts = pts.reshape(-1, 2)
            p = pts[:, 1].astype(np.int64) * t.width + pts[:, 0]
            on = m.reshape(-1)[p].view(np.bool_)
            out.append((p[on], p[~on]))
        return out

    def _incremental_work(self, changes: list) -> int:
        work = 0
        for ch, t in zip(changes, self.lut.tables):
            if ch is not None:
                for p in ch:
                    work += int((t.indptr[p + 1] - t.indptr[p]).sum())
        return work

    def _choose(self, changes: list) -> str:
        frame = self.stats.frames
        inc = self._cost.predict("incremental", self._incremental_work(changes) + len(self._hull_ids))
        full = self._cost.predict("full", self._last_candidates + len(self._hull_ids))
        if full is None:
            return "full"
        if inc is None:
            return "incremental"
        best, other = ("incremental", "full") if inc <= full else ("full", "incremental")
        pred = {"incremental": inc, "full": full}
        if frame - self._cost.last_run[other] > self._cost.refresh and pred[other] < 3 * pred[best]:
            return other
        return best

    # ----------------------------------------------------------------- paths
    def _incremental(self, ms: list[np.ndarray | None], changes: list) -> int:
        """Bring the counts and the hull list up to date with ``ms``; returns the number of vote updates."""
        per_cam = []
        for ch, t in zip(changes, self.lut.tables):
            if ch is None:
                per_cam.append(None)
                continue
            per_cam.append((_expand(t.indptr, t.voxels, ch[0]), _expand(t.indptr, t.voxels, ch[1])))
        parts = [x for pc in per_cam if pc is not None for x in pc]
        if not parts:
            return 0
        touched = np.concatenate(parts)
        if len(touched) == 0:
            return 0
        count = self._count
        before = count[touched]
        for pc in per_cam:
            if pc is not None:
                count[pc[0]] += 1
                count[pc[1]] -= 1
        after = count[touched]
        enter = np.unique(touched[(before < 0) & (after >= 0)]).astype(np.int64)
        h = self._hull_ids
        h = h[count[h] >= 0]
        if len(enter):
            h = np.insert(h, np.searchsorted(h, enter), enter)
        self._hull_ids = h
        for m, s in zip(ms, self._sync):
            if m is not None:
                np.copyto(s, m)
        return len(touched)

    def _full(self, ms: list[np.ndarray | None]) -> tuple[np.ndarray, np.ndarray, int]:
        """Recompute from the masks alone → (sorted hull ids, votes (uint8), voxels voted exactly).

        Coarse-to-fine over the levels in ``LEVELS`` (8³ then 4³ cells), then
        voxels. At every level the cameras are taken one after the other and
        a cell or voxel is dropped as soon as its votes so far plus the
        cameras still to come cannot reach its (minimum) threshold — an upper
        bound, so nothing of the hull is ever dropped.
        """
        act = [(c, t) for c, (m, t) in enumerate(zip(ms, self.lut.tables)) if m is not None]
        integ = [cv2.integral(ms[c]).reshape(-1) for c, _ in act]
        cells: np.ndarray | None = None
        prev = 0
        for lv in sorted(LEVELS, reverse=True):
            if cells is None:
                cand = None
                thr = self._thr_min[lv]
            else:
                g = 1 << (3 * (prev - lv))
                cand = ((cells[:, None] << (3 * (prev - lv))) + np.arange(g, dtype=np.int32)).reshape(-1)
                thr = self._thr_min[lv][cand]
            ub = np.zeros(len(thr), np.int8)
            for i, (c, t) in enumerate(act):
                r = t.rects[lv] if cand is None else tuple(a[cand] for a in t.rects[lv])
                ub += _rect_any(integ[i], t.width + 1, *r)
                alive = ub >= thr - (len(act) - 1 - i)
                if cand is None:
                    cand = np.flatnonzero(alive).astype(np.int32)
                else:
                    cand = cand[alive]
                ub, thr = ub[alive], thr[alive]
            cells = cand
            prev = lv
        assert cells is not None
        g = 1 << (3 * prev)
        ids = ((cells.astype(np.int64)[:, None] << (3 * prev)) + np.arange(g)).reshape(-1)
        n_voted = len(ids)
        thr = self._thr[ids]
        votes = np.zeros(len(ids), np.int8)
        for i, (c, t) in enumerate(act):
            flat = self._flat[c]
            flat[:-1] = ms[c].reshape(-1)
            votes += flat[t.pix[ids]].view(np.int8)
            alive = votes >= thr - (len(act) - 1 - i)
            ids, votes, thr = ids[alive], votes[alive], thr[alive]
        return ids, votes.view(np.uint8), n_voted

    # ---------------------------------------------------------------- output
    def _hull(self, ids: np.ndarray, views: np.ndarray, n_views: int) -> Hull:
        ijk_t = self.lut.ijk_T(ids)
        return Hull(indices=ijk_t.T, centres=self.lut.centres_T(ijk_t).T, views=views, n_views=n_views,
                    voxel_m=self.grid.voxel_m)

    def _record(self, path: str, ms: float, work: int) -> None:
        s = self.stats
        s.last_path, s.last_ms, s.last_work = path, ms, work
        s.frames += 1
        if path == "incremental":
            s.incremental_frames += 1
        elif path == "full":
            s.full_frames += 1


def _expand(indptr: np.ndarray, voxels: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Concatenated CSR lists of pixels ``p`` → (sum of lengths,) voxel ids (uint32)."""
    if len(p) == 0:
        return voxels[:0]
    starts = indptr[p]
    lens = indptr[p + 1] - starts
    ends = np.cumsum(lens)
    tot = int(ends[-1])
    if tot == 0:
        return voxels[:0]
    offs = np.repeat(starts - (ends - lens), lens) + np.arange(tot, dtype=np.int32)
    return voxels[offs]


def _rect_any(integral: np.ndarray, w1: int, u0: np.ndarray, v0: np.ndarray, u1: np.ndarray,
              v1: np.ndarray) -> np.ndarray:
    """Inclusive rectangles (K,) int16 each → (K,) int8, 1 if the mask has a foreground pixel inside.

    ``integral`` is the flattened (H + 1, W + 1) integral image of the mask, ``w1 = W + 1``.
    """
    a0 = u0.astype(np.int32)
    a1 = u1.astype(np.int32) + 1
    b0 = v0.astype(np.int32) * w1
    b1 = (v1.astype(np.int32) + 1) * w1
    s = integral[b1 + a1] - integral[b0 + a1] - integral[b1 + a0] + integral[b0 + a0]
    return (s > 0).view(np.int8)


def brute_force_hull(cameras: CameraGroup, grid: VoxelGridSpec, masks: list[np.ndarray | None], *,
                     tolerance: int = 0, min_views: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Reference carving with no tables: project every voxel centre into every camera, apply the rule.

    Returns ((M, 3) int32 indices in C order of (i, j, k), (M,) uint8 votes).
    Slow (seconds at 20 mm): for tests and ``bodypad bench``'s naive baseline.
    """
    centres = grid.centres()
    seen = np.zeros(len(centres), np.int16)
    votes = np.zeros(len(centres), np.int16)
    for cam, m in zip(cameras, masks):
        if m is None:
            continue
        w, h = cam.size
        p = project_pixels(cam, centres)
        ok = p < w * h
        seen += ok
        votes[ok] += np.asarray(m).reshape(-1)[p[ok]] != 0
    keep = votes >= np.maximum(seen - tolerance, min_views)
    sx, sy, sz = grid.shape
    idx = np.flatnonzero(keep)
    ijk = np.stack(np.unravel_index(idx, (sx, sy, sz)), axis=1).astype(np.int32)
    return ijk, votes[keep].astype(np.uint8)


def default_grid(rig: Rig, config: CarveConfig | None = None) -> VoxelGridSpec:
    """The voxel grid for a rig: ``config.bounds`` if set, else from the rig.

    - A rig whose ``metadata`` has ``play_volume = [[xlo, ylo, zlo], [xhi, yhi, zhi]]``
      (the synthetic world writes it: about 2 × 2 × 2.2 m around its centre) uses it.
    - Otherwise (an imported rig) the volume is derived from the cameras: the
      box around the floor region (z = 0, world z up) whose points are seen by at least
      n − 1 cameras (all of them for n ≤ 2) both at the floor and at 1 m, from
      z = 0 up to ``config.height_m``.
    """
    from bodypad.pipeline.carve_volume import volume_from_cameras

    config = config if config is not None else CarveConfig()
    if config.bounds is not None:
        lo, hi = config.bounds
    elif isinstance(rig.metadata.get("play_volume"), (list, tuple)):
        lo, hi = (tuple(float(x) for x in v) for v in rig.metadata["play_volume"])  # type: ignore[union-attr]
    else:
        lo, hi = volume_from_cameras(CameraGroup.from_rig(rig), height_m=config.height_m)
    return VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=config.voxel_m)
