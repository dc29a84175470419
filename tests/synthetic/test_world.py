"""The World's interface, its rig, determinism, and that pipeline-facing frames carry no truth."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bodypad.camera import CameraGroup
from bodypad.errors import BodypadInputError
from bodypad.models.camera import Rig
from bodypad.synthetic import Phase, Truth, World, make_rig


def test_interface_shapes_and_types(small) -> None:
    w = World("man", motion="commands", size=small, seconds=3.0)
    assert isinstance(w.rig, Rig) and isinstance(w.cameras, CameraGroup) and len(w.cameras) == 4
    assert w.n_frames == 75 and w.fps == 25.0
    lo, hi = w.play_volume
    assert np.all(hi - lo > [1.9, 1.9, 2.1])
    images = w.frame(60)
    assert len(images) == 4
    for im in images:
        assert type(im) is np.ndarray and im.dtype == np.uint8 and im.shape == (240, 320, 3)
    ims, t = w.render(60)
    assert isinstance(t, Truth) and t.index == 60 and t.t == pytest.approx(2.4)
    assert t.joints.shape == (15, 3) and t.radii.shape == (15,) and np.all(t.radii > 0.015)
    assert len(t.player_masks) == len(t.shadow_masks) == len(t.part_labels) == 4
    assert t.player_masks[0].dtype == bool and t.player_masks[0].shape == (240, 320)
    assert t.player_present and t.in_volume and len(t.camera_dark) == 4
    assert w.truth_joints().shape == (75, 15, 3) and len(w.truth_poses()) == 75
    # the empty start: no player, no label
    t0 = w.truth(0)
    assert not t0.player_present and t0.pose is None and t0.phase == "empty" and not t0.player_masks[0].any()
    with pytest.raises(IndexError):
        w.frame(75)


@pytest.mark.parametrize("n", [2, 3, 4, 6, 8])
def test_rig_layout(n: int) -> None:
    cams = CameraGroup.from_rig(make_rig(n))
    centres = np.array([c.centre for c in cams])
    assert np.allclose(centres[:, 2], 1.9, atol=0.1), "cameras about 1.9 m high"
    r = np.linalg.norm(centres[:, :2], axis=1)
    assert np.all((r > 2.0) & (r < 2.6)), "around a ~3 × 3 m play area"
    axes = np.array([c.R[2] for c in cams])  # optical axes, world
    for i in range(n):
        for j in range(i + 1, n):
            ang = np.degrees(np.arccos(np.clip(axes[i] @ axes[j], -1, 1)))
            assert ang < 168.0, f"cameras {i} and {j} face each other ({ang:.1f}°)"
    for c in cams:
        assert 0.02 < abs(c.dist[0]) < 0.15, "mild lens distortion"
        # aimed at the player: the play area's centre near the image centre
        u, v = c.project(np.array([[0.0, 0.0, 1.0]]))[0]
        assert abs(u - c.size[0] / 2) < 20 and abs(v - c.size[1] / 2) < 40


@pytest.mark.parametrize("subject", ["woman", "man", "broad_man"])
def test_every_camera_sees_the_whole_player_at_the_centre(subject: str) -> None:
    for pose in ("ypose", "tpose", "bow"):
        w = World(subject, motion=[Phase(pose, 2.0)], seconds=0.5, scenario=(), size=(160, 120))
        j = w.truth_joints()[5]
        for cam in w.cameras:
            assert cam.in_image(cam.project(j)).all(), (subject, pose, cam.name)


def test_bad_options_are_input_errors() -> None:
    for kw in ({"cameras": 1}, {"cameras": 9}, {"subject": "giant"}, {"motion": "dance"}, {"fps": 0.0},
               {"scenario": ("earthquake",)}, {"motion": []}, {"seconds": -1.0}):
        args = {"subject": kw.pop("subject", "man"), **kw}
        with pytest.raises(BodypadInputError):
            World(args.pop("subject"), **args)
    with pytest.raises(BodypadInputError):
        Phase("moonwalk", 1.0)


def test_deterministic_for_a_seed(small) -> None:
    a = World("woman", motion="session", size=small, seed=3, seconds=8.0)
    b = World("woman", motion="session", size=small, seed=3, seconds=8.0)
    c = World("woman", motion="session", size=small, seed=4, seconds=8.0)
    # random access in another order gives the same frames
    for i in (120, 60, 61):
        fa = a.frame(i)
        for k in (199, 61, 120):
            b.frame(k)
        fb = b.frame(i)
        assert all(np.array_equal(x, y) for x, y in zip(fa, fb))
    assert not np.array_equal(a.frame(60)[0], c.frame(60)[0]), "another seed, other noise"
    assert np.array_equal(a.truth_joints(), b.truth_joints(), equal_nan=True)
    ta, tb = a.truth(100), b.truth(100)
    assert all(np.array_equal(x, y) for x, y in zip(ta.part_labels, tb.part_labels))


def test_frames_carry_no_truth(small) -> None:
    """What the pipeline gets (World.frame, the backend's FrameSets) is plain images and nothing else."""
    import bodypad

    w = World("man", motion="commands", size=small, seconds=3.0)
    for im in w.frame(60):
        assert type(im) is np.ndarray and im.dtype == np.uint8 and im.ndim == 3
    reg = bodypad.make_plugin_manager()
    backend = reg.backend("synthetic")("synthetic://?subject=man&motion=commands&seconds=3&width=320&height=240")
    with backend:
        for fs in backend:
            if fs.index == 60:
                break
    assert {f.name for f in dataclasses.fields(fs)} == {"index", "t", "images", "arrival", "meta"}
    assert fs.meta == {}
    assert all(type(im) is np.ndarray for im in fs.images)
    assert all(np.array_equal(x, y) for x, y in zip(fs.images, w.frame(60)))
    assert not any(hasattr(backend, name) for name in ("truth", "render", "truth_joints", "world"))


def test_given_phases_keep_their_exact_timing() -> None:
    phases = [Phase("arms_down", 1.0), Phase("ypose", 1.0, 0.3), Phase("bow", 1.2, 0.4)]
    w = World("man", motion=phases, size=(64, 48), scenario=())
    assert w.n_frames == int((1.0 + 0.3 + 1.0 + 0.4 + 1.2) * 25)
    ph = w.truth_phases()
    assert ph[24] == "arms_down" and ph[25] == "arms_down->ypose" and ph[33] == "ypose" and ph[58] == "ypose->bow"


def test_drawing_on_a_frame_changes_nothing_later(small) -> None:
    w = World("man", motion="commands", size=small, seconds=3.0)
    a = w.frame(60)
    a[0][:] = 0
    images, truth = w.render(60)
    assert images[0].any() and truth.player_masks[0].any()
