"""Base classes for bodypad's pydantic models and the boundary loader.

Two kinds of files (CONVENTIONS): bodypad's **own** files are strict — an
unknown key is an error, so typos are caught — and **interchange** files are
lenient about unknown keys and number types but strict about what makes them
wrong. :func:`validate_model` turns pydantic's errors into bodypad's typed
errors that name the file, the field, what was expected and what came.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from bodypad.errors import BodypadInputError, ConfigError

__all__ = ["StrictModel", "LenientModel", "FrozenModel", "validate_model", "check_finite"]

M = TypeVar("M", bound=BaseModel)


class StrictModel(BaseModel):
    """A model of one of bodypad's own files: unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)


class LenientModel(BaseModel):
    """A model of an interchange file: unknown keys are ignored."""

    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)


class FrozenModel(BaseModel):
    """An immutable message (events, frames of output)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def check_finite(values: Any, what: str = "value") -> Any:
    """Raise ``ValueError`` if any number in a (nested) list is NaN or infinite."""

    def walk(v: Any) -> None:
        if isinstance(v, (list, tuple)):
            for x in v:
                walk(x)
        elif isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"{what} must be finite numbers, got {v}")

    walk(values)
    return values


def _loc(err: dict[str, Any]) -> str:
    return ".".join(str(p) for p in err.get("loc", ()))


def validate_model(
    cls: type[M],
    data: Any,
    *,
    file: str | Path | None = None,
    prefix: str = "",
    error: type[BodypadInputError] = ConfigError,
) -> M:
    """Validate ``data`` into ``cls`` or raise ``error`` naming file and field.

    Only the first problem is reported in the message (the rest are on
    ``error.errors``), so a person fixes one line at a time.
    """
    try:
        return cls.model_validate(data)
    except ValidationError as exc:
        errs = exc.errors(include_url=False)
        first = errs[0]
        field = _loc(first)
        if prefix:
            field = f"{prefix}.{field}" if field else prefix
        got = first.get("input")
        got_s = _short(got)
        msg = first.get("msg", "invalid")
        if first.get("type") == "extra_forbidden":
            msg = "unknown key (bodypad's own files are strict; check the spelling)"
            got_s = None
        elif first.get("type") == "missing":
            msg = "missing required field"
            got_s = "nothing"
        e = error(msg, file=file, field=field or None, expected=None, got=got_s)
        e.errors = errs  # type: ignore[attr-defined]
        raise e from None


def _short(v: Any, limit: int = 60) -> str:
    s = repr(v)
    return s if len(s) <= limit else s[: limit - 3] + "..."
