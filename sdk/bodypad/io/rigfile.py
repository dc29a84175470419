"""Rig files: load any supported calibration, save bodypad's own (CONVENTIONS §7).

:func:`load_rig` detects the format from the file's contents:

- **TOML** — bodypad's rig file, which is the Pose2Sim / anipose layout: one
  table per camera with ``name``, ``size = [w, h]``, ``matrix`` (3×3),
  ``distortions`` (k1, k2, p1, p2[, k3]), ``rotation`` (Rodrigues, world →
  camera), ``translation`` (metres), ``fisheye = false``; a ``[metadata]``
  table. ``rotation`` may also be a 3×3 matrix (checked to be a rotation).
- **Qualisys QTM** ``.qca.txt`` (XML whose root is ``<calibration>``).
- **OpenCV FileStorage** YAML or XML (``camera_matrix``, ``dist_coeffs``,
  ``R``/``T`` or ``rvec``/``tvec``).

Rig files are interchange files: unknown keys are ignored (logged at debug),
numbers may be written as floats (``size = [1088.0, 1920.0]``); anything that
makes the rig wrong — a missing field, a wrong shape, a non-finite number, a
rotation matrix that is not a rotation, a duplicated camera name, fisheye
lenses — is a :class:`RigError` naming the file and the field
(``cam_01.matrix``) with what was expected and what came.

:func:`save_rig` writes the TOML layout (readable as is by Pose2Sim and
anipose). :func:`adapt_to_image_size` is the rule for images whose size
differs from the calibration's.
"""

from __future__ import annotations

import logging
import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from bodypad.errors import RigError, SourceError
from bodypad.io.rig_readers import as_array, check_rotation_matrix, read_opencv, read_qualisys, rodrigues
from bodypad.models.base import validate_model
from bodypad.models.camera import CameraSpec, Rig
from bodypad.models.rig_file import RigFile

__all__ = ["load_rig", "save_rig", "detect_format", "rig_to_toml", "adapt_to_image_size", "adapt_rig",
           "CODEC_PADDING_PX"]

log = logging.getLogger(__name__)

CODEC_PADDING_PX = 16
"""Largest size difference treated as codec padding/cropping at the right/bottom edge (H.264 pads to 16)."""

_KNOWN_KEYS = {"name", "size", "matrix", "distortions", "rotation", "translation", "fisheye", "device_id"}


def detect_format(path: str | Path) -> str:
    """``"toml"``, ``"qualisys"`` or ``"opencv"`` from the file's first bytes (RigError if none fits)."""
    path = Path(path)
    head = _read_text(path)[:4096].lstrip("\ufeff \t\r\n")
    if head.startswith("%YAML") or "<opencv_storage" in head:
        return "opencv"
    if "<calibration" in head:
        return "qualisys"
    if head.startswith("<"):
        raise RigError("XML file is neither a Qualisys calibration nor OpenCV FileStorage", file=path,
                       expected="<calibration> or <opencv_storage> root", got=head.split(">", 1)[0][:40] + ">")
    if path.suffix.lower() in (".yml", ".yaml"):
        return "opencv"
    return "toml"


def load_rig(path: str | Path) -> Rig:
    """Read a calibration in any supported format (detected from the file) → :class:`Rig`.

    Raises :class:`RigError` naming the file and field for anything wrong.
    """
    path = Path(path)
    fmt = detect_format(path)
    if fmt == "qualisys":
        data = read_qualisys(path, _read_text(path))
    elif fmt == "opencv":
        data = read_opencv(path)
    else:
        try:
            data = tomllib.loads(_read_text(path))
        except tomllib.TOMLDecodeError as exc:
            raise RigError(f"not valid TOML: {exc}", file=path, expected="a rig file (TOML)") from None
    rig = rig_from_dict(data, file=path)
    log.debug("%s: %s calibration with %d cameras", path, fmt, len(rig))
    return rig


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        raise RigError("file not found", file=path, expected="an existing calibration file", got="no such file") from None
    except IsADirectoryError:
        raise RigError("is a directory", file=path, expected="a calibration file", got="a directory") from None
    except OSError as exc:
        raise RigError(f"cannot read: {exc.strerror}", file=path) from None


