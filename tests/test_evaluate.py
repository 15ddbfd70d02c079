import numpy as np
import pytest

from ink.envs.priors import named_belief
from ink.core.grid import Cell, GridMap
from ink.loop.evaluate import evaluate, run_world
from ink.planners import make_planner
from ink.planners.base import Decision


def test_dstar_up_first_on_wh_is_the_closed_form():
    # Up first: climb column 0, bump, sweep right bumping once per column before the opening:
    # 18 moves + opening column bumps -> mean 18 + 4.5.
    ev = evaluate(make_planner("dstar", tie="URDL"), named_belief("h"))
    assert ev.all_reached
    assert ev.mean_steps == pytest.approx(22.5)
    per = {w.label: w.steps for w in ev.worlds}
    assert per["h:4:0"] == 18 and per["h:4:9"] == 27


def test_right_first_tie_order_changes_the_figure():
    ev = evaluate(make_planner("dstar", tie="RULD"), named_belief("h"))
    assert ev.mean_steps == pytest.approx(31.5)


def optimistic_astar_steps(walls, start, goal):
    """An independent simulator of replanning A* with bump sensing (the oracle for the evaluator)."""
    from ink.core.search import astar

    known = np.zeros_like(walls)
    cell, steps = start, 0
    while cell != goal:
        nxt = astar(~known, cell, goal).path[1]
        steps += 1
        if walls[nxt[1], nxt[0]]:
            known[nxt[1], nxt[0]] = True
        else:
            cell = nxt
    return steps


def test_evaluator_matches_an_independent_simulation_per_world():
    b = named_belief("v").subset([0, 13, 40, 79])
    ev = evaluate(make_planner("astar", tie="URDL"), b)
    assert [w.label for w in ev.worlds] == list(b.labels)
    assert [w.steps for w in ev.worlds] == [optimistic_astar_steps(w, (0, 0), (9, 9)) for w in b.walls]
    assert all(w.outcome == "reached" for w in ev.worlds)


class Stubborn:
    """Walks back and forth between the first two cells: the episode must end at the step cap, not loop."""

    name = "stubborn"

    def reset(self, knowledge: GridMap, start: Cell, goal: Cell) -> None:
        pass

    def decide(self, knowledge: GridMap, cell: Cell) -> Decision:
        return Decision((1 - cell[0], cell[1]))


def test_step_cap_ends_episode_as_failed():
    walls = np.zeros((4, 4), dtype=bool)
    steps, outcome, _ = run_world(Stubborn(), walls, (0, 0), (3, 3))
    assert outcome == "step_cap" and steps == 10 * 16
    steps, outcome, _ = run_world(Stubborn(), walls, (0, 0), (3, 3), step_cap=7)
    assert (steps, outcome) == (7, "step_cap")


def test_unknown_planner_lists_choices():
    with pytest.raises(ValueError, match="choose one of"):
        make_planner("nope")
