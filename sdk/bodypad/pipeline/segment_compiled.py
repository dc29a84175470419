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

from bodypad.pipeline.kernel_choice import load_compiled

__all__ = ["compiled_loops"]


def compiled_loops(choice: str) -> bool:
    """Whether ``segment.kernels`` (``choice``) runs the segmenter's compiled loops; compiles (or loads) them if so."""
    return load_compiled(choice, "bodypad.pipeline._segment_nb", "segmentation loops", field="segment.kernels",
                         plain="opencv") is not None
