"""SoRB, Search on the Replay Buffer (Eysenbach, Salakhutdinov & Levine 2019): the non-InK
state-graph baseline, ``planner=sorb``, on the point envs with the same pretrained low level.

1. Training (phase 1, every env step counted: the first goal's "from scratch" samples include it):
   explore with the low level toward random targets at most ``explore_reach`` cells away until
   ``explore_samples`` env steps; every visited state enters the replay buffer. These subgoals are
   recorded with ``strategy="explore"``, as ``planner=fullgraph``'s are.
2. The graph (no env step): ``nodes`` states drawn from the buffer; an edge i -> j weighted by the
   low level's critic distance (:mod:`ink.lowlevel.critic`) where it is at most ``max_distance``
   steps (SoRB's MaxDist); all-pairs shortest paths.
3. Each goal: the agent's state and the goal cell's centre are joined to the graph the same way; the
   states of the shortest path are waypoints, each executed by the run's executor toward its
   position (:meth:`ink.lowlevel.continuous.MonitoredExecutor.execute_to`); after each waypoint the
   path is searched again from where the agent is. No path: the agent heads for the goal itself.

Where this differs from the reference (google-research/sorb): its critic is a distributional
ensemble trained in the maze with the policy, ours is the low level's SAC twin critic from its
obstacle-free training (the smaller of the two), which sees only the relative target: it knows no
walls, so edges are kept short (``max_distance`` below one wall's thickness in steps) and walls are
avoided only because the buffer's states lie in free space; the buffer comes from exploring with
the trained policy, not from its training; the path is searched again at every waypoint, not every
step. SoRB keeps no knowledge map: the trace has no ``/knowledge/update`` records.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.sparse.csgraph import shortest_path

from ink.config import SorbConf
from ink.core.grid import Cell
from ink.loop.agent import Emit, GoalResult, discard, episode, subgoal_message
from ink.loop.outcome import Outcome
from ink.lowlevel.critic import Critic
from ink.lowlevel.monitor import Event, Execution
from ink.planners.base import Decision


@dataclass
class Graph:
    """Waypoint states of the replay buffer and their shortest-path distances (critic steps)."""

    raw: np.ndarray  # [n, d] env observations of the nodes
    positions: np.ndarray  # [n, 2]
    weights: np.ndarray  # [n, n] edge weights (critic steps; inf: no edge)
    dist: np.ndarray  # [n, n] shortest path lengths (inf: no path)
    pred: np.ndarray  # [n, n] predecessor matrix of scipy's shortest_path (for path recovery)

    def update(self) -> None:
        """All-pairs shortest paths of the current edges."""
        dense = np.where(np.isinf(self.weights), 0.0, self.weights)  # csgraph: 0 = no edge
        self.dist, self.pred = shortest_path(dense, method="D", directed=True, return_predecessors=True)


def within(critic: Critic, raw: np.ndarray, targets: np.ndarray, max_distance: float) -> np.ndarray:
    """Critic steps from the state ``raw`` to each position of ``targets`` (``[n, 2]``) where at most
    ``max_distance`` (SoRB's MaxDist), else inf."""
    d = critic.steps(critic.observe(raw, targets))
    return np.where(d <= max_distance, d, np.inf)


def edges(critic: Critic, raw: np.ndarray, positions: np.ndarray, max_distance: float) -> np.ndarray:
    """``[n, n]`` critic steps from node i to node j where at most ``max_distance``, else inf."""
    w = np.stack([within(critic, r, positions, max_distance) for r in raw])
    np.fill_diagonal(w, 0.0)
    return w


def build_graph(critic: Critic, raw: np.ndarray, positions: np.ndarray, max_distance: float) -> Graph:
    n = len(raw)
    graph = Graph(raw, positions, edges(critic, raw, positions, max_distance), np.empty((n, n)), np.empty((n, n), int))
    graph.update()
    return graph


def to_goal(graph: Graph, critic: Critic, goal: np.ndarray, max_distance: float) -> np.ndarray:
    """Critic steps from every node to the position ``goal`` where at most ``max_distance``, else inf."""
    obs = np.stack([critic.observe(r, goal[None])[0] for r in graph.raw])
    d = critic.steps(obs)
    return np.where(d <= max_distance, d, np.inf)


def plan(graph: Graph, critic: Critic, raw: np.ndarray, goal: np.ndarray, max_distance: float,
         avoid: np.ndarray | None = None, from_nodes: np.ndarray | None = None) -> tuple[list[int], float]:
    """Node indices of the shortest path from the state ``raw`` to the position ``goal`` through the
    graph (``[]``: the goal directly), and its length in critic steps (inf: no path); nodes where
    ``avoid`` is true are not taken as the first waypoint; ``from_nodes``: :func:`to_goal`, if known."""
    to_nodes = within(critic, raw, graph.positions, max_distance)
    if avoid is not None:
        to_nodes[avoid] = np.inf
    if from_nodes is None:
        from_nodes = to_goal(graph, critic, goal, max_distance)
    direct = float(within(critic, raw, goal[None], max_distance)[0])
    total = to_nodes[:, None] + graph.dist + from_nodes[None, :]
    i, j = np.unravel_index(int(np.argmin(total)), total.shape)
    best = float(total[i, j])
    if direct <= best:
        return [], direct
    if not np.isfinite(best):
        return [], np.inf
    path = [int(j)]
    while path[-1] != i:
        path.append(int(graph.pred[i, path[-1]]))
    return path[::-1], best


class SorbAgent:
    """Runs goals like :class:`ink.loop.agent.Agent`, with SoRB in place of the cell loop."""

    name = "sorb"

    def __init__(self, env: Any, lowlevel: Any, checkpoint: Any, conf: SorbConf, seed: int,
                 emit: Emit = discard, step_cap: int | None = None) -> None:
        if not hasattr(lowlevel, "execute_to"):
            raise ValueError("planner=sorb needs a monitored continuous low level")
        self.env, self.lowlevel, self.emit = env, lowlevel, emit
        self.critic = Critic(checkpoint)
        self.conf = conf
        self.rng = np.random.default_rng(seed)
        h, w = env.grid_shape
        self.step_cap = step_cap if step_cap is not None else 10 * h * w
        self.graph: Graph | None = None
        self.t = 0

    # -- phase 1 and 2 --------------------------------------------------------------------------
    def _explore(self, obs: np.ndarray, goal_index: int) -> tuple[np.ndarray, int, int]:
        """Fill the replay buffer and build the graph; returns (obs, decisions, samples)."""
        env, ab = self.env, self.env.abstraction
        buffer: list[np.ndarray] = [env.position(obs)]
        decisions = samples = 0
        reach = float(self.conf.explore_reach) * ab.cell_size
        tried: list[np.ndarray] = []  # the targets aimed at: novelty counts them as seen, so a
        #                              target in a wall is not aimed at again and again
        while samples < int(self.conf.explore_samples):
            target = self._novel_target(env.position(obs), np.asarray(buffer + tried), reach)
            tried.append(target)
            cell, here = ab.cell_of(target), env.cell_of(obs)
            obs, ex = self.lowlevel.execute_to(env, obs, target, cell)
            buffer += [np.asarray(p, dtype=np.float64) for p in ex.positions]
            self._record(goal_index, decisions, here, cell, ex, 0.0, Decision(cell, None, None, 0, strategy="explore"))
            decisions += 1
            samples += ex.samples
            if any(e.kind == Event.FAILED for e in ex.events):
                break
        positions = np.stack(buffer)
        pick = np.sort(self.rng.choice(len(positions), size=min(int(self.conf.nodes), len(positions)), replace=False))
        t0 = time.perf_counter()
        nodes = positions[pick]
        self.graph = build_graph(self.critic, self._at_rest(nodes, len(obs)), nodes, float(self.conf.max_distance))
        self.graph_seconds = time.perf_counter() - t0
        return obs, decisions, samples

    def _novel_target(self, pos: np.ndarray, seen: np.ndarray, reach: float, candidates: int = 8) -> np.ndarray:
        """Of a few random targets within ``reach``, the one farthest from every state seen so far
        (count-free novelty: the buffer spreads over the maze instead of a random walk's ball)."""
        angle = self.rng.uniform(0, 2 * np.pi, candidates)
        r = reach * np.sqrt(self.rng.uniform(size=candidates))
        targets = pos + np.stack([r * np.cos(angle), r * np.sin(angle)], axis=1)
        gap = np.min(np.linalg.norm(targets[:, None, :] - seen[None, :, :], axis=2), axis=1)
        return targets[int(np.argmax(gap))]

    def _failed_from(self, pos: np.ndarray, failed: list[tuple[np.ndarray, int]]) -> np.ndarray | None:
        """The nodes this goal failed to reach from within half a cell of ``pos``."""
        if not failed:
            return None
        near = 0.5 * self.env.abstraction.cell_size
        avoid = np.zeros(len(self.graph.positions), dtype=bool)
        for p, j in failed:
            if float(np.linalg.norm(p - pos)) <= near:
                avoid[j] = True
        return avoid

    def _prune(self, pos: np.ndarray, j: int) -> None:
        """Graph cleanup after a failed waypoint (as SGM does; ``prune_failed``): the edges into node
        ``j`` from the nodes within reach of where the attempt started are dropped."""
        g = self.graph
        g.weights[np.isfinite(within(self.critic, pos, g.positions, float(self.conf.max_distance))), j] = np.inf
        g.update()

    @staticmethod
    def _at_rest(positions: np.ndarray, dim: int) -> np.ndarray:
        """Env observations of the agent standing at ``positions`` (any further state zero: at rest)."""
        return np.concatenate([positions, np.zeros((len(positions), dim - 2))], axis=1)

    def _record(self, goal_index: int, index: int, from_cell: Cell, cell: Cell, ex: Execution, seconds: float,
                decision: Decision) -> None:
        self.emit(subgoal_message(self.t, goal_index, index, from_cell, decision, self.name, seconds, None, ex))
        self.t += max(ex.samples, 1)

    # -- a goal -----------------------------------------------------------------------------------
    def run_goal(self, obs: np.ndarray, goal: Cell, goal_index: int = 0) -> tuple[np.ndarray, GoalResult]:
        env, ab = self.env, self.env.abstraction
        start = env.cell_of(obs)
        planning, path = 0.0, [start]
        target = np.asarray(ab.center(goal), dtype=np.float64)
        radius = self.lowlevel.radius * ab.cell_size
        max_distance = float(self.conf.max_distance)
        with episode(self.emit, lambda: self.t, start, goal, goal_index, env.grid_shape) as ep:
            if self.graph is None:
                obs, ep.steps, ep.samples = self._explore(obs, goal_index)
                planning += self.graph_seconds
            waypoints = 0
            finish = to_goal(self.graph, self.critic, target, max_distance)  # the same all goal long
            failed: list[tuple[np.ndarray, int]] = []  # (where the agent was, the node it failed to reach)
            while True:
                if float(np.linalg.norm(env.position(obs) - target)) <= radius:
                    ep.outcome = Outcome.REACHED
                    break
                if waypoints >= self.step_cap:
                    ep.outcome, ep.message = Outcome.STEP_CAP, f"{self.step_cap} waypoints without reaching the goal"
                    break
                t0 = time.perf_counter()
                here, start_pos = env.cell_of(obs), env.position(obs)
                nodes, cost = plan(self.graph, self.critic, obs, target, max_distance,
                                   self._failed_from(start_pos, failed), finish)
                seconds = time.perf_counter() - t0
                planning += seconds
                if not np.isfinite(cost):
                    ep.outcome, ep.message = Outcome.NO_PATH, ("the replay buffer's graph does not join the agent to the goal "
                                                         "(more exploration: planner.explore_samples)")
                    break
                waypoints += 1
                waypoint = self.graph.positions[nodes[0]] if nodes else target
                cell = ab.cell_of(waypoint)
                obs, ex = self.lowlevel.execute_to(env, obs, waypoint, cell)
                if nodes and not ex.reached and self.conf.prune_failed:
                    failed.append((start_pos, nodes[0]))
                    self._prune(start_pos, nodes[0])
                self._record(goal_index, ep.steps, here, cell, ex, seconds,
                             Decision(cell, None, float(cost), len(self.graph.positions)))
                ep.steps += 1
                ep.samples += ex.samples
                path.append(ex.cell)
                if any(e.kind == Event.FAILED for e in ex.events):
                    ep.outcome, ep.message = Outcome.FAILED, f"the low level cannot go on at {ex.cell} (monitor: failed)"
                    break
        return obs, GoalResult(start, goal, ep.outcome, ep.steps, ep.samples, ep.seconds, planning, path)
