import numpy as np
import pytest

from ink.belief import named_belief
from ink.evaluate import evaluate, run_world
from ink.grid import GridMap
from ink.planners.bamcp import BAMCPPlanner


def test_bamcp_reaches_goal_in_open_grid_with_certain_prior():
    walls = np.zeros((5, 5), dtype=bool)
    steps, outcome, _ = run_world(BAMCPPlanner(prior=1.0, simulations=300, seed=0), walls, (0, 0), (4, 4))
    assert outcome == "reached" and steps <= 12


def test_bamcp_is_seeded_and_proposes_neighbours():
    m = GridMap.unknown((10, 10))
    a, b = BAMCPPlanner(simulations=200, seed=3), BAMCPPlanner(simulations=200, seed=3)
    for p in (a, b):
        p.reset(m, (0, 0), (9, 9))
    da, db = a.decide(m, (0, 0)), b.decide(m, (0, 0))
    assert da.subgoal == db.subgoal and da.subgoal in {(0, 1), (1, 0)}


def test_bamcp_is_worse_than_the_structured_optimum_on_wh():
    b = named_belief("h").subset(range(0, 80, 16))
    ev = evaluate(BAMCPPlanner(prior=0.9, simulations=200, seed=0), b)
    assert ev.mean_steps > 22.5


def test_prior_must_be_a_probability():
    with pytest.raises(ValueError, match="prior"):
        BAMCPPlanner(prior=1.5)
