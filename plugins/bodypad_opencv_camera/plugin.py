"""Entry point ``opencv_camera`` (group ``bodypad``): live cameras through OpenCV, scheme ``camera``.

URIs (devices in rig order; any mix)::

    camera://0,2                                  device indices (/dev/video0, /dev/video2)
    camera:///dev/v4l/by-id/usb-046d_HD_Pro_Webcam_C920_A1B2C3D4-video-index0
    camera://usb:046d:082d:sn:A1B2C3D4            bodypad's stable id (see bodypad.capture.usb)
    camera://?device=0&device=usb:045e:0810:port:1-3.2&width=1280&height=720&fps=30&fourcc=MJPG
    camera://                                     the rig's cameras, by their ``device_id``

Query options override ``CaptureConfig`` (``width``, ``height``, ``fps``,
``fourcc``, ``sync_tolerance_s``, ``incomplete``). Paths and stable ids are
resolved again at every (re)open, so a camera that comes back as another
``/dev/videoN`` after a replug is still found.

A stalled camera is declared lost after ``read_timeout_s``: OpenCV's V4L2
backend does not honour a read timeout property, so the first open sets
``OPENCV_VIDEOIO_V4L_SELECT_TIMEOUT`` (seconds, unless already set).
"""

from __future__ import annotations

import math
import os
import sys
from typing import Any
from urllib.parse import parse_qs, urlsplit

import bodypad
from bodypad.capture.live import LiveBackend, open_videocapture, placeholder_rig
from bodypad.capture.usb import discover, find_camera
from bodypad.errors import SourceError
from bodypad.models.camera import Rig
from bodypad.models.config.capture import CaptureConfig
from bodypad.capture.live import capture_config, split_devices

__all__ = ["bodypad_register_backends", "open_camera_backend", "device_target"]


@bodypad.hookimpl
def bodypad_register_backends(register) -> None:
    register("camera", open_camera_backend)


def device_target(spec: str, *, discover_fn=discover) -> tuple["int | str", str | None]:
    """What to hand OpenCV for one device spec, and the camera's stable id if known.

    ``"2"`` → index 2; a path → its resolved device node (a ``/dev/v4l/by-id``
    link followed now); ``usb:…`` → the capture node of the attached camera
    with that id. Raises :class:`SourceError` when the camera is not there.
    """
    if spec.isdigit():
        node = f"/dev/video{int(spec)}"
        return int(spec), _id_of_node(node, discover_fn)
    if spec.startswith("usb:"):
        d = discover_fn()
        cam = find_camera(spec, d)
        if cam is None:
            here = ", ".join(c.device_id or c.label for c in d.cameras) or "none"
            raise SourceError(f"camera {spec} is not connected", field="source", expected=f"one of: {here}", got=spec)
        if not cam.video_nodes:
            raise SourceError(f"camera {spec} has no /dev/video capture node (is the uvcvideo driver loaded?)",
                              field="source", got=spec)
        return cam.video_nodes[0], spec
    if spec.startswith("/"):
        if not os.path.exists(spec):
            raise SourceError("no such camera device", field="source", expected="an existing device path", got=spec)
        node = os.path.realpath(spec)
        return node, _id_of_node(node, discover_fn)
    raise SourceError("not a camera", field="source",
                      expected="a device index, a device path or a stable id usb:VID:PID:…", got=spec)


def _id_of_node(node: str, discover_fn) -> str | None:
    try:
        for c in discover_fn().cameras:
            if node in c.video_nodes:
                return c.device_id
    except Exception:  # noqa: BLE001 - identity is a bonus here
        return None
    return None


def _opener(spec: str, cfg: CaptureConfig):
    api = None
    if sys.platform.startswith("linux"):
        import cv2  # noqa: PLC0415

        api = cv2.CAP_V4L2

    def open_fn():
        if api is not None:
            # OpenCV's V4L2 backend ignores CAP_PROP_READ_TIMEOUT_MSEC and waits this long (default 10 s)
            # in select() for a stalled camera; it reads the variable once, at the first V4L2 capture.
            os.environ.setdefault("OPENCV_VIDEOIO_V4L_SELECT_TIMEOUT", str(max(1, math.ceil(cfg.read_timeout_s))))
        target, dev_id = device_target(spec)
        g = open_videocapture(target, config=cfg, api=api, label=spec)
        g.granted["device"] = str(target)
        g.granted["device_id"] = dev_id
        return g
    return open_fn


def open_camera_backend(uri: str, *, rig: Rig | None = None, config: Any = None) -> LiveBackend:
    """A :class:`LiveBackend` over the USB cameras ``uri`` names (module doc)."""
    parts = urlsplit(uri)
    query = parse_qs(parts.query)
    devices = split_devices(parts.netloc, parts.path, query.get("device", []))
    cfg = capture_config(config, query, uri=uri)
    if not devices:
        if rig is None or not all(c.device_id for c in rig.cameras):
            raise SourceError("no cameras named", field="source",
                              expected="camera://0,1 or a rig whose cameras have device_id", got=uri)
        devices = [c.device_id for c in rig.cameras]  # type: ignore[misc]
    for spec in devices:
        if not (spec.isdigit() or spec.startswith(("/", "usb:"))):
            device_target(spec)  # raises the message for a malformed spec now, not on a thread
    if rig is None:
        size = (cfg.width or 640, cfg.height or 480)
        rig = placeholder_rig([f"cam_{i + 1:02d}" for i in range(len(devices))], size=size,
                              device_ids=[d if d.startswith("usb:") else None for d in devices])
    elif len(rig.cameras) != len(devices):
        raise SourceError("the rig and the URI name different numbers of cameras", field="source",
                          expected=f"{len(rig.cameras)} devices", got=f"{len(devices)} in {uri}")
    return LiveBackend(rig, [_opener(d, cfg) for d in devices], config=cfg, labels=devices)
