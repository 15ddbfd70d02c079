"""planner=sorb: the critic distance, the replay-buffer graph, and honest runs through the factory."""

import numpy as np
import pytest

from ink.build import build
from ink.compose import compose
from ink.config import ConfigError
from ink.loop.sorb import build_graph, plan
from ink.lowlevel.critic import Critic

SORB = ["planner=sorb", "env=pointenv", "lowlevel.checkpoint=pointenv_critic"]


@pytest.fixture(scope="module")
def critic():
    return Critic("pointenv_critic")


def test_critic_distance_grows_with_the_target_distance_up_to_the_reach(critic):
    cell = 2.0  # world units per maze cell in the point env (env.resize=2)
    d = critic.steps(critic.observe(np.zeros(2), np.array([[k * cell, 0.0] for k in (0.5, 1.0, 1.5, 2.0, 2.5, 4.0)])))
    assert np.all(np.diff(d[:5]) > 0), d  # farther targets take more steps ...
    assert d[5] == pytest.approx(d[4])  # ... up to the policy's reach (2.5 cells): beyond, it cannot tell
    # the shipped low level needs a few steps a cell (fullgraph: ~3 samples a cell)
    assert 1.0 <= d[1] <= 5.0


def test_graph_paths_are_chains_of_short_edges(critic):
    rng = np.random.default_rng(0)
    pos = rng.uniform(0, 8, size=(80, 2))
    g = build_graph(critic, pos.copy(), pos, max_distance=2.4)
    finite = np.isfinite(g.weights) & ~np.eye(80, dtype=bool)
    assert finite.any() and (g.weights[finite] <= 2.4).all()
    nodes, cost = plan(g, critic, pos[0], pos[-1], max_distance=2.4)
    assert np.isfinite(cost) and nodes
    hops = [g.weights[a, b] for a, b in zip(nodes, nodes[1:])]
    assert all(np.isfinite(h) for h in hops)
    first = critic.steps(critic.observe(pos[0], pos[nodes[0]][None]))[0]
    last = critic.steps(critic.observe(pos[nodes[-1]], pos[-1][None]))[0]
    assert cost == pytest.approx(first + sum(hops) + last)


def test_a_long_path_runs_from_the_start_to_the_goal(critic):
    # waypoints along a corridor one cell apart (2 world units): the path must visit them in order
    # from the start's end, so that the first waypoint is the one beside the agent
    xs = np.arange(2.0, 16.0, 2.0)
    pos = np.stack([xs, np.zeros_like(xs)], axis=1)
    rng = np.random.default_rng(1)
    order = rng.permutation(len(pos))  # stored in no particular order
    g = build_graph(critic, pos[order].copy(), pos[order], max_distance=2.4)
    nodes, cost = plan(g, critic, np.zeros(2), np.array([16.0, 0.0]), max_distance=2.4)
    assert np.isfinite(cost) and len(nodes) >= 3
    along = [float(g.positions[n][0]) for n in nodes]
    assert along == sorted(along) and along[0] == 2.0 and along[-1] == 14.0, along


def run_sorb(tmp_path, *overrides):
    from ink.record import record

    run, results = record(compose([*SORB, *overrides]), tmp_path / "t.mcap")
    from ink.trace import read_trace

    return run, results, read_trace(tmp_path / "t.mcap")


def test_sorb_with_cleanup_reaches_and_counts_its_exploration(tmp_path):
    # a smaller buffer and graph than the defaults (2000 samples, 300 nodes: a quarter of the time; reached on seeds 1-3)
    run, results, trace = run_sorb(tmp_path, "env.layout=four_rooms", "seed=1", "planner.prune_failed=true",
                                   "planner.explore_samples=2000", "planner.nodes=300")
    subgoals = trace.on("/subgoal")
    explore = [s for s in subgoals if s.strategy == "explore"]
    assert sum(s.samples for s in explore) >= run.config.planner.explore_samples  # phase 1 counted in full
    (ep,) = [e for e in trace.on("/episode") if e.outcome != "running"]
    assert ep.outcome == results[0].outcome == "reached"
    assert ep.samples == sum(s.samples for s in subgoals)  # every env step is in the first goal
    # reached means at the goal: the last recorded state is within the executor's radius of its centre
    last = np.array(subgoals[-1].positions[-2:])
    centre = np.asarray(run.env.abstraction.center(run.goal))
    assert np.linalg.norm(last - centre) <= run.config.lowlevel.radius * run.env.abstraction.cell_size + 1e-4
    assert not trace.on("/knowledge/update")  # non-InK: no knowledge map


def test_sorb_without_cleanup_ends_honestly(tmp_path):
    # the critic knows no walls: an edge across a corner can be tried for ever; the run must then end
    # as step_cap or no_path, never as reached away from the goal
    run, results, trace = run_sorb(tmp_path, "env.layout=four_rooms", "seed=1", "step_cap=60")
    assert results[0].outcome in ("reached", "step_cap", "no_path")
    if results[0].outcome == "reached":
        last = np.array(trace.on("/subgoal")[-1].positions[-2:])
        assert np.linalg.norm(last - np.asarray(run.env.abstraction.center(run.goal))) < 1.0


@pytest.mark.parametrize("overrides,message", [
    (["planner=sorb", "env=pointenv"], "has no SAC critic: use lowlevel.checkpoint=pointenv_critic"),
    (["planner=sorb", "env=antmaze"], "runs on the point envs"),
    (["planner=sorb", "env=pointenv", "lowlevel=scripted"], "runs on the point envs"),
    ([*SORB, "planner.max_distance=0"], "planner.max_distance: must be > 0"),
])
def test_sorb_config_errors_name_the_fix(overrides, message):
    with pytest.raises(ConfigError, match=message):
        build(compose(overrides))


def test_a_sorb_run_reproduces_from_its_trace(tmp_path):
    from ink.record import record
    from replay.reproduce import reproduce

    path = tmp_path / "t.mcap"
    record(compose([*SORB, "env.layout=four_rooms", "seed=2", "planner.explore_samples=500", "planner.nodes=200"]), path)
    report = reproduce(path)
    assert report.identical and report.old == report.new > 100, report.text()
