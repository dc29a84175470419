"""The rig file's own layout (CONVENTIONS §7), for its JSON Schema and for checking what bodypad writes.

On disk a rig is one table per camera (any key; ``[cam_01]`` …) holding a
:class:`~bodypad.models.camera.CameraSpec`, plus a ``[metadata]`` table —
the layout Pose2Sim and anipose read and write. In memory it is a
:class:`~bodypad.models.camera.Rig` (cameras in order); ``bodypad.io.rigfile``
converts between the two.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from bodypad.models.camera import CameraSpec

__all__ = ["RigFile", "RigFileMetadata"]


class RigFileMetadata(BaseModel):
    """The ``[metadata]`` table: Pose2Sim/anipose keys, bodypad's world description, and anything else."""

    model_config = ConfigDict(extra="allow", allow_inf_nan=False)

    adjusted: bool = Field(default=False, description="anipose: whether the rig was bundle-adjusted by anipose.")
    error: float = Field(default=0.0, description="anipose/Pose2Sim: the calibration's error, as the tool reported it.")
    up: str = Field(default="z", description="bodypad: the world's up axis (always z).")
    units: str = Field(default="m", description="bodypad: the world's length unit (always metres).")


class RigFile(BaseModel):
    """A rig file: every table other than ``metadata`` is one camera, in file order."""

    model_config = ConfigDict(extra="allow", allow_inf_nan=False,
                              json_schema_extra={"description": "bodypad rig file (TOML): one table per camera "
                                                 "plus [metadata]; the Pose2Sim/anipose calibration layout."})
    __pydantic_extra__: dict[str, CameraSpec] = Field(init=False)  # type: ignore[assignment]

    metadata: RigFileMetadata = Field(default_factory=RigFileMetadata, description="Free-form metadata table.")
