"""The pictures of a run that both InK's rerun view (``replay/view.py``) and the trace's visual
channels (:mod:`ink.trace.visual`) draw: one palette, the knowledge map as an image, and each
monitor event's name and log level, so that the two never disagree."""

from __future__ import annotations

import numpy as np

from ink.trace.messages import Event

UNKNOWN_WALL_C, UNKNOWN_FREE_C = (64, 66, 84, 255), (172, 175, 186, 255)  # unknown cells, by what they truly are
FREE_C, WALL_C = (246, 248, 242, 255), (215, 50, 50, 255)  # known cells
MAZE_WALL_C, MAZE_FREE_C = (8, 8, 12, 255), (92, 92, 104, 255)  # the true maze (compare's view)
EVENT_COLOURS = {Event.BUMP: (255, 110, 0), Event.STALLED: (0, 225, 255), Event.TIMEOUT: (170, 90, 255),
                 Event.FAILED: (255, 0, 255), Event.FELL: (255, 40, 40), Event.RIGHTED: (60, 230, 90)}
EVENT_NAMES = {Event.BUMP: "bump", Event.STALLED: "stall", Event.TIMEOUT: "timeout", Event.FAILED: "failed",
               Event.FELL: "fell", Event.RIGHTED: "righted"}
START_C, GOAL_C = (60, 200, 90), (255, 215, 0)
PLAN_C = (20, 20, 30, 230)  # the planned path: black, seen over free (white) and unknown (greys) cells
STRAIGHT_C = (255, 255, 255, 230)  # the latest straight move past the next cell


def grid_image(mask_by_colour: list[tuple[np.ndarray, tuple]], shape: tuple[int, int]) -> np.ndarray:
    """An RGBA image of a grid ``[y, x]``, row y = cell row y (the transform mirrors it so that y
    is up): each mask painted in its colour."""
    img = np.zeros((*shape, 4), dtype=np.uint8)
    for mask, colour in mask_by_colour:
        img[mask] = colour
    return img


def maze_image(walls: np.ndarray) -> np.ndarray:
    """The true maze, opaque: walls near black, free cells mid grey (outside the map: nothing)."""
    return grid_image([(walls, MAZE_WALL_C), (~walls, MAZE_FREE_C)], walls.shape)


def knowledge_image(state: np.ndarray, walls: np.ndarray) -> np.ndarray:
    """The knowledge map ``state`` (0 unknown, 1 free, 2 wall; ``[y, x]``) drawn with the true
    ``walls``: an unknown cell shows what it truly is, in colours far apart from each other and
    from the known ones."""
    unknown = state == 0
    return grid_image([(unknown & walls, UNKNOWN_WALL_C), (unknown & ~walls, UNKNOWN_FREE_C), (state == 1, FREE_C),
                       (state == 2, WALL_C)], state.shape)


#: rerun's log level of each monitor event: a bump, a stall, a timeout and a fall are what a run
#: is about (warnings), a low level that failed an error, a righting news
EVENT_LEVELS = {Event.BUMP: "WARN", Event.STALLED: "WARN", Event.TIMEOUT: "WARN", Event.FELL: "WARN",
                Event.FAILED: "ERROR", Event.RIGHTED: "INFO"}
