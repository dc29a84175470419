"""What a person sees: a rendered view of each frame, a video writer and a live browser view.

- :func:`render_view` draws one frame: the camera images in a mosaic with the
  silhouettes and the fitted skeleton overlaid, a 3D view of the voxels and
  the skeleton, and a heads-up display (:class:`Overlay`) that a game fills.
- :class:`VideoSink` writes rendered frames to an ``.mp4`` file.
- :class:`LiveServer` serves a local page with the view as an MJPEG stream
  and the event log (Server-Sent Events); a context manager bound to
  127.0.0.1 by default.

Everything here draws with OpenCV on (H, W, 3) uint8 BGR images and never
blocks the pad: a game calls it from its own loop.
"""

from bodypad.view.hud import Overlay
from bodypad.view.render import render_view
from bodypad.view.server import LiveServer
from bodypad.view.video import VideoSink

__all__ = ["Overlay", "render_view", "VideoSink", "LiveServer"]