def rig_from_dict(data: dict[str, Any], *, file: Path) -> Rig:
    """Rig-file layout (camera tables + ``metadata``) → validated :class:`Rig`."""
    meta = data.get("metadata", {})
    if not isinstance(meta, dict):
        raise RigError("must be a table", file=file, field="metadata", expected="a table", got=type(meta).__name__)
    cams = []
    seen: dict[str, str] = {}
    for key, table in data.items():
        if key == "metadata":
            continue
        if not isinstance(table, dict):
            log.debug("%s: top-level key %r is not a camera table; ignored", file, key)
            continue
        spec = _camera(table, key=key, file=file)
        if spec.name in seen:
            raise RigError("camera name is duplicated", file=file, field=f"{key}.name",
                           expected="a name unique in the rig", got=f"{spec.name!r}, also used by [{seen[spec.name]}]")
        seen[spec.name] = key
        cams.append(spec)
    if not cams:
        raise RigError("no camera tables", file=file, field="cam_01", expected="at least one [camera] table",
                       got="none")
    return validate_model(Rig, {"cameras": cams, "metadata": meta}, file=file, error=RigError)


def _camera(table: dict[str, Any], *, key: str, file: Path) -> CameraSpec:
    unknown = sorted(set(table) - _KNOWN_KEYS)
    if unknown:
        log.debug("%s: [%s] ignores unknown keys %s", file, key, ", ".join(unknown))
    for req in ("size", "matrix", "distortions"):
        if req not in table:
            raise RigError("missing required field", file=file, field=f"{key}.{req}",
                           expected={"size": "[width, height] pixels", "matrix": "3×3 camera matrix",
                                     "distortions": "k1, k2, p1, p2[, k3]"}[req], got="nothing")
    name = table.get("name", key)
    if not isinstance(name, str) or not name:
        raise RigError("must be a non-empty string", file=file, field=f"{key}.name", expected="a camera name",
                       got=repr(name))
    size = as_array(table["size"], (2,), file=file, field=f"{key}.size")
    if np.any(size <= 0) or np.any(size != np.round(size)):
        raise RigError("must be positive whole pixels", file=file, field=f"{key}.size",
                       expected="[width, height] > 0", got=str(table["size"]))
    K = as_array(table["matrix"], (3, 3), file=file, field=f"{key}.matrix")
    if K[0, 0] <= 0 or K[1, 1] <= 0:
        raise RigError("focal lengths must be positive", file=file, field=f"{key}.matrix",
                       expected="fx = matrix[0][0] > 0 and fy = matrix[1][1] > 0", got=f"fx {K[0, 0]}, fy {K[1, 1]}")
    if not np.allclose(K[2], [0.0, 0.0, 1.0], atol=1e-6):
        raise RigError("the last row of a camera matrix is [0, 0, 1]", file=file, field=f"{key}.matrix",
                       expected="[0, 0, 1]", got=str(K[2].tolist()))
    d = table["distortions"]
    n = len(d) if isinstance(d, (list, tuple)) else 0
    if n not in (4, 5, 8, 12, 14):
        raise RigError("wrong number of distortion coefficients", file=file, field=f"{key}.distortions",
                       expected="4, 5, 8, 12 or 14 numbers (OpenCV order k1, k2, p1, p2[, k3 …])",
                       got=f"{n} entries" if isinstance(d, (list, tuple)) else repr(d))
    dist = as_array(d, (n,), file=file, field=f"{key}.distortions")
    if table.get("fisheye", False) not in (False, 0):
        raise RigError("fisheye cameras are not supported", file=file, field=f"{key}.fisheye",
                       expected="false", got=repr(table.get("fisheye")))
    spec: dict[str, Any] = {"name": name, "size": [int(size[0]), int(size[1])], "matrix": K.tolist(),
                            "distortions": dist.tolist(), "fisheye": False}
    has_r, has_t = "rotation" in table, "translation" in table
    if has_r != has_t:
        missing = "translation" if has_r else "rotation"
        raise RigError("rotation and translation must be given together", file=file, field=f"{key}.{missing}",
                       expected="both or neither", got="only one")
    if has_r:
        rot = table["rotation"]
        if isinstance(rot, (list, tuple)) and len(rot) == 3 and all(isinstance(r, (list, tuple)) for r in rot):
            R = check_rotation_matrix(as_array(rot, (3, 3), file=file, field=f"{key}.rotation"),
                                      file=file, field=f"{key}.rotation")
            spec["rotation"] = rodrigues(R)
        else:
            spec["rotation"] = as_array(rot, (3,), file=file, field=f"{key}.rotation").tolist()
        spec["translation"] = as_array(table["translation"], (3,), file=file, field=f"{key}.translation").tolist()
    if table.get("device_id") is not None:
        spec["device_id"] = str(table["device_id"])
    return validate_model(CameraSpec, spec, file=file, prefix=key, error=RigError)


