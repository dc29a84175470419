"""Motion files (CONVENTIONS §4) and BVH → the 15 skeleton points, recentred and resampled.

:func:`load_motion` reads either format into ``(fps, joints)`` with joints
(F, 15, 3) float64 metres, world (z up), JOINT_NAMES order, exactly as the
file says (no recentring). :func:`prepare_motion` resamples to the camera
rate and recentres into the play area; it changes each frame only by a
translation, so the body's geometry in every frame is the source's.

Motion JSON is an interchange file: unknown keys are ignored (logged at
debug), numbers may be ints or floats; a missing point, a wrong shape, a
non-finite number or a non-positive fps is a :class:`~bodypad.errors.MotionError`
naming the file and the field.

BVH: the usual ``HIERARCHY``/``MOTION`` text, rotations applied in each
joint's channel order, Y up (converted to z up: x → x, y → z, z → −y); the
unit is inferred from the skeleton's height (≈ 1.7 in metres, ≈ 170 in
centimetres, ≈ 1700 in millimetres). The 15 points from the usual joint
names: pelvis = the middle of the two hip joints (``LeftUpLeg``/``RightUpLeg``),
neck = ``Neck``, shoulders/elbows/hands = ``*Arm``/``*ForeArm``/``*Hand``,
hips/knees/feet = ``*UpLeg``/``*Leg``/``*Foot``, head = the middle of
``Head`` and its end site when the end site is ≥ 5 cm away, else ``Head``
moved on by 0.65 × (Head − Neck) (``Head`` is then the skull's base).
"""

from __future__ import annotations

import json
import logging
import math
import re
from pathlib import Path

import numpy as np

from bodypad.errors import MotionError
from bodypad.models.skeleton import JOINT_INDEX, JOINT_NAMES

__all__ = ["load_motion", "load_motion_json", "load_bvh", "prepare_motion", "recentre_offsets", "BvhSkeleton",
           "parse_bvh", "ANKLE_HEIGHT_M"]

log = logging.getLogger(__name__)

ANKLE_HEIGHT_M = 0.07
"""Height the lower ankle is put at when a motion is placed on the floor (metres)."""


def load_motion(path: str | Path) -> tuple[float, np.ndarray]:
    """(fps, (F, 15, 3) metres world z-up) from a ``.json`` motion file or a ``.bvh`` file."""
    p = Path(path)
    if not p.is_file():
        raise MotionError("motion file not found", file=p)
    if p.suffix.lower() == ".bvh":
        return load_bvh(p)
    if p.suffix.lower() == ".json":
        return load_motion_json(p)
    raise MotionError("unknown motion file type", file=p, expected=".json or .bvh", got=p.suffix or "no suffix")


# --- motion JSON -----------------------------------------------------------------------------


