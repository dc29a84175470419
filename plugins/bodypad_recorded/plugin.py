"""Entry point ``recorded`` (group ``bodypad``): recordings as a camera backend, scheme ``recorded``.

URI forms (videos in the rig's camera order; paths may be relative)::

    recorded://?calibration=rig.toml&video=cam01.mp4&video=cam02.mp4
    recorded://?calibration=Calib.qca.txt&videos=a.mp4,b.mp4,c.mp4,d.mp4&offsets=0,0,3,0&fps=60
    recorded://?video=frames/cam01/&video=frames/cam02/      (rig given to bodypad.open(..., rig=...))

Query keys: ``calibration`` (or ``rig``) — any calibration ``bodypad.io.rigfile.load_rig``
reads, else the ``rig`` the pad passes; ``video`` (repeatable) or ``videos``
(comma-separated); ``offsets`` — per-camera frame offsets, comma-separated;
``fps`` — frame rate when the recording has none.
"""

from __future__ import annotations

from typing import Any
from urllib.parse import parse_qs, unquote, urlsplit

import bodypad
from bodypad.errors import SourceError
from bodypad_recorded.recording import RecordedBackend, open_recording

__all__ = ["bodypad_register_backends", "open_recorded_uri"]


@bodypad.hookimpl
def bodypad_register_backends(register) -> None:
    register("recorded", open_recorded_uri)


def open_recorded_uri(uri: str, *, rig: Any = None, config: Any = None) -> RecordedBackend:
    """Open a ``recorded://?…`` URI (see the module docstring) → :class:`RecordedBackend`."""
    parts = urlsplit(uri)
    if parts.scheme != "recorded":
        raise SourceError("not a recorded:// URI", field="source", expected="recorded://?…", got=uri)
    q = parse_qs(parts.query, keep_blank_values=False)
    known = {"calibration", "rig", "video", "videos", "offsets", "fps"}
    unknown = sorted(set(q) - known)
    if unknown:
        raise SourceError(f"unknown option {unknown[0]!r}", field="source", expected=", ".join(sorted(known)), got=uri)
    calib = (q.get("calibration") or q.get("rig") or [None])[0]
    if calib is None and (parts.netloc or parts.path):
        calib = unquote(parts.netloc + parts.path) or None
    videos = [unquote(v) for v in q.get("video", [])]
    for v in q.get("videos", []):
        videos += [unquote(x) for x in v.split(",") if x]
    source = calib if calib is not None else rig
    if source is None:
        raise SourceError("a recording needs a calibration", field="source",
                          expected="calibration=FILE in the URI, or a rig given to bodypad.open", got=uri)
    offsets = None
    if "offsets" in q:
        try:
            offsets = [int(x) for x in q["offsets"][0].split(",")]
        except ValueError:
            raise SourceError("offsets must be whole frame numbers", field="source.offsets",
                              expected="comma-separated integers", got=q["offsets"][0]) from None
    fps = None
    if "fps" in q:
        try:
            fps = float(q["fps"][0])
        except ValueError:
            raise SourceError("fps must be a number", field="source.fps", expected="frames per second",
                              got=q["fps"][0]) from None
    tol = None
    capture = getattr(config, "capture", None)
    if capture is not None:
        tol = getattr(capture, "sync_tolerance_s", None)
    return open_recording(source, videos=videos, offsets=offsets, fps=fps, sync_tolerance_s=tol)
