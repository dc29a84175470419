"""The segmenter's per-pixel loops compiled (numba), equal to their OpenCV definitions to the bit.

``segment.kernels`` chooses: ``"opencv"`` (the definitions: whole-plane OpenCV calls), ``"compiled"`` (these
loops; a :class:`bodypad.errors.ConfigError` naming the field when numba cannot be imported) or ``"auto"``
(compiled when numba imports). The mog2 plugin's models follow the same setting (``bodypad_mog2.gmm``).

:func:`shadow_box` is :func:`bodypad.pipeline.segment_shadow.shadow_mask`'s test on the candidates' box:
OpenCV computes ~13 float32 planes over the whole box (products, 1×3 transforms, comparisons); this visits
each pixel once and only the candidates. The same float32 arithmetic: the three dot products of uint8
colours are integers below 2²⁴ (exact in any order), every further product is one correctly rounded float32
multiplication as OpenCV's (``cv2.multiply`` by a scalar multiplies by the scalar cast to float32; ``compare``
against a scalar compares with it cast to float32).
"""

from __future__ import annotations

import importlib
import logging
from typing import Any

from bodypad.errors import ConfigError

__all__ = ["compiled_loops", "load_compiled"]

log = logging.getLogger(__name__)

_WARM: set[str] = set()   # modules whose kernels this process has compiled or loaded already


def compiled_loops(choice: str) -> bool:
    """Whether ``segment.kernels`` (``choice``) runs the segmenter's compiled loops; compiles (or loads) them if so."""
    return load_compiled(choice, "bodypad.pipeline._segment_nb", "segmentation loops") is not None


def load_compiled(choice: str, module: str, what: str, *, field: str = "segment.kernels",
                  plain: str = "opencv") -> Any:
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
    if module not in _WARM:   # once a process: every extractor and segmenter asks (one per camera)
        kernels.warm_up()
        _WARM.add(module)
    return kernels