def load_motion_json(path: str | Path) -> tuple[float, np.ndarray]:
    """Read a CONVENTIONS §4 motion file → (fps, (F, 15, 3) metres, world)."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise MotionError(f"cannot read the motion file: {exc}", file=p) from None
    except json.JSONDecodeError as exc:
        raise MotionError(f"not valid JSON: {exc.msg} at line {exc.lineno}", file=p) from None
    if not isinstance(doc, dict):
        raise MotionError("a motion file is a JSON object", file=p, expected='{"fps": …, "frames": […]}',
                          got=type(doc).__name__)
    for k in sorted(set(doc) - {"fps", "frames"}):
        log.debug("%s: ignoring unknown key %r", p, k)
    fps = doc.get("fps")
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not math.isfinite(fps) or fps <= 0:
        raise MotionError("fps must be a positive number", file=p, field="fps", expected="> 0", got=repr(fps))
    frames = doc.get("frames")
    if not isinstance(frames, list) or not frames:
        raise MotionError("frames must be a non-empty list", file=p, field="frames",
                          expected="a list of {point: [x, y, z]}", got=type(frames).__name__)
    out = np.zeros((len(frames), 15, 3))
    for i, fr in enumerate(frames):
        if not isinstance(fr, dict):
            raise MotionError("a frame is an object of points", file=p, field=f"frames[{i}]",
                              expected="{point: [x, y, z]}", got=type(fr).__name__)
        for name in JOINT_NAMES:
            v = fr.get(name)
            if v is None:
                raise MotionError("a frame lacks a point", file=p, field=f"frames[{i}].{name}",
                                  expected="[x, y, z] metres", got="missing")
            if (not isinstance(v, list) or len(v) != 3
                    or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)):
                raise MotionError("a point is three numbers", file=p, field=f"frames[{i}].{name}",
                                  expected="[x, y, z]", got=repr(v)[:40])
            if not all(math.isfinite(x) for x in v):
                raise MotionError("a point must be finite", file=p, field=f"frames[{i}].{name}",
                                  expected="finite numbers", got=repr(v))
            out[i, JOINT_INDEX[name]] = v
        for k in set(fr) - set(JOINT_NAMES):
            log.debug("%s: frames[%d]: ignoring unknown point %r", p, i, k)
    return float(fps), out


# --- BVH -------------------------------------------------------------------------------------


class BvhSkeleton:
    """A parsed BVH: joint ``names``, ``parents`` (−1 root), ``offsets`` (J, 3), ``channels`` per joint,
    ``end_sites`` {joint index: offset (3,)}, ``frame_time`` s, ``motion`` (F, n_channels) — file units, Y up."""

    def __init__(self) -> None:
        self.names: list[str] = []
        self.parents: list[int] = []
        self.offsets: list[np.ndarray] = []
        self.channels: list[list[str]] = []
        self.end_sites: dict[int, np.ndarray] = {}
        self.frame_time = 0.0
        self.motion = np.zeros((0, 0))

    def index(self, *names: str) -> int | None:
        low = [n.lower() for n in self.names]
        for n in names:
            if n.lower() in low:
                return low.index(n.lower())
        return None

    def global_positions(self, frames: np.ndarray | None = None) -> np.ndarray:
        """(F, J, 3) joint positions in file units and axes (Y up), by forward kinematics."""
        mot = self.motion if frames is None else self.motion[frames]
        F = len(mot)
        J = len(self.names)
        pos = np.zeros((F, J, 3))
        rot = np.zeros((F, J, 3, 3))
        col = 0
        for j in range(J):
            local_t = np.broadcast_to(self.offsets[j], (F, 3)).copy()
            R = np.broadcast_to(np.eye(3), (F, 3, 3)).copy()
            for ch in self.channels[j]:
                v = mot[:, col]
                col += 1
                kind = ch.lower()
                if kind.endswith("position"):
                    local_t[:, "xyz".index(kind[0])] += v
                else:
                    R = R @ _axis_rot(kind[0], np.radians(v))
            p = self.parents[j]
            if p < 0:
                pos[:, j] = local_t
                rot[:, j] = R
            else:
                pos[:, j] = pos[:, p] + np.einsum("fij,fj->fi", rot[:, p], local_t)
                rot[:, j] = rot[:, p] @ R
        self._last_rot = rot
        return pos


def _axis_rot(axis: str, a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    if axis == "x":
        m = [[o, z, z], [z, c, -s], [z, s, c]]
    elif axis == "y":
        m = [[c, z, s], [z, o, z], [-s, z, c]]
    else:
        m = [[c, -s, z], [s, c, z], [z, z, o]]
    return np.moveaxis(np.array(m), (0, 1), (-2, -1))


def parse_bvh(path: str | Path) -> BvhSkeleton:
    """Parse a BVH file (raises :class:`MotionError` naming the line on malformed input)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise MotionError(f"cannot read the BVH file: {exc}", file=p) from None
    lines = text.splitlines()
    sk = BvhSkeleton()
    stack: list[int] = []
    i = 0
    in_end = False
    pending_end: np.ndarray | None = None

    def err(msg: str, line: int, got: str = "") -> MotionError:
        return MotionError(msg, file=p, field=f"line {line + 1}", got=got[:50] or None)

    while i < len(lines) and lines[i].strip() == "":
        i += 1
    if i >= len(lines) or lines[i].strip().upper() != "HIERARCHY":
        raise MotionError("not a BVH file", file=p, expected="HIERARCHY", got=(lines[i].strip()[:30] if i < len(lines) else "empty"))
    i += 1
    while i < len(lines):
        tok = lines[i].split()
        i += 1
        if not tok:
            continue
        key = tok[0].upper()
        if key in ("ROOT", "JOINT"):
            if len(tok) < 2:
                raise err("joint without a name", i - 1, lines[i - 1])
            sk.names.append(tok[1])
            sk.parents.append(stack[-1] if stack else -1)
            sk.offsets.append(np.zeros(3))
            sk.channels.append([])
            stack.append(len(sk.names) - 1)
        elif key == "END":
            in_end = True
        elif key == "{":
            continue
        elif key == "}":
            if in_end:
                in_end = False
                if pending_end is not None and stack:
                    sk.end_sites[stack[-1]] = pending_end
                pending_end = None
            elif stack:
                stack.pop()
            else:
                raise err("unbalanced '}'", i - 1)
        elif key == "OFFSET":
            try:
                v = np.array([float(x) for x in tok[1:4]])
            except ValueError:
                raise err("OFFSET needs three numbers", i - 1, lines[i - 1]) from None
            if len(v) != 3 or not np.all(np.isfinite(v)):
                raise err("OFFSET needs three finite numbers", i - 1, lines[i - 1])
            if in_end:
                pending_end = v
            elif stack:
                sk.offsets[stack[-1]] = v
        elif key == "CHANNELS":
            try:
                n = int(tok[1])
            except (IndexError, ValueError):
                raise err("CHANNELS needs a count", i - 1, lines[i - 1]) from None
            chans = tok[2:2 + n]
            if len(chans) != n or not all(re.fullmatch(r"[XYZxyz](position|rotation)", c) for c in chans):
                raise err("bad CHANNELS list", i - 1, lines[i - 1])
            sk.channels[stack[-1]] = chans
        elif key == "MOTION":
            break
        else:
            raise err(f"unexpected token {tok[0]!r} in HIERARCHY", i - 1, lines[i - 1])
    if not sk.names:
        raise MotionError("the BVH has no joints", file=p)
    if stack:
        raise MotionError("the BVH hierarchy is not closed", file=p, expected="balanced braces")
    header: dict[str, str] = {}
    while i < len(lines) and len(header) < 2:
        line = lines[i].strip()
        i += 1
        if not line:
            continue
        k, _, v = line.partition(":")
        header[k.strip().lower()] = v.strip()
    try:
        n_frames = int(header["frames"])
        sk.frame_time = float(header["frame time"])
    except (KeyError, ValueError):
        raise MotionError("the BVH MOTION section needs 'Frames:' and 'Frame Time:'", file=p,
                          field="MOTION", got=repr(header)[:50]) from None
    if n_frames <= 0 or not math.isfinite(sk.frame_time) or sk.frame_time <= 0:
        raise MotionError("the BVH needs ≥ 1 frame and a positive frame time", file=p, field="MOTION",
                          got=f"frames={n_frames}, frame time={sk.frame_time}")
    n_ch = sum(len(c) for c in sk.channels)
    rows = [ln for ln in lines[i:] if ln.strip()]
    if len(rows) < n_frames:
        raise MotionError("the BVH has fewer frames than it says", file=p, field="MOTION",
                          expected=f"{n_frames} rows", got=f"{len(rows)} rows")
    try:
        data = np.array([[float(x) for x in r.split()] for r in rows[:n_frames]])
    except ValueError:
        raise MotionError("non-numeric motion data", file=p, field="MOTION") from None
    if data.ndim != 2 or data.shape[1] != n_ch:
        raise MotionError("motion rows do not match the channels", file=p, field="MOTION",
                          expected=f"{n_ch} values per row", got=f"shape {data.shape}")
    if not np.all(np.isfinite(data)):
        raise MotionError("non-finite motion data", file=p, field="MOTION")
    sk.motion = data
    return sk


_Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def load_bvh(path: str | Path) -> tuple[float, np.ndarray]:
    """Read a BVH → (fps, (F, 15, 3) metres, world z-up) — see the module docstring for the mapping."""
    p = Path(path)
    sk = parse_bvh(p)
    need = {
        "neck": ("Neck", "Neck1"), "head": ("Head",),
        "left_shoulder": ("LeftArm", "LeftUpArm", "LeftShoulder"), "right_shoulder": ("RightArm", "RightUpArm", "RightShoulder"),
        "left_elbow": ("LeftForeArm", "LeftElbow", "LeftLowArm"), "right_elbow": ("RightForeArm", "RightElbow", "RightLowArm"),
        "left_hand": ("LeftHand", "LeftWrist"), "right_hand": ("RightHand", "RightWrist"),
        "left_hip": ("LeftUpLeg", "LeftHip", "LeftThigh"), "right_hip": ("RightUpLeg", "RightHip", "RightThigh"),
        "left_knee": ("LeftLeg", "LeftKnee", "LeftShin", "LeftLowLeg"), "right_knee": ("RightLeg", "RightKnee", "RightShin", "RightLowLeg"),
        "left_foot": ("LeftFoot", "LeftAnkle"), "right_foot": ("RightFoot", "RightAnkle"),
    }
    idx: dict[str, int] = {}
    for point, names in need.items():
        j = sk.index(*names)
        if j is None:
            raise MotionError("the BVH lacks a joint bodypad needs", file=p, field=point,
                              expected=" or ".join(names), got=", ".join(sk.names)[:60])
        idx[point] = j
    pos = sk.global_positions()
    F = len(pos)
    out = np.zeros((F, 15, 3))
    for point, j in idx.items():
        out[:, JOINT_INDEX[point]] = pos[:, j]
    out[:, JOINT_INDEX["pelvis"]] = 0.5 * (pos[:, idx["left_hip"]] + pos[:, idx["right_hip"]])
    hj, nj = idx["head"], idx["neck"]
    end = sk.end_sites.get(hj)
    rot = sk._last_rot
    if end is not None and np.linalg.norm(end) > 0.05 * _unit_scale_guess(out):
        tip = pos[:, hj] + np.einsum("fij,j->fi", rot[:, hj], end)
        out[:, JOINT_INDEX["head"]] = 0.5 * (pos[:, hj] + tip)
    else:
        out[:, JOINT_INDEX["head"]] = pos[:, hj] + 0.65 * (pos[:, hj] - pos[:, nj])
    scale = 1.0 / _unit_scale_guess(out)
    out = out @ _Y_UP_TO_Z_UP.T * scale
    return 1.0 / sk.frame_time, out


