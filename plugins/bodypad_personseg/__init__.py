"""``personseg``: person segmentation for recordings without a clean background plate (optional dependency: MediaPipe).

The clip background (``clip_mode``) is wrong wherever the player stood most
of the time, and wrong alike in every view, so its ghost around the upper
body carves a volume of its own. A learnt person segmenter does not need the
background at all: this plugin runs MediaPipe's Pose solution with
``enable_segmentation=True`` (its models ship inside the ``mediapipe``
wheel; nothing is downloaded) and uses only its segmentation mask, combined
with the clip background's candidates (see :mod:`bodypad_personseg.extractor`).
MediaPipe's landmarks are not used: the silhouettes still go to the visual
hull and the paper's fit.

MediaPipe is imported only when a ``personseg`` extractor is made; without it
that raises :class:`bodypad.errors.ConfigError` naming what to install.
See docs/tracking-recordings.md.
"""

from bodypad_personseg.extractor import PersonSegExtractor, available

__all__ = ["PersonSegExtractor", "available"]
