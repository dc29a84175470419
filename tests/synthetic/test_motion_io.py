"""Real motion: the motion file (CONVENTIONS §4) and BVH, recentred and resampled, keep the source's geometry."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bodypad.errors import MotionError
from bodypad.io.motion import load_bvh, load_motion, parse_bvh, prepare_motion
from bodypad.models.skeleton import JOINT_INDEX, JOINT_NAMES
from bodypad.synthetic import World, make_script
from bodypad.synthetic.subjects import get_subject
from bodypad.synthetic.timeline import Timeline

CM = 0.01


def _relative(j: np.ndarray) -> np.ndarray:
    return j - j[..., [JOINT_INDEX["pelvis"]], :]


def _write_motion(path: Path, joints: np.ndarray, fps: float) -> None:
    frames = [{n: [float(x) for x in f[k]] for k, n in enumerate(JOINT_NAMES)} for f in joints]
    path.write_text(json.dumps({"fps": fps, "frames": frames, "units": "m", "note": "test"}))


@pytest.fixture(scope="module")
def drifting_motion(tmp_path_factory) -> tuple[Path, np.ndarray]:
    """30 fps scripted motion, shifted 3 m off the play area, as a motion file."""
    tl = Timeline(make_script("poses", subject="woman", seed=0), get_subject("woman"))
    src = np.array([tl.joints(t) for t in np.arange(0, 12.0, 1 / 30)]) + np.array([3.0, -2.0, 0.4])
    path = tmp_path_factory.mktemp("motion") / "drift.json"
    _write_motion(path, src, 30.0)
    return path, src


def test_motion_file_round_trip(drifting_motion) -> None:
    path, src = drifting_motion
    fps, j = load_motion(path)
    assert fps == 30.0 and j.shape == src.shape
    assert np.abs(j - src).max() < 1e-9


def test_motion_file_playback_keeps_joint_positions(drifting_motion) -> None:
    path, src = drifting_motion
    w = World("broad_man", motion=path, size=(64, 48), scenario=("empty_start:1",))
    joints = w.truth_joints()
    empty = 25
    assert np.isnan(joints[:empty]).all() and not np.isnan(joints[empty:]).any()
    # recentred into the play area, feet on the floor
    pel = joints[empty:, JOINT_INDEX["pelvis"], :2]
    assert np.abs(pel).max() < 0.6
    assert abs(np.min(joints[empty:, [JOINT_INDEX["left_foot"], JOINT_INDEX["right_foot"]], 2]) - 0.07) < 0.02
    # at times both rates share (every 5th frame at 25 fps = every 6th at 30 fps) the body is the source's
    ks = np.arange(0, len(joints) - empty, 5)
    err = np.linalg.norm(_relative(joints[empty + ks]) - _relative(src[ks * 6 // 5]), axis=-1)
    assert err.max() < 1 * CM
    # and a pure translation of it: every joint moved by the same offset in a frame
    off = joints[empty + ks] - src[ks * 6 // 5]
    assert np.abs(off - off[:, :1]).max() < 1 * CM
    assert w.truth_poses()[empty + 10] is None and w.truth_phases()[empty + 10] == "mocap"


def _bvh_fk_reference(path: Path, frames: list[int]) -> dict[str, np.ndarray]:
    """Independent BVH forward kinematics (scipy rotations) → {joint: (len(frames), 3)} in file units, Y up."""
    sk = parse_bvh(path)
    out = {}
    for f in frames:
        row = sk.motion[f]
        col = 0
        glob_R, glob_p = {}, {}
        for j, name in enumerate(sk.names):
            chans = sk.channels[j]
            vals = row[col:col + len(chans)]
            col += len(chans)
            pos = np.array(sk.offsets[j], float)
            rot_axes = "".join(c[0].upper() for c in chans if c.lower().endswith("rotation"))
            rot_vals = [v for c, v in zip(chans, vals) if c.lower().endswith("rotation")]
            for c, v in zip(chans, vals):
                if c.lower().endswith("position"):
                    pos["xyz".index(c[0].lower())] += v
            R = Rotation.from_euler(rot_axes, rot_vals, degrees=True) if rot_axes else Rotation.identity()
            p = sk.parents[j]
            if p < 0:
                glob_R[j], glob_p[j] = R, pos
            else:
                glob_R[j], glob_p[j] = glob_R[p] * R, glob_p[p] + glob_R[p].apply(pos)
            out.setdefault(name, []).append(glob_p[j])
    return {k: np.array(v) for k, v in out.items()}


@pytest.mark.realdata
def test_bvh_loading_matches_an_independent_forward_kinematics(mocap_dir: Path) -> None:
    path = mocap_dir / "arms_bend_3945f.bvh"
    fps, j = load_bvh(path)
    assert fps == pytest.approx(30.0, abs=0.01) and j.shape == (3945, 15, 3)
    frames = [0, 700, 1500, 3000]
    ref = _bvh_fk_reference(path, frames)
    to_zup = lambda p: np.stack([p[:, 0], -p[:, 2], p[:, 1]], axis=1) / 100.0  # cm, Y up → m, z up
    for point, name in (("neck", "Neck"), ("left_shoulder", "LeftArm"), ("right_elbow", "RightForeArm"),
                        ("left_hand", "LeftHand"), ("right_knee", "RightLeg"), ("left_foot", "LeftFoot")):
        err = np.linalg.norm(j[frames, JOINT_INDEX[point]] - to_zup(ref[name]), axis=1)
        assert err.max() < 1 * CM, (point, err)
    pelvis = 0.5 * (to_zup(ref["LeftUpLeg"]) + to_zup(ref["RightUpLeg"]))
    assert np.linalg.norm(j[frames, JOINT_INDEX["pelvis"]] - pelvis, axis=1).max() < 1 * CM
    # anatomical sides: the player's left is on the left of the way the feet point
    toe = to_zup(ref["LeftToe"])[0] - to_zup(ref["LeftFoot"])[0]
    left = j[0, JOINT_INDEX["left_shoulder"]] - j[0, JOINT_INDEX["right_shoulder"]]
    assert np.cross(toe, left)[2] > 0


@pytest.mark.realdata
def test_bvh_playback_is_recentred_and_keeps_the_source(mocap_dir: Path) -> None:
    path = mocap_dir / "walk_bend_7184f.bvh"   # walks ~150 m: must be recentred, not rejected
    fps, src = load_bvh(path)
    w = World("man", motion=path, size=(64, 48), seconds=60.0, scenario=("empty_start:1",))
    joints = w.truth_joints()[25:]
    assert np.abs(joints[:, JOINT_INDEX["pelvis"], :2]).max() < 1.0
    ks = np.arange(0, len(joints), 5)
    sk = np.round(ks * fps / 25.0).astype(int)
    err = np.linalg.norm(_relative(joints[ks]) - _relative(src[sk]), axis=-1)
    assert err.max() < 1 * CM
    assert w.truth_in_volume()[25:].mean() > 0.5


def test_prepare_motion_is_a_per_frame_translation() -> None:
    rng = np.random.default_rng(0)
    base = np.cumsum(rng.normal(0, 0.01, size=(300, 15, 3)), axis=0) + np.array([0, 0, 1.0])
    base[:, :, 0] += np.linspace(0, 20, 300)[:, None]    # walks 20 m
    out, off = prepare_motion(base, 50.0, 25.0, return_offsets=True)
    assert out.shape == (150, 15, 3)
    assert np.allclose(out - off[:, None, :], base[::2], atol=1e-9)
    assert np.abs(out[:, JOINT_INDEX["pelvis"], :2]).max() < 1.0


@pytest.mark.parametrize("doc,field", [
    ({"frames": []}, "fps"),
    ({"fps": 0, "frames": [{}]}, "fps"),
    ({"fps": 30}, "frames"),
    ({"fps": 30, "frames": [{"head": [0, 0, 1]}]}, "frames[0].neck"),
    ({"fps": 30, "frames": ["x"]}, "frames[0]"),
])
def test_bad_motion_files_name_the_field(tmp_path: Path, doc: dict, field: str) -> None:
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(MotionError) as e:
        load_motion(p)
    assert e.value.field == field and str(p) in str(e.value)


def test_bad_points_and_files(tmp_path: Path) -> None:
    good = {n: [0.0, 0.0, 1.0] for n in JOINT_NAMES}
    for bad, what in (([0.0, 1.0], "three numbers"), ([0.0, "a", 1.0], "three numbers"),
                      ([float("nan"), 0.0, 1.0], "finite")):
        p = tmp_path / "p.json"
        p.write_text(json.dumps({"fps": 25, "frames": [{**good, "left_knee": bad}]}))
        with pytest.raises(MotionError, match=what) as e:
            load_motion(p)
        assert e.value.field == "frames[0].left_knee"
    (tmp_path / "x.json").write_text("{not json")
    with pytest.raises(MotionError, match="not valid JSON"):
        load_motion(tmp_path / "x.json")
    (tmp_path / "x.txt").write_text("")
    with pytest.raises(MotionError, match="unknown motion file type"):
        load_motion(tmp_path / "x.txt")
    with pytest.raises(MotionError, match="not found"):
        load_motion(tmp_path / "missing.bvh")
    (tmp_path / "t.bvh").write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n}\n"
                                    "MOTION\nFrames: 3\nFrame Time: 0.04\n0 0 0\n1 1 1\n")
    with pytest.raises(MotionError, match="fewer frames"):
        load_motion(tmp_path / "t.bvh")
    (tmp_path / "h.bvh").write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n}\n"
                                    "MOTION\nFrames: 1\nFrame Time: 0.04\n0 0 0\n")
    with pytest.raises(MotionError, match="lacks a joint") as e:
        load_motion(tmp_path / "h.bvh")
    assert e.value.field == "neck"
    (tmp_path / "n.bvh").write_text("hello")
    with pytest.raises(MotionError, match="not a BVH"):
        load_motion(tmp_path / "n.bvh")


def test_the_motion_file_model_agrees_with_the_loader(drifting_motion, tmp_path: Path) -> None:
    from pydantic import ValidationError

    from bodypad.models.motion import MotionFile

    path, src = drifting_motion
    doc = json.loads(path.read_text())
    m = MotionFile.model_validate(doc)            # extra keys ("units", "note") are ignored
    assert m.fps == 30.0 and len(m.frames) == len(src)
    del doc["frames"][3]["right_knee"]
    with pytest.raises(ValidationError, match="right_knee"):
        MotionFile.model_validate(doc)
    p = tmp_path / "m.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(MotionError):
        load_motion(p)
