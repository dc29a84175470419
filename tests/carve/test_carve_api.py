"""The carver's contract: output fields, errors at the boundary, memory guard, camera set changes, the play volume."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from bodypad.camera import CameraGroup
from bodypad.errors import BodypadInputError, ResourceLimitError, RigError
from bodypad.models.camera import Rig
from bodypad.models.config.carve import CarveConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.carve import Carver, default_grid
from bodypad.pipeline.carve_choice import PathChooser
from bodypad.pipeline.carve_lut import estimate_lut_mb
from bodypad.pipeline.carve_volume import coverage
from carve_scene import masks_sequence, player_masks, ring_rig

GRID = VoxelGridSpec(lo=(-1, -1, 0), hi=(1, 1, 2.2), voxel_m=0.05)


@pytest.fixture(scope="module")
def small():
    cams = ring_rig(4, size=(160, 120), f=130.0)
    return cams, Carver(cams, GRID, CarveConfig())


def test_hull_fields_describe_the_player(small):
    cams, carver = small
    hull = carver.carve(player_masks(cams, 0.0))
    assert hull.indices.dtype == np.int32 and hull.indices.shape == (len(hull), 3)
    assert hull.centres.dtype == np.float64 and hull.centres.shape == (len(hull), 3)
    assert hull.views.dtype == np.uint8 and hull.n_views == 4 and hull.voxel_m == GRID.voxel_m
    assert hull.indices.flags.c_contiguous and hull.centres.flags.c_contiguous
    np.testing.assert_allclose(hull.centres, GRID.index_to_centre(hull.indices))
    assert np.all(hull.views == 4)  # every camera sees the whole volume here, tolerance 0
    lo, hi = hull.centres.min(axis=0), hull.centres.max(axis=0)
    assert 1.55 < hi[2] - lo[2] + GRID.voxel_m < 1.95  # about the player's height
    assert lo[2] < 0.1


def test_tolerance_keeps_a_limb_cut_in_one_view(small):
    cams, _ = small
    masks = player_masks(cams, 0.0)
    holed = [m.copy() for m in masks]
    holed[0][:, :] = False  # a whole silhouette lost in one view
    strict = Carver(cams, GRID, CarveConfig(tolerance=0), lut=small[1].lut).carve(holed)
    tolerant = Carver(cams, GRID, CarveConfig(tolerance=1), lut=small[1].lut).carve(holed)
    full = small[1].carve(masks)
    assert len(strict) == 0
    assert set(map(tuple, full.indices)) <= set(map(tuple, tolerant.indices))
    assert tolerant.views.min() >= 3


def test_absent_camera_abstains_and_comes_back(small):
    cams, _ = small
    carver = Carver(cams, GRID, CarveConfig(path="incremental"), lut=small[1].lut)
    masks = player_masks(cams, 0.0)
    four = carver.carve(masks)
    three = carver.carve([None, *masks[1:]])
    assert three.n_views == 3 and carver.stats.resets == 2
    assert set(map(tuple, four.indices)) < set(map(tuple, three.indices))  # one view fewer carves less
    again = carver.carve(masks)
    np.testing.assert_array_equal(again.indices, four.indices)
    assert len(carver.carve([None] * 4)) == 0


@pytest.mark.parametrize("masks, field", [
    (lambda m: m[:3], "masks"),
    (lambda m: [m[0][:-1], *m[1:]], "masks[0]"),
    (lambda m: [m[0].astype(np.float32), *m[1:]], "masks[0]"),
])
def test_bad_masks_are_input_errors(small, masks, field):
    cams, carver = small
    with pytest.raises(BodypadInputError) as e:
        carver.carve(masks(player_masks(cams, 0.0)))
    assert e.value.field == field


def test_uint8_masks_equal_bool_masks(small):
    cams, carver = small
    m = player_masks(cams, 0.3)
    a = carver.carve(m, path="full")
    b = carver.carve([x.astype(np.uint8) * 255 for x in m], path="full")
    np.testing.assert_array_equal(a.indices, b.indices)


def test_memory_guard_refuses_before_building():
    cams = ring_rig(4)
    grid = VoxelGridSpec(lo=(-1, -1, 0), hi=(1, 1, 2.2), voxel_m=0.01)
    est = estimate_lut_mb(grid, [c.size for c in cams])
    with pytest.raises(ResourceLimitError) as e:
        Carver(cams, grid, CarveConfig(voxel_m=0.01, max_memory_mb=100))
    assert e.value.field == "carve.max_memory_mb"
    assert f"{est:.0f} MB" in str(e.value) and "100 MB" in str(e.value)


def test_memory_estimate_bounds_the_real_tables(small):
    cams, carver = small
    assert carver.lut.mb <= estimate_lut_mb(GRID, [c.size for c in cams])
    assert carver.lut.mb > 0.5 * estimate_lut_mb(GRID, [c.size for c in cams])
    assert carver.stats.lut_build_s > 0 and carver.stats.lut_mb == carver.lut.mb


def test_shared_tables_must_match(small):
    cams, carver = small
    other = VoxelGridSpec(lo=(-1, -1, 0), hi=(1, 1, 2.0), voxel_m=0.05)
    with pytest.raises(BodypadInputError):
        Carver(cams, other, CarveConfig(), lut=carver.lut)


def test_auto_gives_the_same_hull_whatever_it_picks(small):
    cams, carver = small
    auto = Carver(cams, GRID, CarveConfig(path="auto"), lut=carver.lut)
    frames = [player_masks(cams, 0.0)] * 8 + masks_sequence(cams, 6, t0=0.5)  # still, then moving
    for m in frames:
        np.testing.assert_array_equal(auto.carve(m).indices, carver.carve(m, path="full").indices)
    assert auto.stats.auto_choices["full"] >= 1  # the start has no incremental state
    assert sum(auto.stats.auto_choices.values()) == len(frames)


def test_chooser_picks_the_cheaper_prediction():
    ch = PathChooser(refresh=10**6)
    kw = dict(hull_size=1000, full_voted=5000, mean_list=10.0)
    assert ch.choose(frame=0, changed_pixels=10, **kw) == "full"  # never measured: full first
    ch.observe("full", 6.0, 6000, 0)
    ch.observe("incremental", 2.0, 2000, 1, changed_pixels=100, updates=1000)
    assert ch.choose(frame=2, changed_pixels=50, **kw) == "incremental"  # 1 ms·(50·10 + 1000)/1000 = 1.5 < 6
    assert ch.choose(frame=3, changed_pixels=2000, **kw) == "full"  # 21 ms > 6 ms


def test_chooser_learns_a_fixed_cost():
    ch = PathChooser(refresh=10**6)
    for i, w in enumerate((1000, 3000, 5000, 7000)):  # 2 ms + 1 µs per unit
        ch.observe("incremental", 2.0 + 0.001 * w, w, i, changed_pixels=w // 10, updates=w)
    ch.observe("full", 4.0, 4000, 5)
    pred = ch.predict(changed_pixels=0, hull_size=0, full_voted=4000, mean_list=10.0)
    assert pred["incremental"] == pytest.approx(2.0, abs=0.05)  # the fixed cost stays when nothing changes
    assert pred["full"] == pytest.approx(4.0)


def test_chooser_catches_up_when_the_scene_is_still():
    ch = PathChooser(refresh=10**6, still_frames=5)
    ch.observe("full", 2.0, 10_000, 0)
    ch.observe("incremental", 20.0, 100_000, 1, changed_pixels=10_000, updates=100_000)
    kw = dict(hull_size=1000, full_voted=9000, mean_list=10.0)
    picks = [ch.choose(frame=2 + i, changed_pixels=9000, **kw) for i in range(5)]  # stale state, constant diff
    assert picks[:4] == ["full"] * 4 and picks[4] == "incremental"
    ch.observe("incremental", 20.0, 100_000, 6, changed_pixels=9000, updates=90_000)  # the catch-up ran
    moving = [ch.choose(frame=10 + i, changed_pixels=9000 + 700 * i, **kw) for i in range(6)]
    assert moving == ["full"] * 6


def test_default_grid_prefers_config_then_metadata_then_cameras():
    cams = ring_rig(4)
    rig = cams.to_rig()
    cfg = CarveConfig(bounds=((-0.5, -0.5, 0.0), (0.5, 0.5, 2.0)), voxel_m=0.03)
    g = default_grid(rig, cfg)
    assert (g.lo, g.hi, g.voxel_m) == ((-0.5, -0.5, 0.0), (0.5, 0.5, 2.0), 0.03)
    meta = cams.to_rig(metadata={"play_volume": [[-1, -1, 0], [1, 1, 2.2]]})
    assert default_grid(meta).lo == (-1.0, -1.0, 0.0)
    derived = default_grid(rig, CarveConfig())
    assert derived.lo[2] == 0.0 and derived.hi[2] == pytest.approx(2.2)
    # the player's floor area (around the ring's centre) is inside and seen by ≥ n − 1 cameras
    assert derived.lo[0] < -0.5 and derived.hi[0] > 0.5 and derived.lo[1] < -0.5 and derived.hi[1] > 0.5
    assert max(map(abs, derived.lo[:2] + derived.hi[:2])) < 3.2  # inside the ring of cameras
    # the box is the bounding box of qualifying floor: some floor point near each side qualifies
    xs = np.linspace(derived.lo[0], derived.hi[0], 80)
    ys = np.linspace(derived.lo[1], derived.hi[1], 80)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    ok = (coverage(cams, pts) >= 3) & (coverage(cams, pts + [0, 0, 1.0]) >= 3)
    q = pts[ok]
    assert q[:, 0].min() < derived.lo[0] + 0.1 and q[:, 0].max() > derived.hi[0] - 0.1
    assert q[:, 1].min() < derived.lo[1] + 0.1 and q[:, 1].max() > derived.hi[1] - 0.1


def test_default_grid_refuses_a_rig_that_sees_no_floor():
    from bodypad.camera import Camera, look_at

    R, t = look_at(np.array([0, 0, 2.0]), np.array([5.0, 0, 4.0]))  # looking up and away
    cam = Camera.from_parts(name="c", size=(64, 48), K=np.array([[50, 0, 32], [0, 50, 24], [0, 0, 1.0]]),
                            dist=np.zeros(5), R=R, t=t)
    with pytest.raises(RigError):
        default_grid(CameraGroup([cam]).to_rig())


@pytest.mark.realdata
def test_pose2sim_volume_holds_its_player(pose2sim_demo):
    """The Pose2Sim player stands around x ≈ −1.6 … −0.3 m, off the origin: the derived volume must hold him."""
    data = tomllib.loads((pose2sim_demo / "calibration" / "Calib_qualisys.toml").read_text())
    rig = Rig.model_validate({"cameras": [v for k, v in data.items() if k != "metadata"]})
    g = default_grid(rig, CarveConfig())
    assert g.lo[0] <= -1.6 and g.hi[0] >= -0.3
    assert g.hi[2] == pytest.approx(2.2) and g.count * 0.02**3 < 40  # a room, not a stadium


def test_moving_sequence_never_repeats():
    cams = ring_rig(2, size=(80, 60), f=65.0)
    seq = masks_sequence(cams, 4)
    assert all((a[0] != b[0]).any() for a, b in zip(seq, seq[1:]))
