"""One rendered frame: camera mosaic, 3D view and HUD, composed side by side."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from bodypad.camera import CameraGroup
from bodypad.pipeline.types import FrameResult
from bodypad.view.hud import Overlay, hud_panel
from bodypad.view.mosaic import mosaic
from bodypad.view.scene import scene_panel

__all__ = ["render_view", "status_line", "volume_around", "DEFAULT_VOLUME"]

DEFAULT_VOLUME = (np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 2.2]))
"""The play volume drawn when none is given: 2 × 2 × 2.2 m around the origin, metres."""


def volume_around(cameras: CameraGroup, *, half_m: float = 1.1, height_m: float = 2.2) -> tuple[np.ndarray, np.ndarray]:
    """A play volume for the 3D view: ``half_m`` around the cameras' horizontal centroid, 0–``height_m`` up.

    Cameras ring the play area, so the centroid of their centres (x, y) is a
    fair guess of where the player stands, for any rig. Returns (lo, hi), metres, world.
    """
    c = np.mean([cam.centre for cam in cameras], axis=0)
    return np.array([c[0] - half_m, c[1] - half_m, 0.0]), np.array([c[0] + half_m, c[1] + half_m, height_m])


def _pose_text(pose: Any) -> str:
    if pose is None:
        return "pose -"
    d = pose.as_dict() if hasattr(pose, "as_dict") else dict(pose)
    short = {"left_leg": "LL", "right_leg": "RL", "left_arm": "LA", "right_arm": "RA", "torso": "T"}
    return "pose " + " ".join(f"{short.get(k, k)}:{v}" for k, v in d.items())


def status_line(result: FrameResult | None, *, fps: float | None = None) -> str:
    """The pad's status for the HUD's bottom line: frame, time, tracking state, voxels, pose."""
    if result is None:
        return "waiting for frames"
    state = result.fit.state if result.fit is not None else "no fit"
    vox = len(result.hull) if result.hull is not None else 0
    parts = [f"frame {result.index}", f"t {result.t:6.2f} s", state, f"{vox} voxels", _pose_text(result.pose)]
    if fps:
        parts.insert(2, f"{fps:.0f} fps")
    return "  |  ".join(parts)


def render_view(images: Sequence[np.ndarray | None], result: FrameResult | None, cameras: CameraGroup, *,
                overlay: Overlay | None = None, width: int = 1280, volume: tuple[Any, Any] | None = None,
                fps: float | None = None) -> np.ndarray:
    """Render one frame of the view.

    Parameters
    ----------
    images:
        The frame set's camera images, (H, W, 3) uint8 BGR each, or None for a camera absent.
    result:
        The pipeline's :class:`FrameResult` for those images (masks, hull, fit, pose), or None.
    cameras:
        The rig's cameras, in the images' order (to project the skeleton).
    overlay:
        The game's HUD contents.
    width:
        Output width in pixels (rounded down to a multiple of 16); the height is 9/16 of it.
    volume:
        (lo (3,), hi (3,)) metres, world: the box the 3D view frames (default
        :func:`volume_around` the cameras).

    Returns
    -------
    (H, W, 3) uint8 BGR image: the mosaic top left, the 3D view top right, the HUD below.
    """
    W = max(320, int(width) // 16 * 16)
    H = W * 9 // 16
    top_h = H * 2 // 3
    half = W // 2
    joints = None
    if result is not None and result.fit is not None and result.fit.tracked:
        joints = np.asarray(result.fit.joints, float)
    masks = result.masks if result is not None else None
    lo, hi = (np.asarray(v, float) for v in (volume if volume is not None else volume_around(cameras)))
    out = np.zeros((H, W, 3), np.uint8)
    out[:top_h, :half] = mosaic(list(images), masks, joints, cameras, size=(half, top_h))
    hull = result.hull if result is not None else None
    labels = result.fit.labels if result is not None and result.fit is not None else None
    out[:top_h, half:] = scene_panel(hull.centres if hull is not None else None, joints, size=(W - half, top_h),
                                     lo=lo, hi=hi, voxel_m=hull.voxel_m if hull is not None else 0.02, labels=labels)
    out[top_h:] = hud_panel(overlay, size=(W, H - top_h), status=status_line(result, fps=fps))
    return out
