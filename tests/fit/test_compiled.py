"""The compiled limb and torso loops (fit.kernels = "compiled") equal their numpy definitions to the bit.

Each kernel against :class:`bodypad.pipeline.fit.limbs.Kernels` on random voxel clouds (empty, one point,
pools, degenerate segments, points exactly on a sphere's or a cylinder's boundary, as voxel centres on a
grid are), the limb fit in every mode, and the whole tracker over a scripted sequence, default and
non-default configurations: joints, confidences, labels and states identical. A compiled loop that
summed in another order, fused a multiply-add or reordered a squared distance fails here.
"""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.errors import ConfigError
from bodypad.models.config import PadConfig
from bodypad.pipeline.fit import Tracker
from bodypad.pipeline.fit import limbs as lb
from bodypad.pipeline.fit import torso as ts
from bodypad.pipeline.fit.compiled import CompiledKernels
from bodypad.pipeline.fit.geometry import row_sum
from bodypad.pipeline.fit.tracker import kernels_for

from .test_true_masks import _hulls

N, C = lb.NUMPY, CompiledKernels()


def _same(a, b) -> bool:
    """Equal to the bit, element by element, through tuples / None / arrays / floats."""
    if isinstance(a, tuple) or isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if a is None or b is None:
        return a is None and b is None
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b)


def _cloud(rng, n: int) -> np.ndarray:
    """Voxel centres of a 2 cm grid around the origin (many points at equal, exact distances)."""
    return (np.round(rng.normal(size=(n, 3)) * 5) + 0.5) * 0.02


