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
- **full**: recompute from the masks alone, coarse-to-fine: runs of 8 blocks,
  blocks of 8³ and then cells of 4³ voxels are kept only if enough cameras have a foreground pixel in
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

import functools
import logging
import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from bodypad.camera import CameraGroup
from bodypad.errors import BodypadInputError
from bodypad.models.camera import Rig
from bodypad.models.config.carve import CarveConfig
from bodypad.models.config.segment import ShadowConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.carve_choice import PathChooser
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
    auto_choices: dict[str, int] = field(default_factory=lambda: {"incremental": 0, "full": 0})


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

    lut:
        Tables already built for the same cameras and grid (shared, read-only), e.g. by another carver.

    Raises :class:`bodypad.errors.ResourceLimitError` at construction when
    the tables would exceed ``config.max_memory_mb``.
    """

    def __init__(self, cameras: CameraGroup, grid: VoxelGridSpec, config: CarveConfig | None = None, *,
                 lut: CarveLUT | None = None) -> None:
        self.cameras = cameras
        self.grid = grid
        self.config = config if config is not None else CarveConfig()
        if len(cameras) > 100:
            raise BodypadInputError("too many cameras for the carver", expected="at most 100", got=str(len(cameras)))
        if lut is not None and (lut.grid != grid or len(lut.tables) != len(cameras)):
            raise BodypadInputError("the given carving tables were built for another grid or rig", field="lut")
        self.lut: CarveLUT = lut if lut is not None else build_lut(cameras, grid,
                                                                   max_memory_mb=self.config.max_memory_mb)
        n = self.lut.n_ids
        self._count = np.zeros(n, np.int8)
        self._thr = np.zeros(n, np.int8)
        self._thr_min: dict[int, np.ndarray] = {}
        self._active: tuple[bool, ...] | None = None
        self._sync = [np.zeros((t.height, t.width), np.uint8) for t in self.lut.tables]
        self._hull_ids = np.zeros(0, np.int64)
        self._stack = np.zeros(self.lut.sentinel + 1, np.uint8)  # all cameras' masks, flat, + background
        self._integ = np.zeros(self.lut.integral_size, np.int32)  # all cameras' integral images, flat
        self._xor = [np.zeros((t.height, t.width), np.uint8) for t in self.lut.tables]
        self._chooser = PathChooser()
        self._high: tuple[float, np.ndarray] | None = None  # (height, per-id bool: centre z >= height)
        self._need: np.ndarray | None = None  # per id: votes the cross-view check needs (see _set_active)
        self._need_views = -1
        self._last_voted = 0
        self._mean_list = sum(len(t.voxels) for t in self.lut.tables) / max(1, self.lut.sentinel)
        self._nb = None   # carve.kernels: the compiled walk and check (bodypad.pipeline._carve_nb)
        if LEVELS == (4, 3, 2):   # the levels the compiled walk is written for
            from bodypad.pipeline.kernel_choice import load_compiled

            self._nb = load_compiled(self.config.kernels, "bodypad.pipeline._carve_nb", "carving loops",
                                     field="carve.kernels", plain="numpy")
        self._out_ids = np.empty(1 << 16, np.int64)   # the compiled walk's output (grown when a hull needs it)
        self._out_votes = np.empty(1 << 16, np.uint8)
        self.stats = CarveStats(lut_build_s=self.lut.build_s, lut_mb=self.lut.mb)
        self.stats.state_mb = (self._count.nbytes + self._thr.nbytes + sum(s.nbytes for s in self._sync)
                               + self._stack.nbytes + self._integ.nbytes) / 1e6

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
        changed = 0
        if choice == "auto" and not self._chooser.needs_count():
            choice = "full"
            self.stats.auto_choices["full"] += 1
        elif choice != "full":
            changed = self._xor_sync(ms)
        if choice == "auto":
            choice = self._chooser.choose(frame=self.stats.frames, changed_pixels=changed,
                                          hull_size=len(self._hull_ids), full_voted=self._last_voted,
                                          mean_list=self._mean_list)
            self.stats.auto_choices[choice] += 1
        updates = 0
        if choice == "incremental":
            updates = self._incremental(ms, self._changes(ms))
            ids = self._hull_ids
            views = (self._count.take(ids) + self._thr.take(ids)).astype(np.uint8)
            work = updates + len(ids)
        elif choice == "full":
            ids, views, voted = self._full(ms)
            self._last_voted = voted
            work = voted + len(ids)
        else:
            raise BodypadInputError("unknown carving path", field="path", expected="auto|incremental|full", got=str(choice))
        dt = (time.perf_counter() - t0) * 1e3
        self._chooser.observe(choice, dt, work, self.stats.frames, changed_pixels=changed, updates=updates)
        self._record(choice, dt, work)
        return self._hull(ids, views, sum(active))

    def rescue_shadows(self, masks: list[np.ndarray | None], shadows: list[np.ndarray | None],
                       config: ShadowConfig | None = None) -> tuple[list[np.ndarray | None], int]:
        """Cross-view check of the shadow test: give back shadow-removed pixels the other views see body behind.

        With ``config`` (the segmenter's :class:`ShadowConfig`, default its
        defaults; nothing is done when its ``cross_view`` is off): a pixel of
        camera ``v`` that the shadow test removed (``shadows[v]``, (H, W) bool,
        or None) and that lies within ``cross_view_band_px`` (at 640 px width,
        scaled; a disc) of ``v``'s mask is put back into the mask when some
        voxel on its ray (one whose centre projects onto it) would be in the
        hull with ``v``'s vote — with tolerance 0: every *other* camera that
        sees it calls it foreground —, at least ``cross_view_min_views`` other
        cameras vote for it, and its centre is at least
        ``cross_view_min_height_m`` above the floor (world z). A dark limb over a bright floor has a
        shadow's colour (the broad man's occluded knee, docs/segmentation.md);
        a shadow lies on the floor, and what the other views support along its
        ray is the fat three-view hull round the feet, low down (on the broad
        man's session 90 % of such support was below 0.33 m, 90 % of the body's
        above 0.53 m). All cameras are checked against the masks as given (the
        order does not matter).

        :return: (masks, pixels given back in all); a camera's mask is a new
            array only where pixels were given back, the others are ``masks``' own.
        """
        ms = self._check(masks)
        if len(shadows) != len(ms):
            raise BodypadInputError("wrong number of shadow masks", field="shadows",
                                    expected=f"{len(ms)} (one per camera, None = none)", got=str(len(shadows)))
        cfg = config if config is not None else ShadowConfig()
        todo = [c for c, (m, sh) in enumerate(zip(ms, shadows)) if m is not None and sh is not None]
        out: list[np.ndarray | None] = list(masks)
        if not todo or not cfg.cross_view:
            return out, 0
        min_views, min_height_m = cfg.cross_view_min_views, cfg.cross_view_min_height_m
        active = tuple(m is not None for m in ms)
        if active != self._active:
            self._set_active(active)
        lut = self.lut
        near: dict[int, np.ndarray] = {}
        for v in todo:
            m = ms[v]
            sh = np.asarray(shadows[v])
            sh = sh if sh.dtype == np.bool_ else sh != 0
            if sh.shape != m.shape:  # type: ignore[union-attr]
                raise BodypadInputError(f"shadow mask of camera {self.cameras[v].name!r} has the wrong size",
                                        field=f"shadows[{v}]", expected=f"shape {m.shape}", got=f"shape {sh.shape}")  # type: ignore[union-attr]
            if self._nb is not None:
                near[v] = sh   # the compiled check finds the band's pixels itself
                continue
            p = _near_mask(m, sh, cfg.cross_view_band_px * lut.tables[v].width / 640.0)  # type: ignore[arg-type]
            if len(p):
                near[v] = p
        if not near:
            return out, 0
        # the other views' votes from the full path's flat copy of all masks (absent cameras' parts stay
        # empty, see _set_active); the carve that follows rewrites it from its own masks before reading it
        stack = self._stack
        for m, t in zip(ms, lut.tables):
            if m is not None:
                np.copyto(stack[t.offset:t.offset + t.width * t.height], m.reshape(-1))
        given = 0
        need_all = self._need_table(min_views)
        high = self._high_table(min_height_m) if min_height_m > self.grid.lo[2] else None
        if self._nb is not None:
            return self._rescue_compiled(ms, masks, near, need_all, high, cfg.cross_view_band_px, out)
        for v, p in near.items():
            t = lut.tables[v]
            ids, ends = _expand(t.indptr, t.voxels, p, ends=True)  # ends: the pixel each list entry is of
            if len(ids) == 0:
                continue
            # votes of the other cameras, culled camera by camera (most of the rays' voxels are outside the
            # body in the first other view already): kept are the voxels only this view's vote is missing for
            need = need_all.take(ids)
            others = [c for c, mc in enumerate(ms) if mc is not None and c != v]
            ok, _ = _cull(others, need, None, lambda c, sel: stack.take(
                lut.pix[c].take(ids if sel is None else ids.take(sel))).view(np.int8))
            if len(ok) and high is not None:
                ok = ok[high.take(ids.take(ok))]
            if len(ok) == 0:
                continue
            back = np.unique(p.take(np.searchsorted(ends, ok, side="right")))
            new = np.array(masks[v], dtype=bool, copy=True)
            new.reshape(-1)[back] = True
            out[v] = new
            given += len(back)
        return out, given

    def _rescue_compiled(self, ms: list[np.ndarray | None], masks: list, shadows: dict[int, np.ndarray],
                         need: np.ndarray, high: np.ndarray | None, band_px: float,
                         out: list[np.ndarray | None]) -> tuple[list[np.ndarray | None], int]:
        """:meth:`rescue_shadows`' band and votes compiled (``carve.kernels``), view by view over the box of its
        shadow pixels: the same pixels given back."""
        lut, given = self.lut, 0
        use_high = high is not None
        hi = high if high is not None else np.zeros(1, np.bool_)
        for v, sh in shadows.items():
            x, y, bw, bh = cv2.boundingRect(sh.view(np.uint8))
            if bw == 0:
                continue
            t = lut.tables[v]
            dy, dx = _disc_offsets(max(1, int(round(band_px * t.width / 640.0))))
            others = np.array([c for c, mc in enumerate(ms) if mc is not None and c != v], np.int64)
            buf = np.empty(bw * bh, np.int64)
            n = self._nb.rescue_view(ms[v], np.ascontiguousarray(sh).view(np.uint8), x, y, x + bw, y + bh, dy, dx,
                                     t.indptr, t.voxels, lut.pix, self._stack, others, need, hi, use_high, buf)
            if n == 0:
                continue
            new = np.array(masks[v], dtype=bool, copy=True)
            new.reshape(-1)[buf[:n]] = True
            out[v] = new
            given += n
        return out, given

    def _need_table(self, min_views: int) -> np.ndarray:
        """Per voxel id (int8): the other cameras' votes the cross-view check needs, ``max(thr - 1, min_views)``
        (the hull's threshold less the checked view's own vote); kept until the active cameras change."""
        if self._need is None or self._need_views != min_views:
            self._need = np.maximum(self._thr - 1, min_views).astype(np.int8)
            self._need_views = min_views
        return self._need

    def _high_table(self, min_height_m: float) -> np.ndarray:
        """Per voxel id (bool): its centre is at least ``min_height_m`` above the floor (world z) — the value
        :meth:`CarveLUT.ijk_and_centres` gives, compared the same way; built once per height."""
        if self._high is None or self._high[0] != min_height_m:
            self._high = (min_height_m, self.lut.z_at_least(min_height_m))
        return self._high[1]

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
        for c, a in enumerate(active):
            if a:
                seen += self.lut.pix[c] != self.lut.sentinel
        np.maximum(seen - k, mv, out=seen)
        self._thr[:] = np.minimum(seen, 127)
        self._thr_min = {lv: self._thr.reshape(-1, 1 << (3 * lv)).min(axis=1) for lv in LEVELS}
        np.negative(self._thr, out=self._count)
        for s in self._sync:
            s[:] = 0
        self._stack[:] = 0  # absent cameras keep empty images: no votes, no rectangle hits
        self._integ[:] = 0
        self._hull_ids = np.zeros(0, np.int64)
        self._need = None
        self._active = active
        self.stats.resets += 1
        if sum(active) < mv:
            log.warning("only %d camera(s) active, fewer than min_views=%d: the hull stays empty", sum(active), mv)

    # ------------------------------------------------------------ path choice
    def _xor_sync(self, ms: list[np.ndarray | None]) -> int:
        """XOR each mask with the one the counts reflect (kept in ``_xor``) → number of changed pixels."""
        n = 0
        for m, s, x in zip(ms, self._sync, self._xor):
            if m is not None:
                cv2.bitwise_xor(m, s, dst=x)
                n += cv2.countNonZero(x)
        return n

    def _changes(self, ms: list[np.ndarray | None]) -> list[tuple[np.ndarray, np.ndarray] | None]:
        """Per camera, from ``_xor``: flat pixels that turned on and that turned off."""
        out: list[tuple[np.ndarray, np.ndarray] | None] = []
        for m, x, t in zip(ms, self._xor, self.lut.tables):
            if m is None:
                out.append(None)
                continue
            pts = cv2.findNonZero(x)
            if pts is None:
                out.append((np.zeros(0, np.int64), np.zeros(0, np.int64)))
                continue
            pts = pts.reshape(-1, 2)
            p = pts[:, 1].astype(np.int64) * t.width + pts[:, 0]
            on = m.reshape(-1)[p].view(np.bool_)
            out.append((p[on], p[~on]))
        return out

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
        before = count.take(touched)
        for pc in per_cam:  # a voxel lies on one pixel per camera: no index repeats within a camera
            if pc is not None:
                for idx, step in ((pc[0], 1), (pc[1], -1)):
                    if len(idx):
                        v = count.take(idx)
                        v += np.int8(step)
                        count.put(idx, v)
        after = count.take(touched)
        enter = np.unique(touched[(before < 0) & (after >= 0)]).astype(np.int64)
        h = self._hull_ids
        h = h[count.take(h) >= 0]
        if len(enter):
            h = np.insert(h, np.searchsorted(h, enter), enter)
        self._hull_ids = h
        for m, s in zip(ms, self._sync):
            if m is not None:
                np.copyto(s, m)
        return len(touched)

    def _full(self, ms: list[np.ndarray | None]) -> tuple[np.ndarray, np.ndarray, int]:
        """Recompute from the masks alone → (sorted hull ids, votes (uint8), voxels voted exactly).

        Coarse-to-fine over the levels in ``LEVELS`` (runs of 8 blocks, 8³ blocks, 4³ cells), then
        voxels: a cell survives if the cameras with a foreground pixel in its
        rectangle could reach its smallest voxel threshold — an upper bound
        of every voxel's votes, so nothing of the hull is ever dropped.
        Absent cameras' images stay empty (see :meth:`_set_active`).
        """
        lut = self.lut
        for m, t in zip(ms, lut.tables):
            if m is not None:
                hw = t.width * t.height
                np.copyto(self._stack[t.offset:t.offset + hw], m.reshape(-1))
                n_int = (t.width + 1) * (t.height + 1)
                cv2.integral(m, sum=self._integ[t.integral_offset:t.integral_offset + n_int]
                             .reshape(t.height + 1, t.width + 1))
        integ = self._integ
        act = [c for c, m in enumerate(ms) if m is not None]
        if self._nb is not None:
            return self._full_compiled(act)
        levels = sorted(LEVELS, reverse=True)
        top = levels[0]
        cor_top = lut.corners[top]
        cells, _ = _cull(act, self._thr_min[top], None, lambda c, sel: _rect_hits(
            integ, cor_top[c] if sel is None else cor_top[c].take(sel, axis=1)))
        prev = top
        for lv in levels[1:]:  # children of the surviving cells, as (K, g) blocks
            g = 1 << (3 * (prev - lv))
            thr = self._thr_min[lv].reshape(-1, g).take(cells, axis=0)
            hits = np.zeros(thr.shape, np.int8)
            for c in act:
                hits += _rect_hits(integ, lut.corners[lv][c].reshape(4, -1, g).take(cells, axis=1))
            pos = np.flatnonzero(hits >= thr)
            cells = (cells.take(pos >> (3 * (prev - lv))) << (3 * (prev - lv))) + (pos & (g - 1)).astype(np.int32)
            prev = lv
        g = 1 << (3 * prev)
        n_voted = len(cells) * g
        thr = self._thr.reshape(-1, g).take(cells, axis=0)
        votes = np.zeros(thr.shape, np.int8)
        for c in act:
            votes += self._stack.take(lut.pix[c].reshape(-1, g).take(cells, axis=0)).view(np.int8)
        pos = np.flatnonzero(votes >= thr)
        ids = (cells.take(pos >> (3 * prev)).astype(np.int64) << (3 * prev)) + (pos & (g - 1))
        return ids, votes.reshape(-1)[pos].view(np.uint8), n_voted

    def _full_compiled(self, act: list[int]) -> tuple[np.ndarray, np.ndarray, int]:
        """:meth:`_full`'s walk compiled (``carve.kernels``), from the images it has just copied: the same ids,
        votes and count."""
        lut, thr_min = self.lut, self._thr_min
        a = np.asarray(act, np.int64)
        ids, votes = self._out_ids, self._out_votes
        while True:
            nh, nv = self._nb.full_hull(a, self._integ, lut.corners[4], lut.corners[3], lut.corners[2], thr_min[4],
                                        thr_min[3], thr_min[2], self._thr, self._stack, lut.pix, ids, votes)
            if nh <= len(ids):
                return ids[:nh].copy(), votes[:nh].copy(), int(nv)
            # too small: the walk again with room for this hull. The kept buffers grow to at most _OUT_CAP
            # entries; a larger hull (a flooded view while the background is learnt: nearly every voxel)
            # gets buffers of its own, freed with the frame, not kept for the session.
            size = 2 * nh if 2 * nh <= _OUT_CAP else nh
            ids, votes = np.empty(size, np.int64), np.empty(size, np.uint8)
            if size <= _OUT_CAP:
                self._out_ids, self._out_votes = ids, votes

    # ---------------------------------------------------------------- output
    def _hull(self, ids: np.ndarray, views: np.ndarray, n_views: int) -> Hull:
        ijk, centres = self.lut.ijk_and_centres(ids, self._nb)
        return Hull(indices=ijk, centres=centres, views=views, n_views=n_views, voxel_m=self.grid.voxel_m)

    def _record(self, path: str, ms: float, work: int) -> None:
        s = self.stats
        s.last_path, s.last_ms, s.last_work = path, ms, work
        s.frames += 1
        if path == "incremental":
            s.incremental_frames += 1
        elif path == "full":
            s.full_frames += 1


def _near_mask(mask: np.ndarray, shadow: np.ndarray, band: float) -> np.ndarray:
    """Flat indices of ``shadow`` pixels outside ``mask`` (uint8 0/1) within ``band`` px of it (a disc);
    the mask is dilated only round the shadow pixels' box."""
    x, y, bw, bh = cv2.boundingRect(shadow.view(np.uint8))
    if bw == 0:
        return np.zeros(0, np.int64)
    h, w = mask.shape
    r = max(1, int(round(band)))
    x0, y0, x1, y1 = max(0, x - r), max(0, y - r), min(w, x + bw + r), min(h, y + bh + r)
    k = _disc(r)
    crop = mask[y0:y1, x0:x1]
    cand = cv2.bitwise_and(cv2.subtract(cv2.dilate(crop, k), crop), shadow[y0:y1, x0:x1].view(np.uint8))
    pts = cv2.findNonZero(cand)
    if pts is None:
        return np.zeros(0, np.int64)
    pts = pts.reshape(-1, 2)
    return (pts[:, 1].astype(np.int64) + y0) * w + (pts[:, 0] + x0)


