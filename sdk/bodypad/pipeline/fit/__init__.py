"""Body-model fitting and tracking: voxels → the 15 skeleton points (METHOD §4–5)."""

from bodypad.pipeline.fit.model import PART_NAMES, BodyModel
from bodypad.pipeline.fit.tracker import Tracker

__all__ = ["Tracker", "BodyModel", "PART_NAMES"]