@pytest.mark.parametrize("n", [0, 1, 2, 7, 64, 1500])
def test_each_kernel_equals_its_numpy_definition(n: int) -> None:
    rng = np.random.default_rng(n)
    for _ in range(40):
        pts = _cloud(rng, n)
        pool = rng.random(n) < 0.6
        # half the queries at a voxel centre, with radii of Pythagorean quadruples (1, 2, 2) → 3, (2, 3, 6) → 7,
        # (1, 4, 8) → 9 voxels: points lie exactly on the sphere in real arithmetic, and which side of it they
        # fall in floating point depends on the order the squares are added
        c = pts[rng.integers(n)].copy() if n and rng.random() < 0.5 else rng.normal(size=3) * 0.05
        b = c + (rng.integers(-6, 7, size=3) * 0.02 if rng.random() < 0.5 else rng.normal(size=3) * 0.2)
        u = rng.normal(size=3) if rng.random() < 0.5 else np.eye(3)[rng.integers(3)] * rng.choice([-1.0, 1.0])
        u /= np.linalg.norm(u)  # half along a grid axis: then (3, 4) → 5 voxels lie exactly on a cylinder
        w = np.cross(u, rng.normal(size=3))
        w /= np.linalg.norm(w)
        r = float(rng.choice([0.06, 0.14, 0.18, 0.1]))
        for p in (None, pool):
            assert _same(N.ball_centroid(pts, p, c, r), C.ball_centroid(pts, p, c, r))
            assert _same(N.seg_mask(pts, c, b, r, p), C.seg_mask(pts, c, b, r, p))
            assert _same(N.seg_mask(pts, c, c, r, p), C.seg_mask(pts, c, c, r, p))  # a segment of length 0
            kw = dict(radius=r, max_reach=0.4, min_voxels=3)
            assert _same(N.extremity(pts, p, c, u, **kw), C.extremity(pts, p, c, u, **kw))
        chains = [np.stack([c, b, b + u * 0.2]), np.stack([-c, -b, -b - u * 0.3]), np.stack([b, b, b])]
        rn, rc = [], []
        assert _same(N.assign_to_limbs(pts, chains, root_d2=rn), C.assign_to_limbs(pts, chains, root_d2=rc))
        assert len(rn) == len(rc) == 3 and all(_same(x, y) for x, y in zip(rn, rc))
        kw = dict(pad=0.01, limits=(-0.04, 0.05))
        assert _same(N.outer_edge_shift(pts, c, w, r / 2, **kw), C.outer_edge_shift(pts, c, w, r / 2, **kw))
        assert _same(N.slab_offset(pts, c, u, r / 2, along=(-1.0, 0.0)), C.slab_offset(pts, c, u, r / 2, along=(-1.0, 0.0)))
        assert _same(N.cross_section_radius(pts, c, u, w, r / 2, pad=0.01),
                     C.cross_section_radius(pts, c, u, w, r / 2, pad=0.01))
        assert _same(N.cube_centroid(pts, c, r), C.cube_centroid(pts, c, r))
        free = rng.random(n) < 0.8
        d = lb.offsets(pts, c)
        dd = lb.sq_norms(d)
        for length in (0.0, 0.1, 0.3):
            assert _same(N.cylinder_centroid(pts, free, c, u, length, r), C.cylinder_centroid(pts, free, c, u, length, r))
            assert _same(N.cylinder_centroid(pts, free, c, u, length, r, d, dd),
                         C.cylinder_centroid(pts, free, c, u, length, r))
            assert _same(N.cylinder_halves(pts, free, c, u, length, r), C.cylinder_halves(pts, free, c, u, length, r))
        if n:
            xy = pts[:, :2].copy()
            c0 = xy.mean(axis=0)
            assert np.array_equal(row_sum(xy) / len(xy), c0)  # what torso.tangent_direction takes instead
            cam = rng.normal(size=(4, 2)) * 3.0 - c0
            look = -cam / np.hypot(cam[:, 0], cam[:, 1])[:, None]
            assert _same(N.tangent_extremes(xy, c0, cam, look), C.tangent_extremes(xy, c0, cam, look))
        nk, ck = N.neck_coords(pts, c, u), C.neck_coords(pts, c, u)
        assert _same(nk, ck)
        na, nb = ts.neck_coords(pts, c, u), ts.neck_coords(pts, c, u, kern=C)
        assert all(_same(getattr(na, f), getattr(nb, f)) for f in ("d", "dd", "s", "r2"))
        w2 = np.cross(u, w)
        for lo_, hi_ in ((0.0, 0.3), (-0.02, 0.1)):
            assert _same(N.elliptic_slab(nk[0], nk[2], w, w2, r, r / 2, lo_, hi_),
                         C.elliptic_slab(ck[0], ck[2], w, w2, r, r / 2, lo_, hi_))
        for q in pts[:3]:
            assert N.point_seg_dist2(q, c, b) == C.point_seg_dist2(q, c, b)
            assert N.point_seg_dist2(q, c, c) == C.point_seg_dist2(q, c, c)


def test_the_kernels_find_what_the_definition_says() -> None:
    # not only equal to each other: a sphere's centroid and count, a cube's, a cylinder's halves, by hand
    pts = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 0.0, 0.25]])
    c, n = C.ball_centroid(pts, None, np.zeros(3), 0.1)
    assert n == 2 and np.allclose(c, [0.05, 0.0, 0.0])
    assert C.ball_centroid(pts, np.array([False, False, True, True]), np.zeros(3), 0.1) == (None, 0)
    assert C.cube_centroid(pts, np.array([0.0, 0.2, 0.0]), 0.1)[1] == 1
    up, lo = C.cylinder_halves(pts, np.ones(4, bool), np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.3, 0.05)
    assert np.allclose(up, 0.0) and np.allclose(lo, [0.0, 0.0, 0.25])
    assert C.seg_mask(pts, np.zeros(3), np.array([0.0, 0.0, 0.3]), 0.01).tolist() == [True, False, False, True]
    # the torso's ellipse includes its boundary; its slab is s_lo ≤ s ≤ s_hi
    d = np.array([[0.1, 0.0, 0.0], [0.0, 0.05, 0.0], [0.1, 0.01, 0.0], [0.0, 0.0, 0.0]])
    x_, y_ = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    for k in (N, C):
        assert k.elliptic_slab(d, np.array([0.0, 0.3, 0.1, 0.31]), x_, y_, 0.1, 0.05, 0.0, 0.3).tolist() == [
            True, True, False, False]


