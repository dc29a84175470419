"""Recorded multi-view input: one video file or image-sequence folder per camera, plus a rig.

    >>> import bodypad_recorded
    >>> with bodypad_recorded.open_recording("Calib.qca.txt",
    ...                                      videos=["cam01.mp4", "cam02.mp4", "cam03.mp4", "cam04.mp4"]) as rec:
    ...     for fs in rec:                     # FrameSet: fs.images[c] (H, W, 3) uint8 BGR, fs.t seconds
    ...         ...                            # doctest: +SKIP

The same through a URI (entry point ``recorded``, scheme ``recorded``)::

    recorded://?calibration=Calib.qca.txt&video=cam01.mp4&video=cam02.mp4&offsets=0,2

See :mod:`bodypad_recorded.recording` for the rules (grouping, offsets,
lengths, frame rates, image sizes).
"""

from bodypad_recorded.recording import RecordedBackend, open_recording, read_timestamps

__all__ = ["open_recording", "RecordedBackend", "read_timestamps"]
