"""Frame sources: the backend interface that camera plugins implement, and frame sets."""

from bodypad.capture.backend import Backend, FrameSet

__all__ = ["Backend", "FrameSet"]
