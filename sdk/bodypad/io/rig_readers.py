"""Readers for calibrations other tools write: Qualisys ``.qca.txt``, OpenCV FileStorage.

Each reader turns a file into the dict layout of a bodypad rig file
(CONVENTIONS §7: camera table → ``name``, ``size``, ``matrix``,
``distortions``, ``rotation`` (Rodrigues), ``translation`` (metres)), which
:func:`bodypad.io.rigfile.load_rig` then validates like any rig file. The
field checks shared by every format (:func:`check_rotation_matrix`,
:func:`as_array`) raise :class:`RigError` naming the file and the field.

Qualisys QTM (``<calibration>`` XML), as Pose2Sim reads it: the
``<transform>`` rows r11…r33 are the world → Qualisys-camera rotation M and
x, y, z the camera centre C in millimetres; OpenCV's R = diag(1, −1, −1)·M,
t = −R·C / 1000; fx, fy = focalLengthU/V / 64; cx, cy = centerPointU/V / 64
minus ``fov_video`` left/top; the image size from ``fov_video``.
Distortion: radialDistortion1…3 and tangentalDistortion1, 2 are taken **as
they are** (k1, k2, p1, p2, k3) — not divided by 64 as Pose2Sim's converter
does: a checkerboard calibration of the demo's own images gives k1 ≈ −0.05,
k2 ≈ 0.15, the undivided values (see docs/calibration.md for the numbers).
"""

from __future__ import annotations

import logging
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from bodypad.errors import RigError

__all__ = ["read_qualisys", "read_opencv", "check_rotation_matrix", "as_array", "QUALISYS_DISTORTION_DIVISOR"]

log = logging.getLogger(__name__)

QUALISYS_DISTORTION_DIVISOR = 1.0
"""What Qualisys distortion coefficients are divided by (Pose2Sim uses 64; the images say 1)."""

_ROTATION_TOL = 1e-3


def as_array(value: Any, shape: tuple[int, ...], *, file: Path, field: str) -> np.ndarray:
    """Nested numbers → float64 array of ``shape``, or RigError naming ``file``/``field`` (shape, type, finiteness)."""
    want = "×".join(map(str, shape))
    try:
        if isinstance(value, (str, bytes, bool)) or _has_non_number(value):
            raise TypeError
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise RigError("must be numbers", file=file, field=field, expected=f"{want} numbers",
                       got=_short(value)) from None
    if arr.shape != shape:
        raise RigError("wrong shape", file=file, field=field, expected=want,
                       got="×".join(map(str, arr.shape)) or "a single number")
    if not np.all(np.isfinite(arr)):
        raise RigError("must be finite numbers", file=file, field=field, expected="finite numbers",
                       got=_short(value))
    return arr


def _has_non_number(v: Any) -> bool:
    if isinstance(v, (list, tuple)):
        return any(_has_non_number(x) for x in v)
    return isinstance(v, (str, bytes, bool, dict)) or v is None


def check_rotation_matrix(R: np.ndarray, *, file: Path, field: str) -> np.ndarray:
    """(3, 3) → the same matrix if it is a rotation (RᵀR = I, det = +1 within 1e-3), else RigError."""
    err = float(np.abs(R.T @ R - np.eye(3)).max())
    det = float(np.linalg.det(R))
    if err > _ROTATION_TOL or abs(det - 1.0) > _ROTATION_TOL:
        raise RigError("is not a rotation matrix", file=file, field=field,
                       expected="orthonormal with determinant +1",
                       got=f"max |RᵀR − I| = {err:.3g}, det = {det:.4g}")
    return R


def rodrigues(R: np.ndarray) -> list[float]:
    return cv2.Rodrigues(np.asarray(R, np.float64))[0].ravel().tolist()


def _short(v: Any, limit: int = 60) -> str:
    s = repr(v)
    return s if len(s) <= limit else s[: limit - 3] + "..."


# --- Qualisys -------------------------------------------------------------------------------