@functools.lru_cache(maxsize=8)
def _disc(r: int) -> np.ndarray:
    """OpenCV's elliptic structuring element of radius ``r`` (a disc), made once per radius (read-only)."""
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    k.flags.writeable = False
    return k


_OUT_CAP = 1 << 20
"""Entries (9 bytes each) the compiled walk's kept output buffers may grow to: ~40x the player's hull at 20 mm."""


@functools.lru_cache(maxsize=8)
def _disc_offsets(r: int) -> tuple[np.ndarray, np.ndarray]:
    """(dy, dx) int64 offsets of :func:`_disc` (r)'s pixels from its centre (the centre included; shared: not to
    be written, and writeable only because numba compiles read-only arrays as another type)."""
    ys, xs = np.nonzero(_disc(r))
    return (ys - r).astype(np.int64), (xs - r).astype(np.int64)


def _expand(indptr: np.ndarray, voxels: np.ndarray, p: np.ndarray, *, ends: bool = False):
    """Concatenated CSR lists of pixels ``p`` → (sum of lengths,) voxel ids (uint32); with ``ends``, also
    the (len(p),) cumulative list lengths (entry ``e`` is of pixel ``p[searchsorted(ends, e, 'right')]``)."""
    if len(p) == 0:
        return (voxels[:0], np.zeros(0, np.int64)) if ends else voxels[:0]
    starts = indptr.take(p)
    lens = indptr.take(p + 1) - starts
    cum = np.cumsum(lens)
    tot = int(cum[-1])
    if tot == 0:
        return (voxels[:0], cum) if ends else voxels[:0]
    offs = np.repeat(starts - (cum - lens), lens) + np.arange(tot, dtype=np.int32)
    return (voxels.take(offs), cum) if ends else voxels.take(offs)


