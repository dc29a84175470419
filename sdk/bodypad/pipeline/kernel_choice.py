"""Which per-voxel or per-pixel loops run: a plain definition or its numba-compiled twin (the same results).

The ``kernels`` settings of the stages (``segment.kernels``, ``carve.kernels``) are resolved here: one rule for
``"auto"`` (compiled when numba imports, the plain path with a warning otherwise), one :class:`ConfigError`
for ``"compiled"`` without numba, and each compiled module warmed up once a process. (``fit.kernels`` has its
own resolver, ``fit.tracker.kernels_for``, which returns the fitter's kernel object and announces the first
compilation.)
"""

from __future__ import annotations

import importlib
import logging
from typing import Any

from bodypad.errors import ConfigError

__all__ = ["load_compiled"]

log = logging.getLogger(__name__)

_WARM: set[str] = set()   # modules whose kernels this process has compiled or loaded already


def load_compiled(choice: str, module: str, what: str, *, field: str, plain: str) -> Any:
    """The compiled kernels' ``module`` (warmed up: compiled, or loaded from numba's cache) when the setting
    ``field`` (``choice``: ``plain``, ``"compiled"`` or ``"auto"``) asks for them and numba imports, else None.
    ``"compiled"`` without numba is a :class:`ConfigError` naming the field; ``"auto"`` then logs a warning
    naming ``what`` falls back."""
    if choice == plain:
        return None
    try:
        kernels = importlib.import_module(module)   # imports numba
    except ImportError as e:
        if choice == "compiled":
            raise ConfigError(f"the compiled {what} need numba, which cannot be imported ({e}); install it "
                              f"(pip install numba) or set {field} to '{plain}' or 'auto'",
                              field=field, expected=f"'{plain}' or 'auto' without numba",
                              got="'compiled'") from e
        log.warning("%s 'auto': numba cannot be imported (%s); the %s run on %s "
                    "(the same results, slower)", field, e, what, "OpenCV" if plain == "opencv" else plain)
        return None
    if module not in _WARM:   # once a process: every extractor, segmenter and carver asks
        kernels.warm_up()
        _WARM.add(module)
    return kernels
