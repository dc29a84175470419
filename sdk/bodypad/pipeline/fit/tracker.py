"""The tracker: one hull per frame → 15 points, confidences, state and voxel labels.

It runs the paper's hierarchy (METHOD §5) every frame — global cube →
head → neck and pelvis → torso cylinder and radius → shoulders → elbows →
hands; hips → knees → feet — each step with its estimation, refinement and
validation, then the body-part constraints the paper names as future work
(bone lengths held once learnt, joint limits, no impossible jumps).
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bodypad.models.config.fit import FitConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.models.skeleton import JOINT_NAMES
from bodypad.pipeline.fit import limbs as lb
from bodypad.pipeline.fit import torso as ts
from bodypad.pipeline.fit.geometry import Nearby, cross3, in_sphere, offsets, unit
from bodypad.pipeline.fit.init import facing_from_arms, facing_from_feet, initial_guess
from bodypad.pipeline.fit.model import JOINT_GIRTH, LIMBS, PART_INDEX, BodyModel, J
from bodypad.pipeline.types import FitResult, Hull

__all__ = ["Tracker", "kernels_for"]

log = logging.getLogger(__name__)


def kernels_for(choice: str) -> lb.Kernels:
    """The fitter's per-voxel loops for ``fit.kernels``: numpy's, or their compiled twin (numba; the same bits).

    ``"auto"`` falls back to numpy, with a warning, when numba cannot be imported; ``"compiled"`` raises
    :class:`bodypad.errors.ConfigError` then. The first call compiles the loops (a few seconds, once: numba
    caches the machine code beside the module) on tiny inputs, so no frame pays for it.
    """
    if choice == "numpy":
        return lb.NUMPY
    try:
        from bodypad.pipeline.fit.compiled import CompiledKernels, warm_up
    except ImportError as e:
        if choice == "compiled":
            from bodypad.errors import ConfigError

            raise ConfigError(f"the compiled fitter loops need numba, which cannot be imported ({e}); install it "
                              "(pip install numba) or set fit.kernels to 'numpy' or 'auto'", field="fit.kernels",
                              expected="'numpy' or 'auto' without numba", got="'compiled'") from e
        log.warning("fit.kernels 'auto': numba cannot be imported (%s); the fitter's loops run on numpy "
                    "(the same results, ~3 ms a frame slower)", e)
        return lb.NUMPY
    # numba compiles the loops on a machine's first run (15-20 s; later runs load them in 1-2 s): say so then
    notice = threading.Timer(2.0, log.warning, ("compiling the fitter's loops (first run only, 15-20 s; "
                                                "numba caches them for later runs)",))
    notice.daemon = True
    notice.start()
    try:
        warm_up()
    finally:
        notice.cancel()
    return CompiledKernels()

NJ = len(JOINT_NAMES)
_SWAP = [(J[n], J["right_" + n[5:]]) for n in JOINT_NAMES if n.startswith("left_")]
_MIRROR = {"left_arm": "right_arm", "right_arm": "left_arm", "left_leg": "right_leg", "right_leg": "left_leg"}


@dataclass
class _State:
    """What the tracker carries from frame to frame (all metres, world)."""

    joints: np.ndarray
    cs: np.ndarray
    lateral: np.ndarray  # unit, towards the player's left
    head_count: int
    t: float
    fresh: bool = True  # the first frame after (re-)initialisation
    dirs: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    disp: np.ndarray = field(default_factory=lambda: np.zeros((NJ, 3)))
    facing: float = 0.0  # decaying sum of front/back votes (positive: the lateral's sign is right)
    held: np.ndarray = field(default_factory=lambda: np.zeros(NJ, np.int64))  # frames each joint's jump was held back
    floor_z: float = -np.inf  # the hull's lowest voxel at initialisation (the floor)
    tangent_bias: float = 0.0  # the line's learnt turn from the tangents, degrees (lateral_tangent_bias_s)
    yaw_rate: float = 0.0  # the lateral's turn about the vertical, rad/s (orientation_predict)
    t0: float = 0.0  # when the track was (re-)initialised


def _spread_labels(sub_labels: np.ndarray, keep: np.ndarray, m: int) -> np.ndarray:
    """(m,) labels of all voxels from those of the kept ones (``keep`` sorted indices, ``sub_labels`` theirs).

    Voxels are in grid order, so a skipped voxel takes the label of the kept one just before it (the first
    kept one's before it): ``sub_labels[max(searchsorted(keep, i, 'right') - 1, 0)]``, as runs.
    """
    runs = np.diff(keep, append=m)
    runs[0] += keep[0]
    return np.repeat(sub_labels, runs)


class Tracker:
    """Fits the body model to one voxel hull per frame and tracks it.

    Parameters
    ----------
    config:
        The fitting thresholds.
    grid:
        The voxel grid the hulls come from (its voxel size sets bin widths).
    cameras:
        Optional: the cameras the hulls were carved from (:class:`bodypad.camera.Camera` objects or an (K, 3)
        array of their centres, world). With them the torso's left-right direction comes from the
        cameras' silhouette edges (``fit.lateral_from = "tangents"``) instead of the hull's least-squares line,
        which a 4-view hull turns by 6–11°.

    Examples
    --------
    >>> tr = Tracker(FitConfig(), grid)            # doctest: +SKIP
    >>> res = tr.update(hull, t=0.04)               # doctest: +SKIP
    >>> res.state, res.joints.shape                 # doctest: +SKIP
    ('tracked', (15, 3))
    """

    def __init__(self, config: FitConfig, grid: VoxelGridSpec, cameras: Any = None) -> None:
        self.config = config
        self.grid = grid
        cams = None if cameras is None else np.asarray([getattr(c, "centre", c) for c in cameras], np.float64)
        self._cams = cams.reshape(-1, 3) if cams is not None and cams.size else None  # (K, 3) centres
        objs = list(cameras) if cameras is not None and not isinstance(cameras, np.ndarray) else []
        self._cameras = objs if objs and all(hasattr(c, "project") for c in objs) else None  # for the cover
        self.model: BodyModel | None = None
        self._state: _State | None = None
        self._bad = 0
        self._frame = 0
        self._stride = 1.0
        self._kern = kernels_for(config.kernels)
        if config.phantom_cover and self._kern is not lb.NUMPY:  # compile the cover's loops now, not in a frame
            from bodypad.pipeline.fit._cover_nb import warm_up

            warm_up()

    def reset(self) -> None:
        """Forget the player: the next hull initialises a new body model."""
        self.model = None
        self._state = None
        self._bad = 0
        self._frame = 0

    # ------------------------------------------------------------------ API
    def update(self, hull: Hull, t: float) -> FitResult:
        """Fit one frame.

        ``hull``: the frame's occupied voxels; ``t``: its time, seconds.
        Returns a :class:`FitResult` whose ``joints`` (15, 3) are NaN unless
        ``state == "tracked"``.
        """
        m = len(hull)
        nan = np.full((NJ, 3), np.nan)
        if m < self.config.min_voxels:
            self._state = None
            self._bad = 0
            return FitResult(False, nan, np.zeros(NJ), np.full(m, -1, np.int8), "empty")
        pts = np.asarray(hull.centres, dtype=np.float64)
        if self._state is None:
            st = self._initialise(pts, t)
            if st is None:
                return FitResult(False, nan, np.zeros(NJ), np.full(m, -1, np.int8), "lost")
            self._state = st
        elif self._frame % self.config.recheck_every == 0:
            # beyond the paper: while the player stands upright, the upright-stance guess must agree with the track
            g = initial_guess(pts, self.config, self.model, stature_tolerance=0.04, voxel_m=self.grid.voxel_m)
            if g is not None and np.linalg.norm(g.head - self._state.joints[J["head"]]) > self.config.recheck_distance_m:
                log.debug("track disagrees with the upright stance by %.2f m: re-initialising",
                          float(np.linalg.norm(g.head - self._state.joints[J["head"]])))
                st = self._initialise(pts, t)
                if st is not None:
                    self._state = st
        self._frame += 1
        cover = self._phantom_cover(hull, pts)  # None, or the voxels to fit (phantom volume out)
        n = m if cover is None else len(cover)
        keep = self._subset(n)
        self._stride = n / len(keep) if keep is not None else 1.0
        sub = pts if cover is None else pts[cover]
        sub = sub[keep] if keep is not None else sub
        joints, conf, sub_labels, ok = self._fit(sub, t)
        labels = sub_labels if keep is None else _spread_labels(sub_labels, keep, n)
        if cover is not None:
            labels, fitted = np.full(m, -1, np.int8), labels
            labels[cover] = fitted
        if not ok:
            self._bad += 1
            if self._bad >= self.config.lost_after_frames:
                self._state = None
                self._bad = 0
            return FitResult(False, nan, conf, labels, "lost")
        self._bad = 0
        return FitResult(True, joints, conf, labels, "tracked")

    def _phantom_cover(self, hull: Hull, pts: np.ndarray) -> np.ndarray | None:
        """Sorted indices of the voxels the silhouettes need near the last frame's skeleton (``fit.phantom_cover``,
        :mod:`bodypad.pipeline.fit.cover`), or None (all of them: the option off, no cameras, no tracked frame)."""
        st = self._state
        if not self.config.phantom_cover or self._cameras is None or st is None or not np.isfinite(st.joints).all():
            return None
        from bodypad.pipeline.fit.cover import phantom_free
        from bodypad.pipeline.fit.labels import part_radii

        near = self.config.phantom_cover_near_m
        keep = phantom_free(self._cameras, pts, hull.indices, float(hull.voxel_m), st.joints,
                            radii=part_radii(self.model), cell=self.config.phantom_cover_cell,
                            grow=self.config.phantom_cover_grow, near_m=near if near > -1 else -np.inf,
                            compiled=self._kern is not lb.NUMPY)
        idx = np.flatnonzero(keep)
        return idx if len(idx) >= self.config.min_voxels else None

    def _subset(self, m: int) -> np.ndarray | None:
        """Sorted indices of an even random subset of at most ``max_points`` of ``m`` voxels, or None (all);
        on a grid finer than ``fit_voxel_m``, of about that density (``m · (voxel / fit_voxel)³``).

        Random rather than strided: voxels come in grid order, so every k-th voxel
        would keep whole stripes of the grid and drop others.
        """
        n = self.config.max_points
        fv, v = self.config.fit_voxel_m, float(self.grid.voxel_m)
        if fv > 0 and v < fv:
            n = min(n, max(self.config.min_voxels, int(np.ceil(m * (v / fv) ** 3))))
        if m <= n:
            return None
        rng = np.random.default_rng(self._frame)
        return np.sort(rng.choice(m, n, replace=False))

    # ------------------------------------------------------------ init
    def _initialise(self, pts: np.ndarray, t: float) -> _State | None:
        cfg = self.config
        g = initial_guess(pts, cfg, self.model, voxel_m=self.grid.voxel_m)
        if g is None:
            return None
        if self.model is None or abs(self.model.stature - g.stature) > 0.1 * self.model.stature:
            self.model = BodyModel.from_stature(g.stature, learn_frames=cfg.learn_frames,
                                                proportions=cfg.proportions)
        md = self.model
        axis_down = unit(g.pelvis - g.neck, fallback=np.array([0.0, 0.0, -1.0]))
        free = np.ones(len(pts), bool) & ~in_sphere(pts, g.head, md.head_r)
        shape = ts.measure_torso(pts, free, g.neck, axis_down, md.torso_length.value,
                                 gate_radius=0.3, bin_m=self.grid.voxel_m)
        lat = shape.lateral
        sign = facing_from_feet(pts, g.floor_z, lat, g.pelvis)
        if sign == 0 and cfg.facing_from_arms:
            sign = facing_from_arms(pts, lat, g.pelvis)
        if sign < 0:
            lat = -lat
        joints = np.zeros((NJ, 3))
        joints[J["head"]] = g.head
        joints[J["neck"]] = g.neck
        joints[J["pelvis"]] = g.pelvis
        self._place_roots(joints, lat, axis_down)
        for name, (r, mname, e) in LIMBS.items():
            L1, L2, _, _ = md.limb(name)
            d = axis_down
            if name.endswith("arm"):
                side = lat if name.startswith("left") else -lat
                d = unit(side + axis_down * 1.5)
            joints[J[mname]] = joints[J[r]] + d * L1
            joints[J[e]] = joints[J[mname]] + d * L2
        st = _State(joints=joints, cs=g.torso_centre, lateral=lat,
                    head_count=int(in_sphere(pts, g.head, md.head_r).sum()), t=t, fresh=True, floor_z=g.floor_z,
                    t0=t)
        log.debug("initialised: stature %.3f m, facing sign %+.0f", g.stature, sign)
        return st

    def _place_roots(self, joints: np.ndarray, lat: np.ndarray, axis_down: np.ndarray) -> None:
        md = self.model
        n, p = joints[J["neck"]], joints[J["pelvis"]]
        sl, sd, hl = md.shoulder_lateral.value, md.shoulder_drop.value, md.hip_lateral.value
        joints[J["left_shoulder"]] = n + lat * sl + axis_down * sd
        joints[J["right_shoulder"]] = n - lat * sl + axis_down * sd
        joints[J["left_hip"]] = p + lat * hl
        joints[J["right_hip"]] = p - lat * hl

    # ------------------------------------------------------------- fit
    def _fit(self, pts: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        cfg, md, st = self.config, self.model, self._state
        assert md is not None and st is not None
        m = len(pts)
        labels = np.full(m, -1, np.int8)
        conf = np.zeros(NJ)
        free = np.ones(m, bool)
        prev = st.joints
        J_ = J

        # 5.1 global tracking cube
        cs, ncube = ts.mean_shift_cube(pts, st.cs, md.torso_r, iterations=cfg.cube_iterations, kern=self._kern)
        # 5.2 head
        start = prev[J_["head"]] + (st.disp[J_["head"]] if not st.fresh else 0.0)
        head, nh = ts.track_head(pts, free, start, md.head_r, st.head_count,
                                 mode=cfg.head_step_mode, iterations=cfg.head_iterations)
        prev_cs = st.cs
        head, relocated = ts.validate_head(head, prev[J_["head"]], cs, prev_cs, mode=cfg.head_relocate_mode)
        # the head's column, its sphere and the neck's sphere are looked for among the voxels near the head
        # (each query on all voxels instead when it reaches beyond them: the same voxels either way; the
        # column's heights are row dot products, geometry.dot_rows, a row's the same among any rows)
        lim = cfg.head_top_anchor * md.head_r
        near = Nearby(pts, head, lim + max(ts.head_top_reach(md.head_r), md.head_offset.value + md.head_r) + 0.01)

        def local(centre: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
            return (near.pts, free[near.idx], near.idx) if near.holds(centre, radius) else (pts, free, None)

        if cfg.head_top_anchor > 0:
            up = unit(head - cs)
            p_, f_, _ = local(head, ts.head_top_reach(md.head_r))
            dz = ts.anchor_head_top(p_, f_, head, up, md.head_r)
            head = head + up * float(np.clip(dz, -lim, lim))
        p_, _, at = local(head, md.head_r)
        hidx = np.flatnonzero(in_sphere(p_, head, md.head_r))
        hidx = hidx if at is None else at[hidx]
        nh = len(hidx)
        labels[hidx] = PART_INDEX["head"]
        free[hidx] = False
        # 5.3 neck and pelvis
        vs = unit(head - cs)
        neck_est = head - vs * md.head_offset.value
        p_, f_, _ = local(neck_est, md.head_r)
        neck, nn = ts.refine_neck(p_, f_, neck_est, md.head_r)
        if cfg.neck_refine == "across":
            neck = neck - float((neck - neck_est) @ vs) * vs
        axis0 = unit(prev[J_["pelvis"]] - prev[J_["neck"]]) if not st.fresh else -vs
        # the offsets for the torso axis, measurement and mask, the neck sphere (the compiled kernels compute
        # what they need in their own passes)
        from_neck = ts.neck_coords(pts, neck) if self._kern is lb.NUMPY else None
        axis_down, nt = ts.refine_torso_axis(pts, free, neck, axis0, md.torso_length.value, md.torso_r,
                                             iterations=cfg.torso_iterations, coords=from_neck, kern=self._kern)
        if cfg.torso_axis == "line":
            neck, axis_down = ts.centre_torso_line(pts, free, neck, axis_down, md.torso_length.value, md.torso_r,
                                                   coords=from_neck, kern=self._kern)
            from_neck = ts.neck_coords(pts, neck) if self._kern is lb.NUMPY else None
        pelvis = neck + axis_down * md.torso_length.value
        nc = ts.neck_coords(pts, neck, axis_down, like=from_neck, kern=self._kern)
        prev_lat = st.lateral
        dt = max(t - st.t, 0.0)
        if cfg.orientation_predict and not st.fresh and st.yaw_rate != 0.0 and dt > 0:
            # beyond the paper: last frame's lateral turned on at its own rate (a turn at constant angular velocity)
            # is what the sign continuity and the smoothing compare with: a fast turn otherwise leaves the smoothed
            # lateral more than 90 degrees behind, and the sign test then keeps it the wrong way round
            a_ = st.yaw_rate * dt
            c_, s_ = np.cos(a_), np.sin(a_)
            prev_lat = np.array([c_ * prev_lat[0] - s_ * prev_lat[1], s_ * prev_lat[0] + c_ * prev_lat[1], prev_lat[2]])
        exclude = None
        if cfg.lateral_without_forearms > 0 and not st.fresh:
            shift = neck - prev[J_["neck"]]
            exclude = []
            for side in ("left", "right"):
                R2 = md.limb(side + "_arm")[3]
                el, ha = prev[J_[side + "_elbow"]] + shift, prev[J_[side + "_hand"]] + shift
                tip = ha + unit(ha - el) * md.hand_length
                exclude.append((el, tip, cfg.lateral_without_forearms * R2))
        shape = ts.measure_torso(pts, free, neck, axis_down, md.torso_length.value, gate_radius=0.3,
                                 bin_m=self.grid.voxel_m, prev_lateral=prev_lat, coords=nc, exclude=exclude,
                                 cameras=self._cams if cfg.lateral_from == "tangents" else None,
                                 tangent_max_deg=cfg.lateral_tangent_max_deg, tangent_top=cfg.lateral_tangent_top,
                                 tangent_centre_deg=st.tangent_bias if cfg.lateral_tangent_bias_s > 0 else None,
                                 tangent_band_deg=cfg.lateral_tangent_bias_band_deg,
                                 tangent_turn_max_deg=cfg.lateral_tangent_turn_max_deg, kern=self._kern)
        if cfg.lateral_tangent_bias_s > 0 and shape.tangent_turn_deg is not None:
            # beyond the paper: the line's turn from the tangents, learnt (a slow running mean), centres the gate
            a = min(1.0, dt / cfg.lateral_tangent_bias_s)
            st.tangent_bias += a * (shape.tangent_turn_deg - st.tangent_bias)
        lat = shape.lateral
        w = cfg.orientation_smoothing
        # a round cross-section says little about the left-right direction: trust the line fit
        # in proportion to how elongated the projected slab is (beyond the paper)
        e0, e1 = cfg.orientation_elongation
        trust = float(np.clip((shape.elongation - e0) / max(e1 - e0, 1e-6), 0.0, 1.0))
        w = 1.0 - (1.0 - w) * trust
        lat = unit((1 - w) * lat + w * prev_lat)
        lat = unit(lat - (lat @ axis_down) * axis_down)
        if cfg.orientation_predict and not st.fresh and dt > 0:
            turn = float(np.arctan2(st.lateral[0] * lat[1] - st.lateral[1] * lat[0],
                                    st.lateral[0] * lat[0] + st.lateral[1] * lat[1]))
            st.yaw_rate = 0.5 * st.yaw_rate + 0.5 * float(np.clip(turn / dt, -cfg.orientation_max_rate, cfg.orientation_max_rate))
        # the torso is measured only while both arms are held away from it (a T-pose, arms to the side or up),
        # so that arms hanging beside it are not counted as torso
        clear = all(name in st.dirs and float(st.dirs[name][0] @ axis_down) < np.cos(np.radians(cfg.arms_clear_deg))
                    for name in ("left_arm", "right_arm")) and not st.fresh
        if clear:
            md.half_width.add(shape.half_width)
            md.half_depth.add(shape.half_depth)
        hw = (md.half_width.value if cfg.torso_elliptic else md.torso_r) * cfg.torso_label_width
        hd = md.half_depth.value if cfg.torso_elliptic else md.torso_r
        tmask = free & ts.torso_mask(pts, neck, axis_down, md.torso_length.value, lat, hw, hd,
                                     bottom_margin=cfg.torso_bottom_margin * md.stature, coords=nc, kern=self._kern)
        nmask = free & (nc.dd <= md.head_r * md.head_r)  # in_sphere(pts, neck, head_r)
        tmask |= nmask
        labels[tmask] = PART_INDEX["torso"]
        free &= ~tmask
        expected = np.pi * hw * hd * md.torso_length.value / self.grid.voxel_m ** 3 / self._stride
        fill = float(np.count_nonzero(tmask)) / max(expected, 1.0)

        joints = np.empty((NJ, 3))
        joints[J_["head"]], joints[J_["neck"]], joints[J_["pelvis"]] = head, neck, pelvis
        conf[J_["head"]] = min(1.0, nh / max(st.head_count, 1)) * (0.6 if relocated else 1.0)
        conf[J_["neck"]] = conf[J_["pelvis"]] = min(1.0, fill / 0.7)

        # 5.4 shoulders: rigid in the torso frame, refined by k-means in the outer cylinder
        self._place_roots(joints, lat, axis_down)
        sh_idx = [J_["left_shoulder"], J_["right_shoulder"]]
        rigid = joints[sh_idx].copy()
        km = None
        if cfg.shoulder_kmeans_weight > 0:  # at weight 0 the k-means estimate cannot move the shoulders
            r_out = hw + cfg.outer_cylinder_margin_m
            outer = free & (nc.s >= 0) & (nc.s <= 0.6 * md.torso_length.value) & (nc.r2 <= r_out * r_out)
            km = lb.kmeans_roots(pts, outer, neck, axis_down, prev[sh_idx] if not st.fresh else rigid,
                                 distance=md.shoulder_lateral.value, drop=md.shoulder_drop.value,
                                 min_voxels=max(2, int(cfg.kmeans_min_voxels / self._stride)))
        sh = rigid if km is None else (1 - cfg.shoulder_kmeans_weight) * rigid + cfg.shoulder_kmeans_weight * km
        if not st.fresh:
            sh, _ = lb.validate_roots(sh, prev[sh_idx], neck - prev[J_["neck"]],
                                      max_jump=cfg.shoulder_max_jump_m, min_separation=cfg.shoulder_min_separation_m,
                                      mode=cfg.shoulder_jump)
        joints[sh_idx] = sh
        conf[sh_idx] = conf[J_["neck"]]
        conf[[J_["left_hip"], J_["right_hip"]]] = conf[J_["pelvis"]]

        # limbs: the free voxels go to the nearest limb of last frame (moved with the torso)
        retried = self._fit_limbs(pts, free, labels, joints, conf, prev, lat, axis_down, st)

        if not st.fresh:
            self._constrain(joints, conf, prev, cs - prev_cs, t - st.t, pts=pts, held_frames=st.held, unheld=retried)
            if self._facing_vote(joints, lat, st, pts=pts, t=t):
                lat = -lat
        ok = fill >= cfg.min_torso_fill and nh > 0 and bool(np.all(np.isfinite(joints)))
        # a pelvis below the floor is no body: the track has turned over (the broad man's BVH arms_bend: head on
        # the floor, pelvis 0.2 m under it, for 4 s); failing validation, it is re-initialised
        ok = ok and float(joints[J_["pelvis"], 2]) > st.floor_z
        # carry
        st.disp = joints - prev
        st.joints = joints
        st.cs = cs
        st.lateral = lat
        st.head_count = max(nh, 1)
        st.t = t
        st.fresh = False
        return joints, conf, labels, bool(ok)

    def _fit_limbs(self, pts, free, labels, joints, conf, prev, lat, axis_down, st) -> set[int]:
        """The limbs' steps; returns the joints (indices) of the limbs the flank retry moved, which the jump hold
        leaves alone."""
        cfg, md, kern = self.config, self.model, self._kern
        retried: set[int] = set()
        shift = joints[J["neck"]] - prev[J["neck"]]
        names = list(LIMBS)
        chains = []
        for name in names:
            r, mname, e = LIMBS[name]
            c = np.stack([joints[J[r]], prev[J[mname]] + shift, prev[J[e]] + shift])
            chains.append(c)
        idx_free = np.flatnonzero(free)
        free_pts = pts.take(idx_free, axis=0)
        root_d2: list[np.ndarray] = []  # per limb, the free voxels' squared distances to its root
        owner, _ = kern.assign_to_limbs(free_pts, chains, root_d2=root_d2)
        limit = np.cos(np.radians(cfg.max_elbow_flexion_deg))
        edge_limits = (-cfg.limb_outer_edge_inward_m, cfg.limb_outer_edge_outward_m)
        from_neck = None  # offsets of the free voxels from the neck and along the spine, for the retries
        for k, name in enumerate(names):
            r, mname, e = LIMBS[name]
            mine = np.flatnonzero(owner == k)
            root = joints[J[r]]
            L1, L2, R1, R2 = md.limb(name)
            reach = L1 + L2 + 0.15
            dd = root_d2[k].take(mine)  # sq_dist(free_pts[mine], root)
            near = np.flatnonzero(dd <= reach ** 2)
            sel, dd = idx_free[mine[near]], dd[near]
            limb_pts = free_pts.take(mine[near], axis=0)  # pts[sel]
            if name.endswith("arm"):
                out_dir = root - joints[J["neck"]]
                offset = md.torso_r - R1
            else:
                out_dir = axis_down
                offset = R1
            prev_dirs = st.dirs.get(name) if not st.fresh else None
            kw = dict(L1=L1, L2=L2, R1=R1, R2=R2, offset=offset, sphere_margin=cfg.sphere_margin, kern=kern,
                      mid_recentre=cfg.elbow_recentre if name.endswith("arm") else cfg.knee_recentre,
                      end_offset=(md.hand_length if name.endswith("arm") else md.ankle_height)
                      if cfg.end_from_extremity else None)
            fit = lb.fit_limb(limb_pts, root, out_dir, prev_dirs=prev_dirs, mode=cfg.limb_mode, **kw)
            expected = (np.pi * (R1 * R1 * L1 + R2 * R2 * L2)) / self.grid.voxel_m ** 3 / self._stride
            support = fit.support
            first = fit
            dirs = (unit(fit.mid - root), unit(fit.end - fit.mid))
            folded = float(dirs[0] @ dirs[1]) < limit
            if prev_dirs is not None and (folded or support < cfg.limb_retry_support * expected):
                # validation (beyond the paper): a limb that lost its voxels or folded past the joint limit
                # is searched again the paper's way (any direction) among the free voxels on its side
                if from_neck is None:
                    d = offsets(free_pts, joints[J["neck"]])
                    from_neck = d, d @ axis_down
                d, s_ax = from_neck
                side = lat if name.startswith("left") else -lat
                band = (s_ax < md.torso_length.value + 0.1) if name.endswith("arm") else (s_ax > md.torso_length.value - 0.1)
                alt = np.flatnonzero(((d @ side) > 0) & band)
                alt_d2 = root_d2[k].take(alt)  # sq_dist(free_pts[alt], root)
                close = np.flatnonzero(alt_d2 <= reach ** 2)
                alt, alt_pts, alt_d2 = idx_free[alt[close]], free_pts.take(alt[close], axis=0), alt_d2.take(close)
                fit2 = lb.fit_limb(alt_pts, root, out_dir, prev_dirs=None, mode="paper", **kw)
                folded2 = float(unit(fit2.mid - root) @ unit(fit2.end - fit2.mid)) < limit
                support2 = fit2.support
                if (folded and not folded2) or (folded == folded2 and support2 > support):
                    fit, sel, limb_pts, dd = fit2, alt, alt_pts, alt_d2
            if prev_dirs is not None and cfg.limb_reach_retry > 0 and len(sel):
                # beyond the paper: a limb whose voxels reach well beyond its fitted end (a fast swing the
                # tracked spheres lagged behind, then held folded) is tried straightened towards its far voxels
                far = int(np.argmax(dd))  # not k: that is the limb's index in this loop
                if np.sqrt(dd[far]) - float(np.linalg.norm(fit.end - root)) > cfg.limb_reach_retry * (L1 + L2):
                    fdir = unit(limb_pts[far] - root, fallback=out_dir)
                    fit2 = lb.fit_limb(limb_pts, root, out_dir, prev_dirs=(fdir, fdir), mode="tracked", **kw)
                    moved = float(np.linalg.norm(fit2.end - fit.end)) / (L1 + L2)
                    if lb.takes_retry(support, fit2.support, moved,
                                      margin=cfg.limb_reach_retry_margin):
                        fit = fit2
            if name.endswith("arm") and prev_dirs is not None and cfg.arm_flank_retry > 0 and len(sel):
                fit2 = self._flank_retry(fit, limb_pts, root, out_dir, joints[J["neck"]], axis_down, lat, kw)
                if fit2 is not fit:
                    fit = fit2
                    retried.update((J[mname], J[e]))
            mid_j, end_j = fit.mid, fit.end
            if name.split("_")[1] in cfg.end_recentre and len(limb_pts):
                # beyond the paper: the hand or foot onto the centre of its limb's section just before it (the wrist,
                # the ankle), perpendicular to the lower bone, its length held: the sphere steps' centroid of the
                # whole forearm or shank is pulled off the bone by the 4-camera hull's phantom behind a calf or
                # beside a forearm, which rarely reaches down to the narrow section at the joint
                bone = unit(end_j - mid_j)
                end_j = end_j + kern.slab_offset(limb_pts, end_j, bone, R2, along=(-cfg.end_recentre_along, 0.0))
                end_j = mid_j + unit(end_j - mid_j) * L2
            if cfg.limb_outer_edge and len(limb_pts):
                # beyond the paper: the joints from the limb's outer edge (limbs.outer_edge_shift), each along the
                # body's outward lateral made perpendicular to its bone (the upper bone for the middle joint, the
                # lower for the end; a bone within 30 degrees of the lateral, an arm held out sideways, is left as
                # it is), lengths held; the tracked directions below stay those of the sphere steps
                side = lat if name.startswith("left") else -lat
                pad = 0.5 * self.grid.voxel_m
                shifted = []
                for joint, bone, jname in ((mid_j, unit(mid_j - root), mname), (end_j, unit(end_j - mid_j), e)):
                    out = side - bone * float(side @ bone)
                    if float(np.linalg.norm(out)) > 0.5:
                        out = unit(out)
                        kind = jname.split("_")[1]
                        prior = JOINT_GIRTH[kind] * md.stature
                        radius = prior
                        if cfg.limb_girth_from_data:
                            est = md.girth[kind]
                            if not est.learnt and self._joint_clear(joint, k, chains, joints, axis_down, md.half_width.value, prior):
                                r = kern.cross_section_radius(limb_pts, joint, bone, out, prior, pad=pad)
                                est.add(None if r is None else float(np.clip(r, 0.8 * prior, 2.5 * prior)))
                            radius = est.value
                        joint = joint + out * kern.outer_edge_shift(limb_pts, joint, out, radius, pad=pad, limits=edge_limits)
                    shifted.append(joint)
                mid_j = root + unit(shifted[0] - root) * L1
                end_j = mid_j + unit(shifted[1] - mid_j) * L2
            joints[J[mname]] = mid_j
            joints[J[e]] = end_j
            exp1 = np.pi * R1 * R1 * 2 * R1 / self.grid.voxel_m ** 3 / self._stride
            exp2 = np.pi * R2 * R2 * 2 * R2 / self.grid.voxel_m ** 3 / self._stride
            conf[J[mname]] = min(1.0, fit.n_mid / max(exp1, 1.0))
            conf[J[e]] = min(1.0, fit.n_end / max(exp2, 1.0))
            up_i, lo_i = (PART_INDEX[f"{name.split('_')[0]}_upper_{name.split('_')[1]}"],
                          PART_INDEX[f"{name.split('_')[0]}_lower_{name.split('_')[1]}"])
            labels[sel[fit.upper_mask]] = up_i
            labels[sel[fit.lower_mask]] = lo_i
            st.dirs[name] = dirs if fit is first else (unit(fit.mid - root), unit(fit.end - fit.mid))
        return retried

    def _flank_retry(self, fit: lb.LimbFit, pts: np.ndarray, root: np.ndarray, out_dir: np.ndarray,
                     neck: np.ndarray, axis_down: np.ndarray, lat: np.ndarray, kw: dict) -> lb.LimbFit:
        """An arm whose elbow lies in the torso's flank, while arm voxels off the body are left unexplained, is
        searched again on the voxels off the body (beyond the paper).

        The torso's label keeps only ``torso_label_width`` of its measured width, so that arms held against it keep
        their voxels; the rest of the flank (and all of it on a leaning or broad trunk) goes to the arms, and the
        tracked spheres, once drawn into it, hold an arm folded down the flank however the arm is held (the
        Pose2Sim demo: the right elbow 0.25 m below an arm held out sideways for 50 frames, its hand still
        right). "Off the body" is outside the torso's measured elliptic section grown by the upper arm's
        radius; a chain is scored by the off-body voxels within its cylinders, and the retry (the limb's
        "best" hypotheses, :func:`limbs.fit_limb`, on the off-body voxels alone) replaces the fit only when it
        explains ``arm_flank_retry_margin`` more of them and is not folded past the joint limit. An arm hanging
        beside the torso leaves no off-body voxels unexplained, a raised arm's elbow is not in the flank:
        neither is retried. Off by default (``arm_flank_retry`` = 0): docs/fitting.md has the measurements.
        """
        cfg, md, kern = self.config, self.model, kw["kern"]
        L1, R1, R2 = kw["L1"], kw["R1"], kw["R2"]
        a, b = md.half_width.value + R1, md.half_depth.value + R1   # the torso's section, grown
        if not ts.torso_mask(fit.mid[None], neck, axis_down, md.torso_length.value, lat, a, b, kern=kern)[0]:
            return fit
        # off the body: outside that section at any height along the spine
        sub = pts[~ts.torso_mask(pts, neck, axis_down, np.inf, lat, a, b, top_margin=np.inf, kern=kern)]
        r1s, r2s = (1.8 * R1) ** 2, (1.8 * R2) ** 2

        def explained(f_mid: np.ndarray, f_end: np.ndarray) -> np.ndarray:
            return (lb.segment_dist2(sub, root, f_mid) <= r1s) | (lb.segment_dist2(sub, f_mid, f_end) <= r2s)

        have = explained(fit.mid, fit.end)
        expected = np.pi * R1 * R1 * L1 / self.grid.voxel_m ** 3 / self._stride
        if len(sub) - np.count_nonzero(have) < cfg.arm_flank_retry * expected:
            return fit
        f2 = lb.fit_limb(sub, root, out_dir, prev_dirs=None, mode="best", **kw)
        if float(unit(f2.mid - root) @ unit(f2.end - f2.mid)) < np.cos(np.radians(cfg.max_elbow_flexion_deg)):
            return fit
        if np.count_nonzero(explained(f2.mid, f2.end)) <= np.count_nonzero(have) * (1.0 + cfg.arm_flank_retry_margin):
            return fit
        # the masks (for the labels) over all the limb's voxels, as the other chains' are
        upper = kern.seg_mask(pts, root, f2.mid, 1.8 * R1)
        lower = kern.seg_mask(pts, f2.mid, f2.end, 1.8 * R2, ~upper)
        return lb.LimbFit(f2.mid, f2.end, f2.n_mid, f2.n_end, upper, lower)

    def _joint_clear(self, joint: np.ndarray, limb: int, chains: list[np.ndarray], joints: np.ndarray,
                     axis_down: np.ndarray, half_width: float, radius: float) -> bool:
        """Whether a limb joint is clear of the body: both sides of its limb are real surface, not phantom volume.

        More than two joint radii outside the torso (its axis from the neck, ``half_width`` wide) and the head
        sphere, and more than four from every other limb's chain (``chains``: last frame's, moved with the neck).
        """
        md = self.model
        neck = joints[J["neck"]]
        dist2 = self._kern.point_seg_dist2
        torso = float(np.sqrt(dist2(joint, neck, neck + axis_down * md.torso_length.value)))
        head = float(np.linalg.norm(joint - joints[J["head"]]))
        if torso - half_width < 2 * radius or head - md.head_r < 2 * radius:
            return False
        return all(min(dist2(joint, c[0], c[1]), dist2(joint, c[1], c[2])) > (4 * radius) ** 2
                   for k, c in enumerate(chains) if k != limb)

    def _facing_vote(self, joints: np.ndarray, lat: np.ndarray, st: _State, *, pts: np.ndarray | None = None,
                     t: float | None = None) -> bool:
        """Beyond the paper: tell front from back over time; True when the body was turned round.

        The torso's line fit gives the left-right axis but not its sign, and
        continuity keeps a wrong sign for good (a T-pose with the feet apart,
        a fast turn through a round cross-section). Knees bend forward and the
        trunk bends forward: a knee held off its hip–foot line, or a spine
        tilted from the vertical, votes for the side it points to (a head off
        the spine's line may vote too, ``facing_head_ahead_m``; off by default); over the
        first ``facing_feet_s`` after (re-)initialisation the feet vote too, on every upright
        frame (toes ahead of the shins, the initialiser's own cue). When the
        decaying sum of votes says "backwards", every left and right point
        (and its tracked directions) swap sides and the lateral turns round.
        """
        cfg = self.config
        fwd = cross3(lat, [0.0, 0.0, 1.0])
        vote = 0.0
        spine = joints[J["neck"]] - joints[J["pelvis"]]
        tilted = np.hypot(spine[0], spine[1]) > np.sin(np.radians(cfg.facing_tilt_deg)) * np.linalg.norm(spine)
        if tilted:
            vote += float(np.sign(spine @ fwd))
        if cfg.facing_head_ahead_m > 0:  # off by default: computed only when it can vote
            ahead = joints[J["head"]] - joints[J["neck"]]
            sp = unit(spine)
            ahead = float((ahead - (ahead @ sp) * sp) @ fwd)
            if abs(ahead) > cfg.facing_head_ahead_m:
                vote += float(np.sign(ahead))
        if (cfg.facing_feet_s > 0 and not tilted and pts is not None and t is not None
                and t - st.t0 <= cfg.facing_feet_s):
            # the initialiser's feet cue is one frame's: over the track's first moments it votes every frame
            vote += cfg.facing_feet_vote * facing_from_feet(pts, st.floor_z, lat, joints[J["pelvis"]])
        if cfg.facing_knee_m > 0:
            for side in ("left", "right"):
                hip, knee, foot = joints[J[side + "_hip"]], joints[J[side + "_knee"]], joints[J[side + "_foot"]]
                u = unit(foot - hip)
                off = knee - hip
                bend = float((off - (off @ u) * u) @ fwd)
                if abs(bend) > cfg.facing_knee_m:
                    vote += cfg.facing_knee_vote * float(np.sign(bend))
        st.facing = cfg.facing_decay * st.facing + vote
        if st.facing > -cfg.facing_flip_votes:
            return False
        log.debug("front and back swapped (facing votes %.1f)", st.facing)
        for a, b in _SWAP:
            joints[[a, b]] = joints[[b, a]]
            st.held[[a, b]] = st.held[[b, a]]
        st.dirs = {_MIRROR.get(n, n): v for n, v in st.dirs.items()}
        st.facing = 0.0
        return True

    def _constrain(self, joints: np.ndarray, conf: np.ndarray, prev: np.ndarray, body_disp: np.ndarray,
                   dt: float, pts: np.ndarray | None = None, held_frames: np.ndarray | None = None,
                   unheld: set[int] | frozenset[int] = frozenset()) -> None:
        """No impossible jumps (beyond the paper's validation).

        A torso point moving faster than ``max_joint_speed_m_s`` takes its
        previous position moved with the tracking cube; a limb joint whose
        position relative to its parent changes faster keeps its previous
        direction from the parent (bone length held) — unless (``pts`` given)
        the far half of the held segment has fewer voxels along it than
        ``jump_release_support`` × its expected count: the jump then leaves a
        position the hull does not support. Without that exception a hand
        once misplaced could never come back: the limb fit found the forearm
        again every frame, and every frame the return was a jump (the man's
        left hand held 0.4 m off, in empty space, through every Y-pose of the
        scripted session). Comparing the two segments' counts instead (jump
        when the new one has more) let the woman's raised arms jump down into
        the denser hair and shoulders. A jump is held back for at most
        ``jump_hold_s`` in a row (``held_frames`` counts, per joint): a segment
        held folded onto its neighbour lies along voxels and was never released
        (BVH arms_bend: a foot folded up at the hip for 7 s). ``unheld``: joints that
        are never held back (those the flank retry moved: it had the voxels off the
        body as its evidence, and the flank it left is always full of voxels).
        """
        if dt <= 0:
            return
        lim = self.config.max_joint_speed_m_s * dt
        for k in (J["head"], J["neck"], J["pelvis"]):
            if np.linalg.norm(joints[k] - prev[k] - body_disp) > lim:
                moved = prev[k] + body_disp - joints[k]
                joints[k] = prev[k] + body_disp
                conf[k] *= 0.5
                if k == J["neck"]:
                    # the shoulders were placed from the neck before it was held back: they go with it. Left
                    # where they were, they drifted by the held neck's error every frame it stayed held
                    # (validate_roots moves them with the neck's *estimate*): the broad man's shoulders
                    # were 22 m off after 3 s of BVH arms_bend
                    joints[[J["left_shoulder"], J["right_shoulder"]]] += moved
        release = self.config.jump_release_support
        check = pts is not None and len(pts) > 0 and release > 0
        count = held_frames if held_frames is not None else np.zeros(NJ, np.int64)  # frames held in a row
        hold_s = self.config.jump_hold_s if held_frames is not None else 0.0
        most = max(1, int(round(hold_s / dt))) if hold_s > 0 else 0  # frames a jump may be held back
        for name, (r, mname, e) in LIMBS.items():
            L1, L2, R1, R2 = self.model.limb(name)
            for (parent, child), radius, length in (((J[r], J[mname]), R1, L1), ((J[mname], J[e]), R2, L2)):
                was, count[child] = count[child], 0  # back to 0 unless held again below
                if child in unheld:
                    continue
                rel, prel = joints[child] - joints[parent], prev[child] - prev[parent]
                if np.linalg.norm(rel - prel) <= lim:
                    continue
                if most and was >= most:
                    continue  # held back for long enough: what the fit keeps finding is taken
                held = joints[parent] + unit(prel) * np.linalg.norm(rel)
                if check:
                    # the far half of the held segment (the near half always meets the joint's voxels)
                    expected = 0.5 * np.pi * radius * radius * length / self.grid.voxel_m ** 3 / self._stride
                    half = 0.5 * (joints[parent] + held)
                    near = lb.segment_dist2(pts, half, held) <= (1.8 * radius) ** 2
                    if np.count_nonzero(near) < release * expected:
                        continue  # the held segment is in empty space: take the jump
                joints[child] = held
                conf[child] *= 0.5
                count[child] = was + 1
