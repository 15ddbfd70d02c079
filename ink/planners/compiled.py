"""The compiled parts of the planners (``_exact.c``, ``_rollouts.c``, ``_bwts.c``, built by ``setup.py``), where
the install could build them; each has a Python / numpy version beside it that is used otherwise."""

from __future__ import annotations

import importlib
from functools import cache
from types import ModuleType


@cache
def compiled(name: str) -> ModuleType | None:
    """``ink.planners.<name>`` (``"_exact"``, ``"_rollouts"`` or ``"_bwts"``), or None where it was not built."""
    try:
        return importlib.import_module(f"ink.planners.{name}")
    except ImportError:
        return None


def not_built(what: str) -> ValueError:
    return ValueError(f"the compiled {what} is not built (reinstall with a C compiler: pip install -e .)")