def _rect_hits(integral: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """(4, ...) int32 integral-image corners → (...) int8, 1 where the rectangle holds a foreground pixel."""
    s = integral.take(corners[0]) - integral.take(corners[1]) - integral.take(corners[2]) + integral.take(corners[3])
    return (s > 0).view(np.int8)


def _cull(cameras: list[int], thr: np.ndarray, sel: np.ndarray | None, vote) -> tuple[np.ndarray, np.ndarray]:
    """Vote camera by camera, dropping items that can no longer reach ``thr``.

    ``sel`` (K,) ids of the items (None = all ``len(thr)`` of them, in order);
    ``vote(c, sel)`` → (K,) int8 0/1 votes of camera ``c`` for items ``sel``.
    An item is dropped as soon as its votes so far plus the cameras still to
    come fall below its threshold, so the survivors are exactly the items
    with votes ≥ thr. Returns (surviving ids, their votes int8).
    """
    votes = np.zeros(len(thr), np.int8)
    left = len(cameras)
    for c in cameras:
        left -= 1
        votes += vote(c, sel)
        alive = np.flatnonzero(votes >= thr - left)
        sel = alive.astype(np.int32) if sel is None else sel.take(alive)
        votes, thr = votes.take(alive), thr.take(alive)
    if sel is None:
        sel = np.arange(len(thr), dtype=np.int32)
    return sel, votes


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