def _unit_scale_guess(points: np.ndarray) -> float:
    """File units per metre, from the skeleton's head-to-feet height (Y up): 1, 100 or 1000."""
    h = points[..., JOINT_INDEX["head"], 1] - np.minimum(points[..., JOINT_INDEX["left_foot"], 1],
                                                         points[..., JOINT_INDEX["right_foot"], 1])
    height = float(np.median(np.abs(h)))
    for unit in (1.0, 100.0, 1000.0, 39.37):
        if 0.6 * unit <= height <= 2.6 * unit:
            return unit
    return 100.0 if height > 10 else 1.0


# --- recentring and resampling --------------------------------------------------------------


def resample(joints: np.ndarray, src_fps: float, fps: float) -> np.ndarray:
    """(F, 15, 3) at ``src_fps`` → (F', 15, 3) at ``fps`` by linear interpolation in time (F' covers the same span)."""
    F = len(joints)
    if F == 1:
        return joints.copy()
    dur = (F - 1) / src_fps
    n = int(math.floor(dur * fps + 1e-9)) + 1
    s = np.arange(n) / fps * src_fps
    i0 = np.minimum(np.floor(s).astype(int), F - 2)
    w = (s - i0)[:, None, None]
    return (1 - w) * joints[i0] + w * joints[i0 + 1]


def recentre_offsets(joints: np.ndarray, fps: float, *, centre: tuple[float, float] = (0.0, 0.0),
                     radius_m: float = 0.5, window_s: float = 2.0) -> np.ndarray:
    """(F, 3) translations that bring a motion into the play area (added to every point of a frame).

    Horizontal: if the pelvis stays within ``radius_m`` of its mean, one constant
    shift puts that mean at ``centre``; otherwise the pelvis track smoothed over
    ``window_s`` is subtracted (the player then walks as on a treadmill around
    ``centre``). Vertical: one shift that puts the lower ankle at
    :data:`ANKLE_HEIGHT_M` (2nd percentile over the motion).
    """
    pel = joints[:, JOINT_INDEX["pelvis"], :2]
    mean = pel.mean(axis=0)
    F = len(joints)
    if np.max(np.linalg.norm(pel - mean, axis=1)) <= radius_m:
        track = np.broadcast_to(mean, (F, 2))
    else:
        k = min(max(1, int(round(window_s * fps))), F - 1)
        # odd reflection at the ends keeps a steady walk centred there too
        pad = np.concatenate([2 * pel[:1] - pel[k:0:-1], pel, 2 * pel[-1:] - pel[-2:-k - 2:-1]])
        c = np.cumsum(np.concatenate([np.zeros((1, 2)), pad]), axis=0)
        sm = (c[2 * k + 1:] - c[:-2 * k - 1]) / (2 * k + 1)
        track = sm[:F]
    low = np.minimum(joints[:, JOINT_INDEX["left_foot"], 2], joints[:, JOINT_INDEX["right_foot"], 2])
    dz = ANKLE_HEIGHT_M - float(np.percentile(low, 2))
    off = np.zeros((F, 3))
    off[:, :2] = np.asarray(centre, float) - track
    off[:, 2] = dz
    return off


def prepare_motion(joints: np.ndarray, src_fps: float, fps: float, *, centre: tuple[float, float] = (0.0, 0.0),
                   return_offsets: bool = False):
    """Resample (F, 15, 3) metres from ``src_fps`` to ``fps`` and recentre it (see :func:`recentre_offsets`).

    Returns (F', 15, 3) metres, world; with ``return_offsets`` also the (F', 3)
    translation added to each frame (the result minus it is the resampled source).
    """
    rs = resample(np.asarray(joints, float), float(src_fps), float(fps))
    off = recentre_offsets(rs, fps, centre=centre)
    out = rs + off[:, None, :]
    return (out, off) if return_offsets else out
