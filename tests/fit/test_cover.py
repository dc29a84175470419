"""The phantom cover (bodypad.pipeline.fit.cover): a visual hull's ghosts out, the body kept.

Two poles seen by two cameras at right angles carve four: the two real ones and two ghosts where the
cameras' cones of different poles cross. The silhouettes need only two of the four; the cover keeps the
two nearest the tracked skeleton.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from bodypad.camera import Camera, look_at
from bodypad.models.skeleton import JOINT_INDEX as J
from bodypad.pipeline.fit import cover

VOXEL = 0.02
POLES = {"a": (0.25, -0.2), "b": (-0.2, 0.25)}  # (x, y) of the two real poles
GHOSTS = {"g1": (-0.2, -0.2), "g2": (0.25, 0.25)}  # where their cones cross
R_POLE = 0.05


def _cameras(n: int = 2) -> list[Camera]:
    K = np.array([[500.0, 0, 319.5], [0, 500.0, 239.5], [0, 0, 1]])
    cams = []
    for k in range(n):  # looking along -x and -y (and the opposite ones for n = 4)
        a = np.pi * k / 2 + 0.01
        eye = np.array([3.0 * np.cos(a), 3.0 * np.sin(a), 1.0])
        R, t = look_at(eye, np.array([0.0, 0.0, 1.0]))
        cams.append(Camera.from_parts(name=f"c{k}", size=(640, 480), K=K, dist=np.zeros(5), R=R, t=t))
    return cams


def _pole_points(x: float, y: float) -> np.ndarray:
    th = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    z = np.linspace(0.6, 1.4, 9)
    T, Z = np.meshgrid(th, z)
    return np.stack([x + R_POLE * np.cos(T), y + R_POLE * np.sin(T), Z], -1).reshape(-1, 3)


def _hull(cams: list[Camera]) -> tuple[np.ndarray, np.ndarray]:
    """Centres and grid indices of the visual hull of the two real poles."""
    masks = []
    for cam in cams:
        m = np.zeros((480, 640), np.uint8)
        for x, y in POLES.values():
            uv = cam.project(_pole_points(x, y))
            cv2.fillConvexPoly(m, cv2.convexHull(np.round(uv).astype(np.int32)), 1)
        masks.append(m.astype(bool))
    ax = np.arange(-0.5, 0.5, VOXEL) + VOXEL / 2
    zz = np.arange(0.5, 1.5, VOXEL) + VOXEL / 2
    X, Y, Z = np.meshgrid(ax, ax, zz, indexing="ij")
    centres = np.stack([X, Y, Z], -1).reshape(-1, 3)
    inside = np.ones(len(centres), bool)
    for cam, m in zip(cams, masks):
        uv = np.round(cam.project(centres)).astype(int)
        ok = (uv[:, 0] >= 0) & (uv[:, 0] < 640) & (uv[:, 1] >= 0) & (uv[:, 1] < 480)
        inside &= ok
        inside[ok] &= m[uv[ok, 1], uv[ok, 0]]
    c = centres[inside]
    return c, np.round((c - [-0.5, -0.5, 0.5]) / VOXEL - 0.5).astype(np.int64)


def _near(centres: np.ndarray, where: dict) -> dict[str, np.ndarray]:
    return {k: np.hypot(centres[:, 0] - x, centres[:, 1] - y) < R_POLE + VOXEL for k, (x, y) in where.items()}


def _skeleton_on(p: tuple[float, float], q: tuple[float, float]) -> np.ndarray:
    """A skeleton with only its two arms: the left one along pole ``p``, the right one along ``q``."""
    j = np.full((15, 3), np.nan)
    for side, (x, y) in (("left", p), ("right", q)):
        j[J[f"{side}_shoulder"]] = (x, y, 1.4)
        j[J[f"{side}_elbow"]] = (x, y, 1.0)
        j[J[f"{side}_hand"]] = (x, y, 0.6)
    return j


def _axis(centres: np.ndarray, where: dict) -> dict[str, np.ndarray]:
    return {k: np.hypot(centres[:, 0] - x, centres[:, 1] - y) < 0.5 * R_POLE for k, (x, y) in where.items()}


def test_two_poles_carve_four_and_the_cover_keeps_the_two_the_skeleton_tracks():
    cams = _cameras(2)
    centres, ijk = _hull(cams)
    real, ghost = _near(centres, POLES), _near(centres, GHOSTS)
    assert all(v.sum() > 100 for v in (*real.values(), *ghost.values()))  # the scene has its ghosts
    radii = np.full(10, R_POLE)

    keep = cover.phantom_free(cams, centres, ijk, VOXEL, _skeleton_on(POLES["a"], POLES["b"]), radii=radii, grow=1)
    for k, axis in _axis(centres, POLES).items():
        assert keep[axis].all(), k  # the real poles' insides kept
        assert keep[real[k]].mean() > 0.8, k  # and most of their outsides (two views see a pole as a square)
    for k in ghost:
        assert keep[ghost[k]].mean() < 0.05, k  # the ghosts gone
    with_two = keep.copy()
    keep = cover.phantom_free(cams, centres, ijk, VOXEL, _skeleton_on(POLES["a"], POLES["b"]), radii=radii, grow=2)
    assert all(keep[real[k]].all() for k in real) and all(keep[ghost[k]].mean() < 0.05 for k in ghost)
    assert keep.sum() > with_two.sum()

    # the silhouettes cannot tell: tracked along the ghosts, the cover keeps the ghosts instead
    keep = cover.phantom_free(cams, centres, ijk, VOXEL, _skeleton_on(GHOSTS["g1"], GHOSTS["g2"]), radii=radii, grow=1)
    assert all(keep[ghost[k]].mean() > 0.8 for k in ghost)
    assert all(keep[real[k]].mean() < 0.05 for k in real)


def test_the_needed_core_still_covers_every_cell_the_hull_covered():
    cams = _cameras(2)
    centres, _ = _hull(cams)
    core = cover.needed_voxels(cams, centres, VOXEL, _skeleton_on(POLES["a"], POLES["b"]))
    start, cells, n = cover.footprint_cells(cover.project(cams, centres, VOXEL))
    owner = np.repeat(np.arange(len(centres)), np.diff(start))
    assert set(cells.tolist()) == set(cells[core[owner]].tolist())
    assert core.sum() < 0.5 * len(centres)  # and it is a core: the ghosts and the poles' insides are out


def test_a_hull_with_nothing_to_spare_keeps_its_inside_and_its_outline():
    """One pole seen by two cameras has no ghost: the cover keeps its inside and, grown back, most of it."""
    cams = _cameras(2)
    saved = dict(POLES)
    try:
        del POLES["b"]
        centres, ijk = _hull(cams)
    finally:
        POLES.update(saved)
    j = _skeleton_on(POLES["a"], POLES["a"])
    keep = cover.phantom_free(cams, centres, ijk, VOXEL, j, radii=np.full(10, R_POLE), grow=1)
    assert keep[_axis(centres, {"a": POLES["a"]})["a"]].all()
    assert keep.mean() > 0.8
    start, cells, _ = cover.footprint_cells(cover.project(cams, centres, VOXEL))
    owner = np.repeat(np.arange(len(centres)), np.diff(start))
    assert set(cells.tolist()) == set(cells[keep[owner]].tolist())  # its outline in both views whole


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_cover_keeps_what_its_definition_keeps(seed):
    """Both paths on the poles' hull (two and four cameras, cell sizes, growing 0-2, skeletons anywhere in the
    scene) and on random subsets of it (holes, lone voxels, the box's edges)."""
    pytest.importorskip("numba")
    from bodypad.pipeline.fit import _cover_nb

    rng = np.random.default_rng(seed)
    cams = _cameras(2 + 2 * (seed % 2))
    centres, ijk = _hull(cams)
    if seed >= 3:
        sub = np.sort(rng.choice(len(centres), len(centres) // (seed - 1), replace=False))
        centres, ijk = centres[sub], ijk[sub]
    j = _skeleton_on(tuple(rng.uniform(-0.3, 0.3, 2)), tuple(rng.uniform(-0.3, 0.3, 2)))
    radii = rng.uniform(0, 0.08, 10)
    a = cover.skeleton_distance(centres, j, radii)
    b = _cover_nb.skeleton_distance(centres, j, radii, cover._EDGES)
    np.testing.assert_array_equal(a, b)
    for grow in (0, 1, 2):
        for cell in (0.3, 0.5, 1.0):
            kw = dict(radii=radii, cell=cell, grow=grow)
            plain = cover.phantom_free(cams, centres, ijk, VOXEL, j, compiled=False, **kw)
            fast = cover.phantom_free(cams, centres, ijk, VOXEL, j, compiled=True, **kw)
            np.testing.assert_array_equal(plain, fast)
            assert 0 < plain.sum() < len(plain)


def test_the_covers_projection_is_the_cameras():
    """The cover's element-by-element projection is :meth:`Camera.project` (to 1e-9 px), on both paths to the
    bit, with the synthetic rig's lens distortion."""
    pytest.importorskip("numba")
    from bodypad.camera import CameraGroup
    from bodypad.synthetic.rig import make_rig

    cams = CameraGroup.from_rig(make_rig(4)).cameras
    pts = np.random.default_rng(1).uniform([-1.5, -1.5, 0.0], [1.5, 1.5, 2.2], (5000, 3))
    plain, fast = (cover.project(cams, pts, VOXEL, compiled=c) for c in (False, True))
    for k, cam in enumerate(cams):
        uv = cam.project(pts)
        ok = plain.seen[k]
        assert 0.2 < ok.mean() < 1.0  # some outside the image
        np.testing.assert_allclose(plain.u[k, ok], uv[ok, 0], atol=1e-9)
        np.testing.assert_allclose(plain.v[k, ok], uv[ok, 1], atol=1e-9)
    for f in ("u", "v", "half", "seen", "px", "nu", "nv"):
        np.testing.assert_array_equal(getattr(plain, f), getattr(fast, f), err_msg=f)


def test_of_two_voxels_on_one_ray_the_cover_keeps_the_one_nearer_the_skeleton():
    cam = _cameras(1)[0]  # at (3, 0, 1), looking along -x
    near, far = np.array([0.5, 0.0, 1.0]), np.array([-0.5, 0.0, 1.0])  # one ray, 1 m apart
    start, cells, _ = cover.footprint_cells(cover.project([cam], np.stack([near, far]), VOXEL))
    assert cells[start[0]:start[1]].tolist() == cells[start[1]:start[2]].tolist()  # the same one cell
    j = _skeleton_on((-0.5, 0.0), (-0.5, 0.0))  # tracked at the far one
    assert cover.needed_voxels([cam], np.stack([near, far]), VOXEL, j).tolist() == [False, True]
    j = _skeleton_on((0.5, 0.0), (0.5, 0.0))
    assert cover.needed_voxels([cam], np.stack([near, far]), VOXEL, j).tolist() == [True, False]
    # a voxel behind the camera has no cells, and nothing needs it
    start, cells, _ = cover.footprint_cells(cover.project([cam], np.array([[6.0, 0.0, 1.0]]), VOXEL))
    assert len(cells) == 0
    assert not cover.needed_voxels([cam], np.array([[6.0, 0.0, 1.0]]), VOXEL, j).any()


# --- the tracker with the cover, on a carved capsule body ---------------------------------------------------

def _carved(j: np.ndarray, cams: list) -> "Hull":
    """The capsule body of tests/fit/body.py around ``j`` as four 640×480 views carve it: silhouettes from its
    10 mm voxels, then every 20 mm grid voxel whose centre falls inside all of them (the visual hull, phantoms
    and all)."""
    from bodypad.pipeline.types import Hull

    from .body import GRID, occupancy

    fine = type(GRID)(lo=GRID.lo, hi=GRID.hi, voxel_m=0.01)
    solid = occupancy(j, fine).centres
    lo, vm = np.asarray(GRID.lo), GRID.voxel_m
    a = np.floor((j.min(0) - 0.45 - lo) / vm).astype(int).clip(0)
    b = np.minimum(np.ceil((j.max(0) + 0.45 - lo) / vm).astype(int), GRID.shape)
    idx = np.stack(np.meshgrid(*[np.arange(p, q) for p, q in zip(a, b)], indexing="ij"), -1).reshape(-1, 3)
    cen = lo + (idx + 0.5) * vm
    inside = np.ones(len(cen), bool)
    for cam in cams:
        w, h = cam.size
        mask = np.zeros((h, w), np.uint8)
        uv = np.round(cam.project(solid)).astype(int)
        ok = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
        mask[uv[ok, 1], uv[ok, 0]] = 1
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8)).astype(bool)
        uv = np.round(cam.project(cen)).astype(int)
        ok = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
        inside &= ok
        inside[ok] &= mask[uv[ok, 1], uv[ok, 0]]
    ijk = idx[inside].astype(np.int32)
    return Hull(indices=ijk, centres=lo + (ijk + 0.5) * vm, views=np.full(len(ijk), 4, np.uint8), n_views=4,
                voxel_m=vm)


def test_arms_held_forward_are_tracked_through_the_phantom_in_front_of_the_chest():
    """Both arms raised forward: four views carve a wedge of phantom between and under them; the plain fit's
    arms follow it (measured 82 mm over the 15 points), with the cover they stay on the arms (20 mm)."""
    from bodypad.camera import CameraGroup
    from bodypad.models.config.fit import FitConfig
    from bodypad.pipeline.fit import Tracker
    from bodypad.synthetic.rig import make_rig

    from .body import GRID, skeleton

    cams = CameraGroup.from_rig(make_rig(4)).cameras
    down, fwd = skeleton(), skeleton(left_arm=((0, 1, 0), (0, 1, 0)), right_arm=((0, 1, 0), (0, 1, 0)))
    frames = []
    for i in range(22):  # arms down, raised over 10 frames, held
        a = min(1.0, max(0.0, (i - 4) / 10))
        j = (1 - a) * down + a * fwd
        frames.append((j, _carved(j, cams)))
    err = {}
    for on in (False, True):
        tr = Tracker(FitConfig(phantom_cover=on), GRID, cameras=cams)
        res = [tr.update(h, 0.04 * i) for i, (_, h) in enumerate(frames)]
        assert all(r.tracked for r in res)
        e = np.array([np.linalg.norm(r.joints - j, axis=1) for r, (j, _) in zip(res, frames)])
        err[on] = e[-6:]
    assert err[True].mean() < 0.035, err[True].mean()
    assert err[True][:, [J["left_hand"], J["right_hand"]]].max() < 0.07
    assert err[True].mean() < 0.5 * err[False].mean(), (err[True].mean(), err[False].mean())
