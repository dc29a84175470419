"""JSON Schemas of bodypad's models, written to ``schemas/`` by ``bodypad schemas``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydantic import BaseModel, TypeAdapter

__all__ = ["schema_models", "render_schemas", "write_schemas", "stale_schemas"]


def schema_models() -> dict[str, Any]:
    """File stem → pydantic model or TypeAdapter, for every file and message bodypad defines."""
    from bodypad.models.body import BodyDimensions
    from bodypad.models.camera import CameraSpec, Rig
    from bodypad.models.config import PadConfig
    from bodypad.models.events import EventAdapter
    from bodypad.models.grammar import GrammarSpec
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.models.motion import MotionFile
    from bodypad.models.pose import Pose
    from bodypad.models.rig_file import RigFile
    from bodypad.models.skeleton import SkeletonFrame

    return {
        "camera": CameraSpec,
        "rig": Rig,
        "rig-file": RigFile,
        "voxel-grid": VoxelGridSpec,
        "body-dimensions": BodyDimensions,
        "skeleton-frame": SkeletonFrame,
        "pose": Pose,
        "event": EventAdapter,
        "pad-config": PadConfig,
        "grammar": GrammarSpec,
        "motion-file": MotionFile,
    }


def render_schemas() -> dict[str, str]:
    """File name → JSON text of its schema."""
    out = {}
    for stem, model in schema_models().items():
        if isinstance(model, type) and issubclass(model, BaseModel):
            schema = model.model_json_schema()
        else:
            schema = (model if isinstance(model, TypeAdapter) else TypeAdapter(model)).json_schema()
        schema = {"$schema": "https://json-schema.org/draft/2020-12/schema", "$id": f"bodypad/{stem}.schema.json", **schema}
        out[f"{stem}.schema.json"] = json.dumps(schema, indent=2, sort_keys=True) + "\n"
    return out


def write_schemas(directory: Path) -> list[Path]:
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in render_schemas().items():
        p = directory / name
        p.write_text(text, encoding="utf-8")
        written.append(p)
    return written


def stale_schemas(directory: Path) -> list[str]:
    """Names of schema files in ``directory`` that are missing or differ from the models."""
    stale = []
    for name, text in render_schemas().items():
        p = directory / name
        if not p.exists() or p.read_text(encoding="utf-8") != text:
            stale.append(name)
    return stale
