"""Configuration of capture (live cameras) and software synchronisation.

The defaults suit 2–4 USB webcams or phones on one PC at 25–30 fps. Live
sources stamp every frame with the monotonic clock when it arrives; the
synchroniser groups frames whose arrival times lie within
``sync_tolerance_s`` of each other (see ``bodypad.capture.sync``).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from bodypad.models.base import StrictModel

__all__ = ["CaptureConfig"]


class CaptureConfig(StrictModel):
    """How live cameras are opened, kept alive and synchronised."""

    sync_tolerance_s: float = Field(
        default=0.02, gt=0, le=1,
        description="Frames whose arrival times lie within this span form one set, seconds.",
    )
    incomplete: str = Field(
        default="carve", pattern="^(carve|drop)$",
        description="A set missing a camera: carve with the cameras present, or drop it.",
    )
    min_cameras: int = Field(
        default=2, ge=1, le=64,
        description="A set with fewer cameras present is dropped (capped at the rig's camera count).",
    )
    sync_margin_s: float = Field(
        default=0.01, ge=0, le=1,
        description="Extra wait past the tolerance for a late camera before a set is closed, seconds.",
    )
    buffer_frames: int = Field(
        default=8, ge=1, le=256,
        description="Frames buffered per camera while waiting for the others; older ones are dropped.",
    )
    queue_sets: int = Field(
        default=4, ge=1, le=256,
        description="Synchronised sets waiting for read(); the oldest is dropped when full.",
    )
    width: int | None = Field(default=None, ge=16, le=16384, description="Requested frame width, pixels (None: the camera's default).")
    height: int | None = Field(default=None, ge=16, le=16384, description="Requested frame height, pixels (None: the camera's default).")
    fps: float | None = Field(default=None, gt=0, le=1000, description="Requested frame rate, frames per second (None: the camera's default).")
    fourcc: Literal["auto", "MJPG", "YUYV", "H264"] = Field(
        default="auto",
        description="Requested pixel format; 'auto' asks for MJPG above 640×480 (USB 2 bandwidth), else the default.",
    )
    open_timeout_s: float = Field(default=5.0, gt=0, le=120, description="Give up opening a camera or stream after this, seconds.")
    read_timeout_s: float = Field(default=2.0, gt=0, le=120, description="A camera delivering nothing for this long is lost, seconds.")
    reconnect_s: float = Field(default=0.5, gt=0, le=60, description="First wait before reopening a lost camera, seconds (doubles, capped at 8×).")
    usb_poll_s: float = Field(default=2.0, gt=0, le=60, description="USB hot-plug polling interval, seconds.")
