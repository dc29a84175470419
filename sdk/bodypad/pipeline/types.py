"""Plain typed results passed between pipeline stages (no pydantic on the hot path)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Hull", "FitResult", "FrameResult"]


@dataclass
class Hull:
    """Occupied voxels of one frame.

    ``indices`` (M, 3) int32 voxel indices (i, j, k); ``centres`` (M, 3)
    float64 metres, world; ``views`` (M,) uint8 number of views that see
    each voxel as foreground; ``n_views`` cameras that took part.
    """

    indices: np.ndarray
    centres: np.ndarray
    views: np.ndarray
    n_views: int
    voxel_m: float

    def __len__(self) -> int:
        return len(self.indices)


@dataclass
class FitResult:
    """The fitter's output for one frame.

    ``joints`` (15, 3) float64 metres, world, in JOINT_NAMES order (NaN when
    not tracked); ``confidence`` (15,) in [0, 1]; ``labels`` (M,) int8 part
    label per hull voxel (-1 unlabelled) for visualisation.
    """

    tracked: bool
    joints: np.ndarray
    confidence: np.ndarray
    labels: np.ndarray | None = None
    state: str = "lost"  # "tracked" | "lost" | "empty" | "ambiguous"


@dataclass
class FrameResult:
    """Everything the pipeline produced for one frame set."""

    index: int
    t: float
    arrival: float
    masks: list[np.ndarray | None]
    hull: Hull | None
    fit: FitResult | None
    pose: object | None = None  # bodypad.models.Pose
    events: list = field(default_factory=list)
    timings_ms: dict[str, float] = field(default_factory=dict)