def rig_to_toml(rig: Rig) -> dict[str, Any]:
    """:class:`Rig` → the §7 TOML layout as a dict (camera tables keyed by name, then ``metadata``)."""
    out: dict[str, Any] = {}
    for cam in rig.cameras:
        t: dict[str, Any] = {
            "name": cam.name,
            "size": [int(cam.size[0]), int(cam.size[1])],
            "matrix": [[float(x) for x in row] for row in cam.matrix],
            "distortions": [float(x) for x in cam.distortions],
        }
        if cam.has_extrinsics:
            t["rotation"] = [float(x) for x in cam.rotation]  # type: ignore[union-attr]
            t["translation"] = [float(x) for x in cam.translation]  # type: ignore[union-attr]
        t["fisheye"] = False
        if cam.device_id is not None:
            t["device_id"] = cam.device_id
        out[cam.name] = t
    meta = {k: _tomlable(v) for k, v in rig.metadata.items() if v is not None}
    meta.setdefault("adjusted", False)
    meta.setdefault("error", 0.0)
    meta.setdefault("up", "z")
    meta.setdefault("units", "m")
    out["metadata"] = meta
    return out


def _tomlable(v: Any) -> Any:
    if isinstance(v, (str, bool, int)):
        return v
    if isinstance(v, float):
        return v if math.isfinite(v) else str(v)
    if isinstance(v, dict):
        return {str(k): _tomlable(x) for k, x in v.items() if x is not None}
    if isinstance(v, (list, tuple)):
        return [_tomlable(x) for x in v]
    return str(v)


def save_rig(rig: Rig, path: str | Path) -> Path:
    """Write ``rig`` as a §7 TOML rig file at ``path`` (parent folders made); returns the path."""
    path = Path(path)
    data = rig_to_toml(rig)
    RigFile.model_validate(data)  # what bodypad writes is what schemas/rig-file.schema.json describes
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    return path


def adapt_to_image_size(spec: CameraSpec, size: tuple[int, int], *, source: str | None = None) -> CameraSpec:
    """The camera as it sees images of ``size`` = (width, height) pixels, when that differs from its calibration.

    The rule (always with a logged warning when the size differs):

    1. **Codec padding or cropping** — both dimensions within
       :data:`CODEC_PADDING_PX` (16) pixels of the calibration's (the Pose2Sim
       demo: calibrated 1088×1920, decoded 1080×1920): the extra or missing
       columns/rows are at the right and bottom edges, as video codecs pad and
       crop, so pixel (0, 0) is the same pixel and the camera matrix is
       **unchanged**; only ``size`` changes. (Centring the crop instead would
       shift every projection by half the difference: 4 px in the demo.)
    2. **A different resolution of the same view** — the aspect ratio agrees
       within 1 %: the camera matrix is scaled by sx = w / W, sy = h / H about
       the pixel-centre convention (fx' = sx·fx, cx' = sx·(cx + ½) − ½).
    3. Anything else cannot be reconciled: :class:`SourceError` naming the camera.
    """
    W, H = spec.size
    w, h = int(size[0]), int(size[1])
    if (w, h) == (W, H):
        return spec
    where = f" ({source})" if source else ""
    if abs(w - W) <= CODEC_PADDING_PX and abs(h - H) <= CODEC_PADDING_PX:
        log.warning("camera %s%s: images are %dx%d but the calibration says %dx%d; treating the difference as "
                    "codec padding/cropping at the right/bottom edge (camera matrix unchanged)",
                    spec.name, where, w, h, W, H)
        return spec.model_copy(update={"size": (w, h)})
    sx, sy = w / W, h / H
    if abs(sx / sy - 1.0) <= 0.01:
        K = spec.K.copy()
        K[0, 0] *= sx
        K[0, 1] *= sx
        K[0, 2] = sx * (K[0, 2] + 0.5) - 0.5
        K[1, 1] *= sy
        K[1, 2] = sy * (K[1, 2] + 0.5) - 0.5
        log.warning("camera %s%s: images are %dx%d but the calibration says %dx%d; scaling the camera matrix by "
                    "(%.4f, %.4f)", spec.name, where, w, h, W, H, sx, sy)
        return spec.model_copy(update={"size": (w, h), "matrix": K.tolist()})
    raise SourceError(f"image size cannot be reconciled with camera {spec.name!r}'s calibration",
                      file=source, field=f"{spec.name}.size", expected=f"{W}x{H} (or a padded/scaled version)",
                      got=f"{w}x{h}")


def adapt_rig(rig: Rig, sizes: list[tuple[int, int]], *, sources: list[str] | None = None) -> Rig:
    """Apply :func:`adapt_to_image_size` to every camera (``sizes[c]`` = (w, h) of camera c's images)."""
    cams = [adapt_to_image_size(c, s, source=(sources[i] if sources else None))
            for i, (c, s) in enumerate(zip(rig.cameras, sizes))]
    return rig.model_copy(update={"cameras": cams})
