"""Entry point ``personseg_foreground`` (group ``bodypad``): registers the ``personseg`` extractor.

Registered whether or not MediaPipe is installed (importing this module does
not import it): asking for ``personseg`` without it fails with a clear error
when the extractor is made, and ``bodypad_personseg.available()`` says beforehand.
"""

from __future__ import annotations

from typing import Callable

import bodypad
from bodypad_personseg.extractor import PersonSegExtractor

__all__ = ["bodypad_register_foreground"]


@bodypad.hookimpl
def bodypad_register_foreground(register: Callable[..., None]) -> None:
    register("personseg", PersonSegExtractor)
