"""Configuration of the visual-hull stage (METHOD §3, docs/carving.md)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from bodypad.models.base import StrictModel

__all__ = ["CarveConfig"]


class CarveConfig(StrictModel):
    """How silhouettes are carved into a voxel hull.

    Rule for a voxel ``v`` (the same on every path): ``seen(v)`` = active
    cameras (mask not None) in whose image ``v``'s centre falls, ``votes(v)``
    = those that see it as foreground; ``v`` is in the hull when
    ``votes(v) >= max(seen(v) - tolerance, min_views)``. A camera that does
    not see a voxel (outside its image, behind it, or absent) abstains.
    """

    voxel_m: float = Field(default=0.02, ge=0.01, le=0.04, description="Voxel edge, metres (10–40 mm).")
    bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None = Field(
        default=None, description="Play volume [[xlo, ylo, zlo], [xhi, yhi, zhi]], metres; None = derive from the rig."
    )
    tolerance: int = Field(default=0, ge=0, le=2, description="k: a voxel stays if at least n−k of the n views that see it say foreground.")
    min_views: int = Field(
        default=2, ge=1, le=16,
        description="A voxel needs at least this many foreground votes, however few cameras see it.",
    )
    max_memory_mb: float = Field(default=2048, gt=0, description="Refuse grids whose tables would need more, MB.")
    path: Literal["auto", "incremental", "full"] = Field(
        default="auto",
        description="Per-frame path: 'auto' picks the faster by measured cost; 'incremental' = XOR updates; 'full' = recompute.",
    )
    kernels: Literal["auto", "numpy", "compiled"] = Field(
        default="auto",
        description="How the full path's coarse-to-fine walk and the shadow test's cross-view check run: 'numpy' "
                    "(the definition), 'compiled' (the same walk as one loop compiled by numba: the same hull, "
                    "voxel for voxel, and the same pixels given back; an error when numba cannot be imported), or "
                    "'auto' (compiled when numba imports, numpy otherwise, with a warning).",
    )
    height_m: float = Field(
        default=2.2, gt=0.5, le=4.0,
        description="Height of the play volume derived from an imported rig (floor z = 0 up to this), metres.",
    )
