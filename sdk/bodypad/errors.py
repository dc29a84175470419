"""The one exception tree of bodypad.

Every error a user can cause by giving bodypad bad input is a
:class:`BodypadInputError` (the command line turns it into exit code 2 and a
one-line message, no traceback). Everything else that bodypad raises on
purpose is a :class:`BodypadError`.

    BodypadError
    ├── BodypadInputError          bad input: a file, a field, an argument
    │   ├── RigError               rig / calibration files
    │   ├── ConfigError            pad configuration files and options
    │   ├── GrammarError           pose-grammar files
    │   ├── MotionError            motion files and BVH
    │   ├── SourceError            a source URI or recording that cannot be opened
    │   └── ResourceLimitError     a request that would not fit (memory, size)
    ├── PluginError                a plugin misbehaved (isolated, reported)
    └── DeviceClosedError          a verb used on a closed pad
"""

from __future__ import annotations

from pathlib import Path

__all__ = [
    "BodypadError",
    "BodypadInputError",
    "RigError",
    "ConfigError",
    "GrammarError",
    "MotionError",
    "SourceError",
    "ResourceLimitError",
    "PluginError",
    "DeviceClosedError",
]


class BodypadError(Exception):
    """Base class of every exception bodypad raises on purpose."""


class BodypadInputError(BodypadError, ValueError):
    """Bad input: names the file (if any), the field (if any), what was expected and what came.

    Parameters
    ----------
    message:
        What is wrong, in a sentence.
    file:
        The file the input came from, if any.
    field:
        Dotted path of the offending field inside the file (``cam_01.matrix``), if any.
    expected, got:
        Short descriptions of what was expected and what was found.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        field: str | None = None,
        expected: str | None = None,
        got: str | None = None,
    ) -> None:
        self.message = message
        self.file = str(file) if file is not None else None
        self.field = field
        self.expected = expected
        self.got = got
        super().__init__(self.__str__())

    def __str__(self) -> str:  # one line, fit for stderr
        parts = []
        if self.file:
            parts.append(self.file)
        if self.field:
            parts.append(self.field)
        where = ": ".join(parts)
        text = f"{where}: {self.message}" if where else self.message
        if self.expected is not None or self.got is not None:
            text += f" (expected {self.expected or '?'}, got {self.got or '?'})"
        return text


class RigError(BodypadInputError):
    """A rig or calibration file is missing, malformed or inconsistent."""


class ConfigError(BodypadInputError):
    """A pad configuration file or option is invalid."""


class GrammarError(BodypadInputError):
    """A pose-grammar file is invalid."""


class MotionError(BodypadInputError):
    """A motion file (JSON or BVH) is invalid."""


class SourceError(BodypadInputError):
    """A source URI, camera or recording cannot be opened or is inconsistent."""


class ResourceLimitError(BodypadInputError):
    """A request would not fit the machine (e.g. a voxel grid too large for memory)."""


class PluginError(BodypadError):
    """A plugin raised or returned something invalid; it has been disabled."""

    def __init__(self, plugin: str, hook: str, cause: BaseException) -> None:
        self.plugin = plugin
        self.hook = hook
        self.cause = cause
        super().__init__(f"plugin {plugin!r} failed in {hook}: {type(cause).__name__}: {cause}")


class DeviceClosedError(BodypadError):
    """A pad verb was used after ``close()``."""
