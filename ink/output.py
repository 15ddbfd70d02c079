"""Every file InK writes is whole or absent: written under a temporary name in its own directory,
then renamed into place (a rename within one file system is atomic: a reader sees the old file,
or none, or the whole new one, never half of it).

    with atomic(path) as tmp:      # write tmp; on leaving the block it becomes path
        ...

A failed write (a full disk, an I/O error) leaves no file, neither the temporary one nor a partial
``path``, and is one :class:`OutputError` whose message names the file and the cause
(``disk full writing rows.json``); the commands print it as ``error: ...`` and exit
:data:`ink.loop.outcome.EXIT_TRACE` (6), as ``ink.run`` does for its trace.
"""

from __future__ import annotations

import contextlib
import errno
import os
from pathlib import Path
from typing import Any, Iterator


def disk_full(exc: OSError) -> bool:
    """Whether a failed write failed for want of space (Python's errno, or a Rust writer's words)."""
    return exc.errno in (errno.ENOSPC, errno.EDQUOT) or any(s in str(exc) for s in ("No space left", "os error 28", "disk full"))


class OutputError(OSError):
    """An output file could not be written; the message names it and why."""

    @classmethod
    def of(cls, path: Path, exc: OSError) -> "OutputError":
        if disk_full(exc):
            return cls(f"disk full writing {path}: free some space or write elsewhere; nothing was written there")
        return cls(f"cannot write {path}: {exc.strerror or exc}; nothing was written there")


def temporary(path: Path) -> Path:
    """The temporary name of ``path`` while it is written: hidden, beside it, this process's own."""
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


@contextlib.contextmanager
def atomic(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path to write ``path``'s content to; renamed to ``path`` when the block ends
    without an exception, removed when it raises (an ``OSError`` raised as :class:`OutputError`)."""
    path = Path(path)
    tmp = temporary(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise OutputError.of(path, exc) from None
        raise


def write_fd(fd: int, data: bytes) -> None:
    """All of ``data`` to the file descriptor ``fd`` (a stream to the standard output): written in
    pieces until none is left, so that a full disk is an ``OSError``, never a short file without a
    word (a buffered write can stop short and say nothing)."""
    view = memoryview(data)
    while view:
        n = os.write(fd, view[:1 << 20])
        if n <= 0:
            raise OSError(errno.EIO, "the write made no progress")
        view = view[n:]


def save_figure(fig: Any, path: str | os.PathLike, dpi: int = 110) -> None:
    """A matplotlib figure saved to ``path`` whole or not at all (its format from the suffix), then closed."""
    import matplotlib.pyplot as plt

    try:
        with atomic(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format=Path(path).suffix.lstrip(".") or "png")
    finally:
        plt.close(fig)


def write_text(path: str | os.PathLike, text: str) -> None:
    """``path`` holding ``text``, whole or not at all."""
    with atomic(path) as tmp:
        tmp.write_text(text)


__all__ = ["OutputError", "atomic", "disk_full", "save_figure", "temporary", "write_fd", "write_text"]