def read_qualisys(path: Path, text: str) -> dict[str, Any]:
    """A Qualisys ``.qca.txt`` (XML) → rig-file dict (see module docstring for the conventions)."""
    try:
        root = ET.fromstring(text.encode("utf-8") if text.lstrip().startswith("<?xml") else text)
    except ET.ParseError as exc:
        raise RigError(f"not well-formed XML: {exc}", file=path) from None
    cams_el = root.find("cameras")
    if cams_el is None or not cams_el.findall("camera"):
        raise RigError("no cameras", file=path, field="cameras", expected="<cameras> with <camera> elements",
                       got="none")
    out: dict[str, Any] = {}
    for i, cam in enumerate(cams_el.findall("camera"), start=1):
        name = cam.get("serial") or f"cam_{i:02d}"
        where = f"cameras.camera[{i}] ({name})"
        if cam.get("active", "1") == "0":
            log.warning("%s: camera %s is marked inactive in the file; skipped", path, name)
            continue
        if float(cam.get("viewrotation", "0") or 0) != 0:
            raise RigError("rotated camera views are not supported", file=path, field=f"{where}.viewrotation",
                           expected="0", got=cam.get("viewrotation"))
        tr = _element(cam, "transform", path, where)
        intr = _element(cam, "intrinsic", path, where)
        fov = _element(cam, "fov_video", path, where)

        def num(el: ET.Element, key: str, tag: str) -> float:
            raw = el.get(key)
            field = f"{where}.{tag}.{key}"
            if raw is None:
                raise RigError("missing required field", file=path, field=field, expected="a number", got="nothing")
            try:
                v = float(raw)
            except ValueError:
                raise RigError("must be a number", file=path, field=field, expected="a number", got=repr(raw)) from None
            if not np.isfinite(v):
                raise RigError("must be a finite number", file=path, field=field, expected="finite", got=raw)
            return v

        M = np.array([[num(tr, f"r{r}{c}", "transform") for c in (1, 2, 3)] for r in (1, 2, 3)])
        check_rotation_matrix(M, file=path, field=f"{where}.transform")
        C = np.array([num(tr, k, "transform") for k in ("x", "y", "z")]) / 1000.0
        R = np.diag([1.0, -1.0, -1.0]) @ M
        t = -R @ C
        left, top = num(fov, "left", "fov_video"), num(fov, "top", "fov_video")
        right, bottom = num(fov, "right", "fov_video"), num(fov, "bottom", "fov_video")
        fx = num(intr, "focalLengthU", "intrinsic") / 64.0
        fy = num(intr, "focalLengthV", "intrinsic") / 64.0
        cx = num(intr, "centerPointU", "intrinsic") / 64.0 - left
        cy = num(intr, "centerPointV", "intrinsic") / 64.0 - top
        k = [num(intr, key, "intrinsic") / QUALISYS_DISTORTION_DIVISOR for key in
             ("radialDistortion1", "radialDistortion2", "tangentalDistortion1", "tangentalDistortion2",
              "radialDistortion3")]
        out[name] = {
            "name": name,
            "size": [int(right - left + 1), int(bottom - top + 1)],
            "matrix": [[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]],
            "distortions": k,
            "rotation": rodrigues(R),
            "translation": t.tolist(),
            "fisheye": False,
        }
    out["metadata"] = {"source_format": "qualisys", "up": "z", "units": "m"}
    return out


def _element(cam: ET.Element, tag: str, path: Path, where: str) -> ET.Element:
    el = cam.find(tag)
    if el is None:
        raise RigError("missing required element", file=path, field=f"{where}.{tag}", expected=f"<{tag}>",
                       got="nothing")
    return el


# --- OpenCV FileStorage ---------------------------------------------------------------------

_K_KEYS = ("camera_matrix", "cameraMatrix", "K", "intrinsic_matrix", "intrinsics")
_D_KEYS = ("dist_coeffs", "distortion_coefficients", "distCoeffs", "dist", "D", "distortion")
_R_KEYS = ("R", "rotation_matrix", "rotation")
_RVEC_KEYS = ("rvec", "rotation_vector", "rvecs")
_T_KEYS = ("T", "t", "tvec", "translation", "tvecs")


def read_opencv(path: Path) -> dict[str, Any]:
    """An OpenCV FileStorage YAML/XML → rig-file dict.

    Either one camera at the top level or one map per camera (keyed by its
    name). Keys: ``camera_matrix`` (3×3), ``dist_coeffs`` /
    ``distortion_coefficients``, ``image_width`` + ``image_height`` (or
    ``image_size`` = [w, h]), and optionally ``R`` (3×3 rotation matrix or a
    Rodrigues 3-vector) or ``rvec``, with ``T`` / ``tvec`` in metres.
    """
    if not path.read_bytes().strip():  # OpenCV's binding raises a bare SystemError on an empty file
        raise RigError("file is empty", file=path, expected="an OpenCV FileStorage YAML/XML calibration")
    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_FORMAT_AUTO)
    except (cv2.error, SystemError) as exc:
        lines = str(exc).strip().splitlines() or ["unreadable"]
        raise RigError(f"not a readable OpenCV FileStorage file: {lines[-1]}", file=path) from None
    try:
        if not fs.isOpened():
            raise RigError("cannot open as OpenCV FileStorage", file=path)
        root = fs.root()
        try:
            tree = _node(root)
        except (UnicodeDecodeError, SystemError, cv2.error) as exc:  # bytes OpenCV parsed but Python cannot read
            raise RigError("unreadable value in the OpenCV FileStorage file", file=path,
                           expected="UTF-8 text", got=f"{type(exc).__name__}: {str(exc)[:60]}") from None
        if not isinstance(tree, dict):
            raise RigError("top level must be a map", file=path, expected="camera_matrix … or one map per camera",
                           got=type(tree).__name__)
    finally:
        fs.release()
    if _find(tree, _K_KEYS) is not None:
        cams = {str(tree.get("name") or "cam_01"): tree}
    else:
        cams = {k: v for k, v in tree.items() if isinstance(v, dict) and _find(v, _K_KEYS) is not None}
        if not cams:
            raise RigError("no camera found", file=path, field="camera_matrix",
                           expected="camera_matrix at the top level or in one map per camera", got="nothing")
    out: dict[str, Any] = {}
    for key, node in cams.items():
        out[key] = _opencv_camera(path, key, node, single=len(cams) == 1 and _find(tree, _K_KEYS) is not None)
    out["metadata"] = {"source_format": "opencv"}
    return out


