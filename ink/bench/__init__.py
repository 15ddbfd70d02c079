"""Benchmarks that print tables against the paper's figures (``python -m ink.bench ...``)."""

from __future__ import annotations

import argparse
import os
from typing import Callable, NoReturn


def _at_least(low: int, why: str = "") -> Callable[[str], int]:
    """An argparse type: an integer >= ``low`` (``why``: what a smaller one would mean)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}{why}, got {value}")
        return value

    return parse


#: an integer >= 1 (a bench of zero seeds or pairs runs nothing)
at_least_one = _at_least(1, " (nothing would run)")
#: an integer >= 0 (a count that may be none, never negative)
at_least_zero = _at_least(0)


def seconds(text: str) -> float:
    """An argparse type: a number of seconds >= 0 (0: no limit)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a number of seconds >= 0 (0: no limit), got {text}")
    return value


def writable(path: str | None, what: str) -> None:
    """Make the parent directory of an output file before any run (a missing one would lose them
    all at the end); a path that cannot be written is a usage error."""
    from pathlib import Path

    from ink.config import ConfigError

    if not path:
        return
    target = Path(path)
    parent = next((p for p in target.parents if p.exists()), None)
    if parent is not None and not parent.is_dir():
        raise ConfigError(f"{what} {path}: cannot write there ({parent} is not a directory)")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{what} {path}: cannot make its directory ({exc.strerror})") from None
    if target.is_dir() or not os.access(target.parent, os.W_OK) or target.exists() and not os.access(target, os.W_OK):
        raise ConfigError(f"{what} {path}: cannot write there ({'a directory' if target.is_dir() else 'no write permission'})")


def writable_dir(path: str | os.PathLike | None, what: str) -> None:
    """Make an output directory before any run; one that cannot be made or written is a usage error."""
    from pathlib import Path

    from ink.config import ConfigError

    if not path:
        return
    try:
        Path(path).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{what} {path}: cannot make the directory ({exc.strerror})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ConfigError(f"{what} {path}: cannot write there (no write permission)")


class Parser(argparse.ArgumentParser):
    """argparse, with a usage error in two lines (the error, then where the usage is) instead of
    the whole usage text."""

    def error(self, message: str) -> "NoReturn":  # type: ignore[override]
        self.exit(2, f"error: {self.prog}: {message}\n(`{self.prog} --help` for the usage)\n")