def _arm(rng) -> np.ndarray:
    """An arm-like cloud: voxels of two 5 cm capsules from the origin, bent at the elbow, and some noise."""
    a, m, e = np.zeros(3), np.array([0.28, 0.0, -0.05]), np.array([0.35, 0.2, -0.1])
    g = np.mgrid[-0.1:0.5:0.02, -0.1:0.35:0.02, -0.2:0.1:0.02].reshape(3, -1).T + 0.01
    keep = (lb.segment_dist2(g, a, m) <= 0.05 ** 2) | (lb.segment_dist2(g, m, e) <= 0.04 ** 2)
    return np.concatenate([g[keep], _cloud(rng, 20) * 0.5])


@pytest.mark.parametrize("mode", ["paper", "tracked", "best"])
@pytest.mark.parametrize("end_sphere", [False, True])
@pytest.mark.parametrize("end_offset", [None, 0.07])
def test_the_limb_fit_is_the_same_in_every_mode(mode: str, end_sphere: bool, end_offset) -> None:
    rng = np.random.default_rng(3)
    arm = _arm(rng)
    root = np.zeros(3)
    kw = dict(L1=0.3, L2=0.25, R1=0.05, R2=0.04, offset=0.08, mode=mode, end_sphere=end_sphere,
              end_offset=end_offset)
    for pts in (arm, arm[:0], arm[:3], arm + 2.0):  # the arm, nothing, too little, all out of reach
        for prev in (None, (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])),
                     (np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, -1.0]))):
            for recentre in (0.0, 1.5):
                a = lb.fit_limb(pts, root, np.array([1.0, 0.0, 0.0]), prev_dirs=prev, mid_recentre=recentre,
                                kern=N, **kw)
                b = lb.fit_limb(pts, root, np.array([1.0, 0.0, 0.0]), prev_dirs=prev, mid_recentre=recentre,
                                kern=C, **kw)
                assert all(_same(getattr(a, f), getattr(b, f))
                           for f in ("mid", "end", "upper_mask", "lower_mask")), (mode, prev, recentre)
                assert (a.n_mid, a.n_end) == (b.n_mid, b.n_end)
    if end_offset is None:  # and it fits the arm's elbow (the cloud's bones are not the model's lengths)
        fit = lb.fit_limb(arm, root, np.array([1.0, 0.0, 0.0]), prev_dirs=None, kern=C, **kw)
        assert np.linalg.norm(fit.mid - [0.28, 0.0, -0.05]) < 0.03


def test_the_torso_steps_are_the_same_with_either_kernels() -> None:
    rng = np.random.default_rng(5)
    g = np.mgrid[-0.3:0.3:0.02, -0.2:0.2:0.02, 0.6:1.6:0.02].reshape(3, -1).T + 0.01
    torso = g[((g[:, 0] / 0.17) ** 2 + (g[:, 1] / 0.11) ** 2 <= 1) & (g[:, 2] > 0.8) & (g[:, 2] < 1.45)]
    pts = np.concatenate([torso, _cloud(rng, 200) + [0, 0, 1.1]])
    free = rng.random(len(pts)) < 0.95
    neck, axis = np.array([0.01, 0.02, 1.44]), np.array([0.05, 0.02, -1.0]) / np.linalg.norm([0.05, 0.02, -1.0])
    a = ts.mean_shift_cube(pts, np.array([0.05, 0.0, 1.0]), 0.17, kern=N)
    assert _same(a, ts.mean_shift_cube(pts, np.array([0.05, 0.0, 1.0]), 0.17, kern=C))
    a = ts.refine_torso_axis(pts, free, neck, axis, 0.55, 0.17, kern=N)
    assert _same(a, ts.refine_torso_axis(pts, free, neck, axis, 0.55, 0.17, kern=C))
    nc = ts.neck_coords(pts, neck)
    assert _same(ts.refine_torso_axis(pts, free, neck, axis, 0.55, 0.17, coords=nc, kern=N), a)
    a = ts.centre_torso_line(pts, free, neck, axis, 0.55, 0.17, coords=nc, kern=N)
    assert _same(a, ts.centre_torso_line(pts, free, neck, axis, 0.55, 0.17, coords=nc, kern=C))
    assert _same(a, ts.centre_torso_line(pts, free, neck, axis, 0.55, 0.17, kern=C))


