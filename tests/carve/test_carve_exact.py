"""Exactness: every carving path equals a brute-force projection of every voxel centre.

Random rigs (1–5 cameras, distortion, some looking partly away so voxels fall
outside images or behind cameras), random grids and random mask sequences
(some cameras absent) → the incremental path, the full (coarse-to-fine)
path, the automatic choice and a random mix of paths give the same voxel
set and the same per-voxel view counts as brute force.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bodypad.camera import Camera, CameraGroup, look_at
from bodypad.models.config.carve import CarveConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.carve import Carver, brute_force_hull


def reference_hull(cameras: CameraGroup, grid: VoxelGridSpec, masks, *, tolerance: int, min_views: int) -> dict:
    """The documented rule written out independently: {(i, j, k): votes}.

    A camera sees a voxel when its centre is in front of it and, rounded to
    the nearest pixel (half up), inside its image; absent cameras (None) and
    cameras that do not see a voxel abstain; keep votes ≥ max(seen − k, min_views).
    """
    centres = grid.centres()
    seen = np.zeros(len(centres), int)
    votes = np.zeros(len(centres), int)
    for cam, m in zip(cameras, masks):
        if m is None:
            continue
        uv, z = cam.project(centres, return_depth=True)
        w, h = cam.size
        with np.errstate(invalid="ignore"):
            ok = (z > 0) & (uv[:, 0] > -0.5) & (uv[:, 0] < w - 0.5) & (uv[:, 1] > -0.5) & (uv[:, 1] < h - 0.5)
        u = np.floor(uv[ok, 0] + 0.5).astype(int)
        v = np.floor(uv[ok, 1] + 0.5).astype(int)
        seen[ok] += 1
        votes[ok] += np.asarray(m)[v, u].astype(bool)
    keep = votes >= np.maximum(seen - tolerance, min_views)
    ijk = np.stack(np.unravel_index(np.flatnonzero(keep), grid.shape), axis=1)
    return {tuple(int(x) for x in r): int(n) for r, n in zip(ijk, votes[keep])}


def as_dict(hull) -> dict:
    return {tuple(int(x) for x in r): int(n) for r, n in zip(hull.indices, hull.views)}


@st.composite
def scenes(draw):
    """(cameras, grid, mask sequence, tolerance, min_views)."""
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    n_cams = draw(st.integers(1, 5))
    voxel = draw(st.sampled_from([0.05, 0.07, 0.1, 0.13]))
    ext = rng.uniform(0.3, 1.6, 3)
    lo = rng.uniform(-1, 1, 3)
    grid = VoxelGridSpec(lo=tuple(lo), hi=tuple(lo + ext), voxel_m=voxel)
    centre = lo + ext / 2
    cams = []
    for c in range(n_cams):
        w, h = int(rng.integers(24, 97)), int(rng.integers(20, 81))
        f = rng.uniform(0.5, 1.3) * w
        K = np.array([[f, 0, rng.uniform(0.3, 0.7) * w], [0, f * rng.uniform(0.9, 1.1), rng.uniform(0.3, 0.7) * h],
                      [0, 0, 1.0]])
        dist = np.array([rng.uniform(-0.25, 0.1), rng.uniform(-0.05, 0.05), rng.uniform(-0.01, 0.01),
                         rng.uniform(-0.01, 0.01), 0.0])
        a = rng.uniform(0, 2 * np.pi)
        r = rng.uniform(0.6, 3.5)  # close cameras sit inside or near the grid: voxels behind them
        eye = centre + np.array([r * np.cos(a), r * np.sin(a), rng.uniform(-0.5, 1.5)])
        target = centre + rng.normal(0, 0.5, 3)
        R, t = look_at(eye, target)
        cams.append(Camera.from_parts(name=f"c{c}", size=(w, h), K=K, dist=dist, R=R, t=t))
    cameras = CameraGroup(cams)
    n_frames = draw(st.integers(1, 5))
    frames = []
    prev = []
    for c in cams:  # a blob plus noise per camera
        w, h = c.size
        yy, xx = np.mgrid[0:h, 0:w]
        cx, cy, rx, ry = rng.uniform(0, w), rng.uniform(0, h), rng.uniform(2, w), rng.uniform(2, h)
        m = (((xx - cx) / rx) ** 2 + ((yy - cy) / ry) ** 2 < 1) ^ (rng.random((h, w)) < 0.05)
        prev.append(m)
    for _ in range(n_frames):
        cur = []
        for m in prev:  # move a little, flip a few pixels
            m = np.roll(m, (int(rng.integers(-2, 3)), int(rng.integers(-2, 3))), axis=(0, 1))
            m = m ^ (rng.random(m.shape) < rng.choice([0.0, 0.01, 0.2]))
            cur.append(m)
        prev = cur
        frames.append([None if rng.random() < 0.15 else (m if rng.random() < 0.5 else m.astype(np.uint8) * 255)
                       for m in cur])
    tolerance = draw(st.integers(0, 2))
    min_views = draw(st.integers(1, 3))
    return cameras, grid, frames, tolerance, min_views


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes(), st.randoms(use_true_random=False))
def test_every_path_equals_brute_force(scene, rnd):
    cameras, grid, frames, tolerance, min_views = scene
    cfg = CarveConfig(tolerance=tolerance, min_views=min_views)
    carvers = {p: Carver(cameras, grid, cfg) for p in ("incremental", "full", "auto", "mixed")}
    for masks in frames:
        ref = reference_hull(cameras, grid, masks, tolerance=tolerance, min_views=min_views)
        bf_ijk, bf_votes = brute_force_hull(cameras, grid, masks, tolerance=tolerance, min_views=min_views)
        assert {tuple(r): int(v) for r, v in zip(bf_ijk.tolist(), bf_votes)} == ref
        for name, carver in carvers.items():
            path = rnd.choice(["incremental", "full"]) if name == "mixed" else name
            hull = carver.carve(masks, path=None if name == "auto" else path)
            assert as_dict(hull) == ref, f"path {name} ({path}) differs from brute force"
            assert hull.n_views == sum(m is not None for m in masks)
            np.testing.assert_allclose(hull.centres, grid.index_to_centre(hull.indices))


def test_paths_agree_on_the_moving_player():
    """A walking player over 8 frames at 5 cm: the incremental and the full path give identical arrays."""
    from carve_scene import masks_sequence, ring_rig

    cameras = ring_rig(4, size=(160, 120), f=130.0)
    grid = VoxelGridSpec(lo=(-1, -1, 0), hi=(1, 1, 2.2), voxel_m=0.05)
    inc = Carver(cameras, grid, CarveConfig(path="incremental"))
    full = Carver(cameras, grid, CarveConfig(path="full"))
    sizes = []
    for masks in masks_sequence(cameras, 8, fps=5.0):
        a, b = inc.carve(masks), full.carve(masks)
        np.testing.assert_array_equal(a.indices, b.indices)
        np.testing.assert_array_equal(a.views, b.views)
        assert as_dict(a) == reference_hull(cameras, grid, masks, tolerance=0, min_views=2)
        sizes.append(len(a))
    assert min(sizes) > 50  # the player is really there
    assert inc.stats.incremental_frames == 8 and full.stats.full_frames == 8
