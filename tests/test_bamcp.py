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
    from ink.planners.exact import ExactSolver

    b = named_belief("h").subset(range(0, 80, 16))
    cstar = ExactSolver(b, (9, 9)).value((0, 0))  # this 5-world subset's own optimum
    ev = evaluate(BAMCPPlanner(prior=0.9, simulations=200, seed=0), b)
    assert ev.mean_steps > cstar + 1.0, (ev.mean_steps, cstar)


def test_a_world_alone_runs_as_within_a_sweep():
    """BAMCP reseeds per episode: a world's run does not depend on the worlds evaluated before it."""
    b = named_belief("v").subset([3, 41, 77])
    ev = evaluate(BAMCPPlanner(prior=0.9, simulations=100, seed=2), b)
    alone = evaluate(BAMCPPlanner(prior=0.9, simulations=100, seed=2), b.subset([2]))
    assert alone.worlds[0].steps == ev.worlds[2].steps


def test_prior_must_be_a_probability():
    with pytest.raises(ValueError, match="prior"):
        BAMCPPlanner(prior=1.5)
