"""The pad configuration: one section per pipeline stage, defaults defined once.

A pad config file (TOML or JSON) is one of bodypad's own files: strict, an
unknown key is an error.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any

from pydantic import Field

from bodypad.errors import ConfigError
from bodypad.models.base import StrictModel, validate_model
from bodypad.models.config.capture import CaptureConfig
from bodypad.models.config.carve import CarveConfig
from bodypad.models.config.fit import FitConfig
from bodypad.models.config.interpret import InterpretConfig
from bodypad.models.config.segment import SegmentConfig

__all__ = [
    "PadConfig", "SegmentConfig", "CarveConfig", "FitConfig", "InterpretConfig", "CaptureConfig",
    "load_config",
]


class PadConfig(StrictModel):
    """Everything a pad can be told, by stage."""

    capture: CaptureConfig = Field(default_factory=CaptureConfig)
    segment: SegmentConfig = Field(default_factory=SegmentConfig)
    carve: CarveConfig = Field(default_factory=CarveConfig)
    fit: FitConfig = Field(default_factory=FitConfig)
    interpret: InterpretConfig = Field(default_factory=InterpretConfig)
    event_queue_size: int = Field(default=1024, ge=16, le=1_000_000, description="Bounded event queue length.")
    frame_queue_size: int = Field(default=2, ge=1, le=64, description="Frame sets waiting for processing; older ones are dropped.")
    segment_ahead: int = Field(default=2, ge=1, le=2,
                               description="Frame sets the segmentation worker processes may have in hand at once, "
                                           "for sources that wait for the pad (recordings, lock-step): with 2, a "
                                           "worker done with its cameras of one set starts on the next while the "
                                           "other is still busy (docs/performance.md). Live sources always use 1, "
                                           "so a fresh set never waits behind another.")


MAX_FILE_BYTES = 1 << 20


def read_text_file(path: Path, error: type = ConfigError, max_bytes: int = MAX_FILE_BYTES) -> str:
    """Read a small UTF-8 text file or raise ``error`` naming it."""
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise error(f"cannot read file: {exc.strerror}", file=path) from None
    if size > max_bytes:
        raise error("file is too large", file=path, expected=f"at most {max_bytes} bytes", got=f"{size} bytes")
    raw = path.read_bytes()
    if not raw.strip():
        raise error("file is empty", file=path)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error("file is not UTF-8 text", file=path, got=f"byte {exc.start}: {raw[exc.start:exc.start+1]!r}") from None


def parse_data_file(path: Path, error: type = ConfigError) -> dict[str, Any]:
    """Parse a TOML or JSON file (by suffix; JSON for .json, else TOML) into a dict."""
    text = read_text_file(path, error)
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise error(f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}", file=path) from None
    else:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise error(f"not valid TOML: {exc}", file=path) from None
    if not isinstance(data, dict):
        raise error("top level must be a table/object", file=path, got=type(data).__name__)
    return data


def load_config(source: "str | Path | dict[str, Any] | PadConfig | None") -> PadConfig:
    """A :class:`PadConfig` from a file path, a dict, a config, or None (defaults)."""
    if source is None:
        return PadConfig()
    if isinstance(source, PadConfig):
        return source
    if isinstance(source, dict):
        return validate_model(PadConfig, source, error=ConfigError)
    path = Path(source)
    return validate_model(PadConfig, parse_data_file(path), file=path, error=ConfigError)