def _opencv_camera(path: Path, key: str, node: dict[str, Any], *, single: bool) -> dict[str, Any]:
    pre = "" if single else f"{key}."
    k_key = _find(node, _K_KEYS)
    K = as_array(node[k_key], (3, 3), file=path, field=pre + k_key)
    d_key = _find(node, _D_KEYS)
    if d_key is None:
        raise RigError("missing required field", file=path, field=pre + "dist_coeffs",
                       expected="distortion coefficients (k1, k2, p1, p2[, k3])", got="nothing")
    dist = _flat(node[d_key], file=path, field=pre + d_key)
    if "image_width" in node and "image_height" in node:
        size = [node["image_width"], node["image_height"]]
    elif _find(node, ("image_size", "imageSize", "size")) is not None:
        s = node[_find(node, ("image_size", "imageSize", "size"))]
        size = _flat(s, file=path, field=pre + "image_size").tolist()
    else:
        raise RigError("missing required field", file=path, field=pre + "image_width",
                       expected="image_width and image_height (or image_size = [w, h])", got="nothing")
    cam: dict[str, Any] = {"name": str(node.get("name") or key), "size": size, "matrix": K.tolist(),
                           "distortions": dist.tolist(), "fisheye": False}
    r_key, v_key, t_key = _find(node, _R_KEYS), _find(node, _RVEC_KEYS), _find(node, _T_KEYS)
    if (r_key or v_key) and t_key is None:
        raise RigError("a rotation without a translation", file=path, field=pre + "T",
                       expected="T / tvec (3 numbers, metres)", got="nothing")
    if t_key is not None:
        t = as_array(_flat(node[t_key], file=path, field=pre + t_key).tolist(), (3,), file=path, field=pre + t_key)
        if r_key is not None:
            rv = _flat(node[r_key], file=path, field=pre + r_key)
            if rv.size == 9:
                R = check_rotation_matrix(as_array(rv.reshape(3, 3).tolist(), (3, 3), file=path, field=pre + r_key),
                                          file=path, field=pre + r_key)
                rot = rodrigues(R)
            else:
                rot = as_array(rv.ravel().tolist(), (3,), file=path, field=pre + r_key).tolist()
        elif v_key is not None:
            rot = as_array(_flat(node[v_key], file=path, field=pre + v_key).tolist(), (3,), file=path,
                           field=pre + v_key).tolist()
        else:
            raise RigError("a translation without a rotation", file=path, field=pre + "R",
                           expected="R (3×3) or rvec (3)", got="nothing")
        cam["rotation"] = rot
        cam["translation"] = t.tolist()
    return cam


def _flat(value: Any, *, file: Path, field: str) -> np.ndarray:
    """A FileStorage value (matrix, sequence or number) → flat finite float64 array, or RigError."""
    try:
        if isinstance(value, (str, dict)) or value is None:
            raise TypeError
        arr = np.asarray(value, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise RigError("must be numbers", file=file, field=field, expected="a matrix or list of numbers",
                       got=_short(value)) from None
    if not np.all(np.isfinite(arr)):
        raise RigError("must be finite numbers", file=file, field=field, expected="finite numbers",
                       got=_short(arr.tolist()))
    return arr


def _find(node: dict[str, Any], keys: tuple[str, ...]) -> str | None:
    for k in keys:
        if k in node:
            return k
    return None


def _node(n: "cv2.FileNode") -> Any:
    """A FileNode → nested Python (dict / list / float / str / ndarray for opencv-matrix)."""
    if n.isMap() and ({"rows", "cols", "data"} <= set(n.keys()) or {"sizes", "data"} <= set(n.keys())):
        # an opencv-matrix or opencv-nd-matrix
        m = n.mat()
        return None if m is None else np.asarray(m, dtype=np.float64)
    if n.isMap():
        out = {}
        for k in n.keys():
            child = n.getNode(k)
            out[k] = _node(child)
        return out
    if n.isSeq():
        return [_node(n.at(i)) for i in range(n.size())]
    if n.isString():
        return n.string()
    if n.isInt() or n.isReal():
        return n.real()
    m = n.mat()
    if m is not None:
        return np.asarray(m, dtype=np.float64)
    return None
