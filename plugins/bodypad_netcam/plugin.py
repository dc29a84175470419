"""Entry point ``netcam`` (group ``bodypad``): MJPEG-over-HTTP and RTSP cameras, with reconnect.

Schemes ``http``, ``https``, ``rtsp``, ``rtsps`` (the URI is one camera's
stream, e.g. a phone running an IP-camera app: ``http://192.168.1.20:8080/video``)
and ``netcam`` for several::

    netcam://?url=http%3A%2F%2F192.168.1.20%3A8080%2Fvideo&url=rtsp%3A%2F%2F192.168.1.21%3A8554%2Flive
    netcam://                     the rig's cameras, whose ``device_id`` is each one's URL

Options come from the pad config's capture section (for ``netcam://`` also
from the query: ``sync_tolerance_s``, ``read_timeout_s``, …). A stream that
stops (server gone, Wi-Fi drop, read timeout) is reported ``camera_lost``
and reopened with backoff until it answers again (``camera_connected``).
RTSP goes over TCP unless ``OPENCV_FFMPEG_CAPTURE_OPTIONS`` is already set.
"""

from __future__ import annotations

import os
from typing import Any
from urllib.parse import parse_qs, urlsplit

import bodypad
from bodypad.capture.live import LiveBackend, open_videocapture, placeholder_rig
from bodypad.errors import SourceError
from bodypad.models.camera import Rig
from bodypad.capture.live import capture_config

__all__ = ["bodypad_register_backends", "open_netcam_backend", "STREAM_SCHEMES"]

STREAM_SCHEMES = ("http", "https", "rtsp", "rtsps")


@bodypad.hookimpl
def bodypad_register_backends(register) -> None:
    for scheme in STREAM_SCHEMES:
        register(scheme, open_netcam_backend)
    register("netcam", open_netcam_backend)


def _opener(url: str, cfg):
    import cv2  # noqa: PLC0415

    def open_fn():
        if url.startswith("rtsp") and "OPENCV_FFMPEG_CAPTURE_OPTIONS" not in os.environ:
            os.environ["OPENCV_FFMPEG_CAPTURE_OPTIONS"] = "rtsp_transport;tcp"
        g = open_videocapture(url, config=cfg, api=cv2.CAP_FFMPEG, request=False, label=_redact(url))
        g.granted["device"] = _redact(url)
        return g
    return open_fn


def _redact(url: str) -> str:
    """The URL without a password (``rtsp://user:***@host/…``), for logs and status."""
    p = urlsplit(url)
    if p.password:
        netloc = f"{p.username}:***@{p.hostname}" + (f":{p.port}" if p.port else "")
        return p._replace(netloc=netloc).geturl()
    return url


def open_netcam_backend(uri: str, *, rig: Rig | None = None, config: Any = None) -> LiveBackend:
    """A :class:`LiveBackend` over the network streams ``uri`` names (module doc)."""
    parts = urlsplit(uri)
    if parts.scheme in STREAM_SCHEMES:
        urls, cfg = [uri], capture_config(config, {}, uri=uri)
    elif parts.scheme == "netcam":
        query = parse_qs(parts.query)
        urls, cfg = list(query.get("url", [])), capture_config(config, query, uri=uri)
        if not urls and rig is not None and all(c.device_id for c in rig.cameras):
            urls = [c.device_id for c in rig.cameras]  # type: ignore[misc]
    else:
        raise SourceError("not a network camera URI", field="source", expected="http://, rtsp:// or netcam://", got=uri)
    if not urls:
        raise SourceError("no stream URLs given", field="source",
                          expected="netcam://?url=… or a rig whose cameras have device_id = URL", got=uri)
    for u in urls:
        if urlsplit(u).scheme not in STREAM_SCHEMES or not urlsplit(u).hostname:
            raise SourceError("not a stream URL", field="source", expected="http://host[:port]/path or rtsp://…", got=u)
    if rig is None:
        rig = placeholder_rig([f"cam_{i + 1:02d}" for i in range(len(urls))], size=(cfg.width or 640, cfg.height or 480),
                              device_ids=urls)
    elif len(rig.cameras) != len(urls):
        raise SourceError("the rig and the URI name different numbers of cameras", field="source",
                          expected=f"{len(rig.cameras)} streams", got=f"{len(urls)} in {uri}")
    return LiveBackend(rig, [_opener(u, cfg) for u in urls], config=cfg, labels=[_redact(u) for u in urls])
