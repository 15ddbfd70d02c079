"""Prior weightings of a belief set's worlds by their labels (``planner.weights``).

A belief set says which worlds are possible; a weighting says which are likelier. Each rule gives
a weight per world from its label (the labels every builder writes: ``h:LINE:OPENING`` /
``v:LINE:OPENING`` for the line-wall families and the generated sets, a maze's name for the priors
made of mazes); the belief set normalises them (:func:`ink.core.belief.world_weights`).

- ``uniform``: every world alike (also over a prior file's own weight lines);
- ``doors_low:F`` / ``doors_high:F``: a line-wall world's weight falls linearly from ``F`` for the
  opening at index 0 of its line (``doors_high``: at the last index) to 1 at the line's other end
  (the last cell of the grid along it), so doors near that end are up to ``F`` times likelier; a
  world of another kind weighs 1. The weight depends on the world alone, not on which others are
  in the set: on a set filtered by the map (InK-BWTS's generated sets, the worlds a contradiction
  leaves) the weights are the family's prior conditioned on the map;
- ``prefer:PREFIX:F``: worlds whose label starts with ``PREFIX`` weigh ``F``, the others 1
  (``prefer:LARGE_MAZE:4`` over ``gr_mazes``);
- ``standard:F``: worlds whose label does not say ``flipped`` (the standard orientation of a maze,
  not its mirror images) weigh ``F``.

``F`` is a number > 0 (below 1 makes those worlds less likely).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from ink.core.belief import LineLabel

if TYPE_CHECKING:
    from ink.core.belief import BeliefSet

#: the rule names and their argument forms, for errors and --help
RULES = ("uniform", "doors_low:F", "doors_high:F", "prefer:PREFIX:F", "standard:F")


class WeightingError(ValueError):
    """A ``planner.weights`` spec that is not one of :data:`RULES`."""


def _factor(text: str, spec: str) -> float:
    try:
        f = float(text)
    except ValueError:
        raise WeightingError(f"weights {spec!r}: the factor {text!r} is not a number; e.g. doors_low:4") from None
    if not np.isfinite(f) or f <= 0:
        raise WeightingError(f"weights {spec!r}: the factor must be a finite number > 0, got {text}")
    return f


def _doors(labels: Sequence[str], shape: tuple[int, int], factor: float, high: bool) -> np.ndarray:
    out = np.ones(len(labels))
    for i, label in enumerate(labels):
        wall = LineLabel.parse(label)
        if wall is None:
            continue
        last = wall.cells_along(shape) - 1  # the line's last opening: its end on the grid
        if last <= 0:
            continue
        frac = min(wall.opening, last) / last  # 0 at index 0, 1 at the line's end
        out[i] = 1.0 + (factor - 1.0) * (frac if high else 1.0 - frac)
    return out


Rule = Callable[[Sequence[str], tuple[int, int]], np.ndarray]


def parse(spec: str) -> Rule:
    """The rule ``spec`` names (one of :data:`RULES`), as (labels, grid shape) -> weights; raises
    :class:`WeightingError` in one line for a spec it does not know or a bad factor."""
    name, _, rest = spec.partition(":")
    if name == "uniform" and not rest:
        return lambda labels, _shape: np.ones(len(labels))
    if name in ("doors_low", "doors_high"):
        f = _factor(rest, spec)
        return lambda labels, shape: _doors(labels, shape, f, high=name == "doors_high")
    if name == "standard":
        f = _factor(rest, spec)
        return lambda labels, _shape: np.where([" flipped" not in lab for lab in labels], f, 1.0)
    if name == "prefer":
        prefix, _, factor = rest.rpartition(":")
        if not prefix:
            raise WeightingError(f"weights {spec!r}: give prefer:PREFIX:F, e.g. prefer:LARGE_MAZE:4")
        f = _factor(factor, spec)
        return lambda labels, _shape: _prefer(labels, prefix, f, spec)
    raise WeightingError(f"weights {spec!r} not understood: use {', '.join(RULES)}")


def weighting(spec: str, labels: Sequence[str], shape: tuple[int, int]) -> np.ndarray:
    """The weights ``spec`` gives worlds with these labels on a grid of ``shape`` (rows, columns:
    the belief set's own, so a line's length; :func:`parse`)."""
    return parse(spec)(labels, shape)


def weigh(belief: "BeliefSet", spec: str | None) -> "BeliefSet":
    """``belief`` weighted by ``spec`` (``planner.weights``); as it is when ``spec`` is None (a
    prior file's own weight lines stay). The rules give every world a weight > 0."""
    return belief if spec is None else belief.with_weights(weighting(spec, belief.labels, belief.shape))


def _prefer(labels: Sequence[str], prefix: str, f: float, spec: str) -> np.ndarray:
    hits = np.array([lab.startswith(prefix) for lab in labels], dtype=bool)
    if not hits.any():
        raise WeightingError(f"weights {spec!r}: no world's label starts with {prefix!r} (labels: "
                             f"{', '.join(list(labels)[:4])}{', ...' if len(labels) > 4 else ''})")
    return np.where(hits, f, 1.0)


__all__ = ["RULES", "WeightingError", "parse", "weigh", "weighting"]
