"""How a goal ends, and the exit status of ``python -m ink.run`` (documented in ``--help`` and the README).

A goal's outcome is one of :data:`OUTCOMES`; a run exits 0 only when every goal was reached, else
with the code of the first goal that was not.
"""

from __future__ import annotations

import signal
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from enum import StrEnum


class Outcome(StrEnum):
    """How a goal ended (an ``/episode`` record's ``outcome``): reached the goal; the goal is cut
    off on the map; the step cap ran out; the low level broke down (the ant fell); an exception (a
    bug) inside the goal; stopped by Ctrl-C or SIGTERM. ``RUNNING`` marks a goal's start."""

    RUNNING = "running"
    REACHED = "reached"
    NO_PATH = "no_path"
    STEP_CAP = "step_cap"
    FAILED = "failed"
    ERROR = "error"
    INTERRUPTED = "interrupted"


OUTCOMES = tuple(o for o in Outcome if o is not Outcome.RUNNING)

EXIT_OK = 0
EXIT_ERROR = 1  # an internal error: a bug (its traceback is printed; the trace says "error")
EXIT_USAGE = 2  # a user error: a bad config value, file, world or checkpoint (one or two lines, no traceback)
EXIT_TRACE = 6  # the trace could not be written (disk full, an I/O error): the run stopped at the first failed write
EXIT_CODES = {Outcome.REACHED: EXIT_OK, Outcome.ERROR: EXIT_ERROR, Outcome.NO_PATH: 3, Outcome.STEP_CAP: 4,
              Outcome.FAILED: 5}


def signal_exit(signum: int) -> int:
    """The shell's convention: 128 + the signal number (130 for Ctrl-C, 143 for SIGTERM)."""
    return 128 + int(signum)


class Interrupted(KeyboardInterrupt):
    """A signal (SIGINT, SIGTERM) stopped the run; raised where the run was, like Ctrl-C."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)


_pending: list[int] = []  # the signals whose handler ran in this process


def on_signal(signum: int, _frame: object) -> None:
    """The handler of Ctrl-C and SIGTERM: raises :class:`Interrupted` where the run is, and
    remembers the signal (an exception raised inside a C extension's call back into Python, such
    as numpy importing a module, can be dropped there: :func:`raise_pending` raises it again)."""
    _pending.append(int(signum))
    raise Interrupted(signum)


@contextmanager
def _interrupts_handled_by(handler: Callable[[int, object], None]) -> Iterator[None]:
    """Ctrl-C and SIGTERM go to ``handler`` inside this block; the handlers before it come back after."""
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in previous:
        signal.signal(s, handler)
    try:
        yield
    finally:
        for s, handler_before in previous.items():
            signal.signal(s, handler_before)


def deferred_interrupts(then: Callable[[int], object] | None = None) -> AbstractContextManager[None]:
    """Ctrl-C and SIGTERM are noted, not raised, inside this block (a file being set up is not left
    half-made; Hydra and OmegaConf, composing a config, are not cut off mid-way: an exception raised
    there can come out as another, a config error); the next :func:`raise_pending` raises them.
    ``then(signum)``, if given, runs after each is noted (a sweep's parent stops its jobs)."""
    def note(signum: int, _frame: object) -> None:
        _pending.append(int(signum))
        if then is not None:
            then(signum)

    return _interrupts_handled_by(note)


def raising_interrupts() -> AbstractContextManager[None]:
    """Ctrl-C and SIGTERM raise :class:`Interrupted` where the run is, inside this block (the run
    itself: its loop records the goal as ``interrupted``)."""
    return _interrupts_handled_by(on_signal)


def pending() -> int | None:
    """The first signal noted in this process (None: none came)."""
    return _pending[0] if _pending else None


def raise_pending() -> None:
    """At a safe point of the run (each high-level step, after the build): raise the interrupt
    whose handler ran, in case its exception was lost."""
    if _pending:
        raise Interrupted(_pending[0])


def run_exit_code(outcomes: list[str]) -> int:
    """0 if every goal was reached, else the code of the first goal that was not."""
    for o in outcomes:
        if o != Outcome.REACHED:
            return EXIT_CODES.get(o, EXIT_ERROR)
    return EXIT_OK
