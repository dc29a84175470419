"""bodypad's bundled foreground extractors, registered exactly like a third-party plugin's.

- ``mog2``: OpenCV's Mixture-of-Gaussians background subtractor (MOG2), one
  per camera; learns the empty scene, then adapts slowly.
- ``clip_mode``: for recordings without a clean background plate: the
  background of each pixel is the colour most of a sample of the clip's
  frames agree on (see :mod:`bodypad_mog2.clip`).
"""