def _run(subject: str, kernels: str, **fit):
    grid, frames, cams = _hulls(subject)
    if fit.get("phantom_cover"):  # the cover projects the voxels: the cameras themselves, not their centres
        from bodypad.synthetic import World

        cams = World(subject=subject, motion="session", size=(320, 240), seconds=0.1).cameras
        assert np.allclose([c.centre for c in cams], _hulls(subject)[2])
    tracker = Tracker(PadConfig.model_validate({"fit": {"kernels": kernels, **fit}}).fit, grid, cameras=cams)
    return [tracker.update(h, t) for t, h, _ in frames]


@pytest.mark.parametrize("fit", [{}, {"limb_mode": "paper", "end_from_extremity": True, "torso_axis": "pivot"},
                                 {"limb_mode": "best", "lateral_from": "line", "max_points": 800},
                                 {"arm_flank_retry": 0.5, "stature_to_the_voxel": True, "orientation_predict": True},
                                 {"phantom_cover": True, "phantom_cover_near_m": 0.0, "arm_flank_retry": 0.5}],
                         ids=["defaults", "paper-limbs-extremity", "best-limbs-subsampled", "options-on", "cover-on"])
def test_the_tracker_is_the_same_to_the_bit_with_compiled_kernels(fit: dict) -> None:
    a, b = _run("man", "numpy", **fit), _run("man", "compiled", **fit)
    assert len(a) == len(b) > 40
    assert sum(r.tracked for r in a) > 0.9 * len(a)
    for ra, rb in zip(a, b):
        assert ra.state == rb.state
        assert np.array_equal(ra.joints, rb.joints, equal_nan=True)
        assert np.array_equal(ra.confidence, rb.confidence) and np.array_equal(ra.labels, rb.labels)
    if fit.get("phantom_cover"):  # and the cover did work here: without it the fit differs
        c = _run("man", "compiled", **{k: v for k, v in fit.items() if not k.startswith("phantom_cover")})
        assert any(not np.array_equal(ra.labels, rc.labels) for ra, rc in zip(a, c))


def test_kernels_choice() -> None:
    assert kernels_for("numpy") is lb.NUMPY
    assert kernels_for("compiled").name == "compiled" and kernels_for("auto").name == "compiled"
    with pytest.raises(Exception):
        PadConfig.model_validate({"fit": {"kernels": "fortran"}})


def test_compiled_without_numba_is_a_clear_config_error(monkeypatch: pytest.MonkeyPatch) -> None:
    import builtins

    real = builtins.__import__

    def no_numba(name, *a, **k):
        if name == "bodypad.pipeline.fit.compiled" or name.startswith("numba"):
            raise ImportError("No module named 'numba'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_numba)
    with pytest.raises(ConfigError, match="fit.kernels"):
        kernels_for("compiled")
    assert kernels_for("auto") is lb.NUMPY  # with a warning: the same results, slower


def test_no_frame_pays_for_a_compilation() -> None:
    # kernels_for warms every kernel up for the types the tracker passes: a type first seen mid-track would
    # compile there (a second's stall in one frame of a live pad)
    import numba

    from bodypad.pipeline.fit import compiled

    kernels_for("compiled")
    jitted = {n: f for n, f in vars(compiled).items() if isinstance(f, numba.core.registry.CPUDispatcher)}
    before = {n: len(f.signatures) for n, f in jitted.items()}
    assert sum(before.values()) >= 15  # the entry points (helpers called only from kernels have none of their own)
    _run("man", "compiled")
    _run("man", "compiled", limb_mode="paper", end_from_extremity=True, torso_axis="pivot")
    assert {n: len(f.signatures) for n, f in jitted.items()} == before
