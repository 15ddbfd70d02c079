"""InK's glue for Hydra's Ray launcher (the ``ray`` extra): the sweep parent's SIGTERM handler kept
through ``ray.init`` (:mod:`ink.sweep` stops a sweep on it). It lives with the launcher plug-ins,
not in the library: Ray is no dependency of InK's, and this module imports it only when
``python -m ink.run -m hydra/launcher=ray`` runs."""

from __future__ import annotations

import os


def keep_handlers_through_ray() -> None:
    """Hydra's Ray launcher calls ``ray.init`` in the parent, which replaces its SIGTERM handler
    (with ``sys.exit``, and in C with one that aborts, exit 134): without this a SIGTERM killed the
    parent mid-sweep and left the running jobs to Ray's shut-down. Ray reads the environment
    variable below; its Python handler is set through the one function made a no-op here (Ray's
    private API: if it moves, the parent's SIGTERM is Ray's again and ``tests/test_sweep.py`` says so)."""
    os.environ.setdefault("RAY_DISABLE_FAILURE_SIGNAL_HANDLER", "1")
    try:
        import ray._private.utils as ray_utils
    except ImportError:
        return
    if hasattr(ray_utils, "set_sigterm_handler"):
        ray_utils.set_sigterm_handler = lambda _handler: None
