"""BWTS's strategic rollouts, simulated for all strategies x all worlds at once (numpy).

A strategy = a primary target (the goal, or one of the 4 border midpoints and then the goal) x a
sweep rule. The rule decides what the agent does with the knowledge it gathers by bumping:

* ``"left"``: prefer vertical moves toward the target; when every move toward the target is a
  known wall, sweep along the wall, first to the left along a horizontal wall (up along a
  vertical one), turning back at the border or at a known wall, and try the blocked direction
  again at every cell;
* ``"right"``: prefer horizontal moves; sweep right along a horizontal wall (down along a vertical one).

Each strategy starts with no knowledge of its own and learns walls by bumping, so its cost in a
world depends only on (strategy, start cell, world): :class:`RolloutTable` computes the costs of
every strategy in every world from a cell once, lazily, and BWTS evaluates a node (v, W) as
``min over strategies of the mean over W`` with one fancy-indexing call.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ink.config import ROLLOUT_SWEEPS, ROLLOUT_TARGETS
from ink.core.belief import BeliefSet
from ink.core.grid import DELTAS, Cell
from ink.planners.compiled import compiled, not_built

SWEEPS, TARGETS = ROLLOUT_SWEEPS, ROLLOUT_TARGETS  # the names a config may give (checked by BWTSConf)
# direction indices into DELTAS: 0 up, 1 right, 2 down, 3 left


def strategy_names(targets: Sequence[str] = TARGETS, sweeps: Sequence[str] = SWEEPS) -> list[str]:
    """Names of the strategies in the order ``simulate`` returns them: ``target/sweep``."""
    return [f"{t}/{s}" for t in targets for s in sweeps]


def _targets(shape: tuple[int, int], goal: Cell, names: Sequence[str]) -> np.ndarray:
    h, w = shape
    where = {"goal": goal, "left_mid": (0, h // 2), "right_mid": (w - 1, h // 2), "bottom_mid": (w // 2, 0),
             "top_mid": (w // 2, h - 1)}
    unknown = [n for n in names if n not in where]
    if unknown:
        raise ValueError(f"unknown rollout targets {unknown}; choose from {list(where)}")
    return np.array([where[n] for n in names], dtype=np.int64)


def step_cap(shape: tuple[int, int]) -> int:
    """The steps a strategy may take before it is charged them as failed: 2 x cells."""
    return 2 * shape[0] * shape[1]


def simulate(walls: np.ndarray, start: Cell, goal: Cell, max_steps: int | None = None,
             record: bool = False, targets: Sequence[str] = TARGETS,
             sweeps: Sequence[str] = SWEEPS, backend: str = "auto") -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Cost (moves + bumps) of every strategy in every world from ``start``: ``float[S, n]`` for the
    ``S = len(targets) x len(sweeps)`` strategies (10 by default), in ``strategy_names`` order.

    With ``record``, also the actions taken, ``int8[10, n, max_steps]`` (-1 once at the goal),
    which is how the BWTS planner executes a strategy: its next action depends only on what it
    has observed, so every world still consistent with the observations agrees on it.

    A strategy that has not reached the goal after ``max_steps`` (default 2 x cells), or that walks
    ``2 (H + W)`` steps without learning a wall (it is circling on what it knows), is charged
    ``max_steps``; BWTS only ever uses the minimum over strategies, so such a failure just loses.

    ``backend``: ``"auto"`` (the compiled rollouts, ``_rollouts.c``, where the install built them),
    ``"c"`` or ``"numpy"`` (this module's vectorised version, the reference).
    """
    if backend not in ("auto", "c", "numpy"):
        raise ValueError(f"rollout backend must be auto, c or numpy, got {backend!r}")
    module = compiled("_rollouts") if backend != "numpy" else None
    if backend == "c" and module is None:
        raise not_built("rollouts")
    if module is not None:
        return _simulate_c(module, walls, start, goal, max_steps, record, targets, sweeps)
    return _simulate_numpy(walls, start, goal, max_steps, record, targets, sweeps)


def _check_rules(targets: Sequence[str], sweeps: Sequence[str]) -> None:
    bad = [sw for sw in sweeps if sw not in SWEEPS]
    if bad or not sweeps or not targets:
        raise ValueError(f"rollout sweeps must be a non-empty subset of {SWEEPS} (got {list(sweeps)}), targets non-empty")


def _simulate_c(module, walls: np.ndarray, start: Cell, goal: Cell, max_steps: int | None, record: bool,
                targets: Sequence[str], sweeps: Sequence[str]):
    n, h, w = walls.shape
    max_steps = max_steps or step_cap((h, w))
    _check_rules(targets, sweeps)
    padded = np.ascontiguousarray(np.pad(walls, ((0, 0), (1, 1), (1, 1)), constant_values=True), dtype=np.uint8)
    where = np.ascontiguousarray(_targets((h, w), goal, targets), dtype=np.int64)
    heads = np.ascontiguousarray([t == "goal" for t in targets], dtype=np.uint8)
    codes = np.ascontiguousarray([SWEEPS.index(sw) for sw in sweeps], dtype=np.int64)
    cost, acts = module.simulate(padded, h, w, int(start[0]), int(start[1]), int(goal[0]), int(goal[1]), where, heads,
                                 codes, int(max_steps), bool(record))
    n_s = len(targets) * len(sweeps)
    cost = np.frombuffer(cost, dtype=np.float64).reshape(n_s, n).copy()
    if record:
        return cost, np.frombuffer(acts, dtype=np.int8).reshape(n_s, n, max_steps).copy()
    return cost


def _simulate_numpy(walls: np.ndarray, start: Cell, goal: Cell, max_steps: int | None, record: bool,
                    targets: Sequence[str], sweeps: Sequence[str]):
    """The reference the compiled rollouts are tested against, kept as one piece that mirrors
    ``_rollouts.c`` step for step (``tests/test_compiled.py``, ``tests/test_bwts.py``)."""
    n, h, w = walls.shape
    max_steps = max_steps or step_cap((h, w))
    _check_rules(targets, sweeps)
    n_sw = len(sweeps)
    n_s = len(targets) * n_sw
    B = n_s * n
    # cells are indexed in a grid padded with a wall border, so "off the grid" is just "a wall"
    W2 = w + 2
    padded = np.pad(walls, ((0, 0), (1, 1), (1, 1)), constant_values=True).reshape(n, -1)
    offset = np.array([W2, 1, -W2, -1], dtype=np.int64)  # up, right, down, left
    world = np.tile(np.arange(n), n_s)
    strat = np.repeat(np.arange(n_s), n)
    target_of = _targets((h, w), goal, targets)[strat // n_sw]
    sweep = np.array([SWEEPS.index(sw) for sw in sweeps])[strat % n_sw]  # 0 "left", 1 "right"
    x = np.full(B, start[0], dtype=np.int64)
    y = np.full(B, start[1], dtype=np.int64)
    phase = (np.array([t == "goal" for t in targets])[strat // n_sw]).astype(np.int64)  # 1 = heading for the goal
    known = np.broadcast_to(np.pad(np.zeros((h, w), dtype=bool), 1, constant_values=True).reshape(-1),
                            (B, (h + 2) * W2)).copy()
    cost = np.zeros(B, dtype=np.float64)
    sweeping = np.zeros(B, dtype=bool)
    primary = np.zeros(B, dtype=np.int64)
    sdir = np.zeros(B, dtype=np.int64)
    active = np.arange(B)
    gx, gy = goal
    dxs, dys = DELTAS[:, 0], DELTAS[:, 1]

    def blocked(bi: np.ndarray, d: np.ndarray) -> np.ndarray:
        return known[bi, (y[bi] + 1) * W2 + x[bi] + 1 + offset[d]]

    actions = np.full((B, max_steps), -1, dtype=np.int8) if record else None
    quiet = np.zeros(B, dtype=np.int64)  # steps since the last wall was learned
    patience = 2 * (h + w)
    looping = np.zeros(B, dtype=bool)
    for t in range(max_steps):
        at_goal = (x[active] == gx) & (y[active] == gy)
        stuck = quiet[active] > patience
        looping[active[stuck]] = True
        active = active[~at_goal & ~stuck]
        if not len(active):
            break
        a = active
        reached_mid = (phase[a] == 0) & (x[a] == target_of[a, 0]) & (y[a] == target_of[a, 1])
        phase[a[reached_mid]] = 1  # at its border midpoint: now head for the goal
        tx = np.where(phase[a] == 1, gx, target_of[a, 0])
        ty = np.where(phase[a] == 1, gy, target_of[a, 1])
        vdir = np.where(ty > y[a], 0, 2)  # up / down
        hdir = np.where(tx > x[a], 1, 3)  # right / left
        has_v, has_h = ty != y[a], tx != x[a]
        first = np.where(sweep[a] == 0, vdir, hdir)
        second = np.where(sweep[a] == 0, hdir, vdir)
        has_first = np.where(sweep[a] == 0, has_v, has_h)
        has_second = np.where(sweep[a] == 0, has_h, has_v)
        # greedy choice among the moves toward the target that are not known walls
        ok_first = has_first & ~blocked(a, first)
        ok_second = has_second & ~blocked(a, second)
        move = np.where(ok_first, first, second)
        greedy = ok_first | ok_second
        # sweeping: keep trying the blocked primary direction, else walk along the wall
        sw = sweeping[a]
        start_sweep = ~greedy & ~sw
        if start_sweep.any():
            s_idx = a[start_sweep]
            p = np.where(has_first[start_sweep], first[start_sweep], second[start_sweep])
            primary[s_idx] = p
            vertical_p = (p == 0) | (p == 2)
            # "left": left along a horizontal wall, up along a vertical; "right": right / down
            sdir[s_idx] = np.where(vertical_p, np.where(sweep[s_idx] == 0, 3, 1), np.where(sweep[s_idx] == 0, 0, 2))
            sweeping[s_idx] = True
        sw = sweeping[a]
        if sw.any():
            s_idx = a[sw]
            p_free = ~blocked(s_idx, primary[s_idx])
            along_blocked = blocked(s_idx, sdir[s_idx])
            flip = ~p_free & along_blocked
            sdir[s_idx[flip]] = (sdir[s_idx[flip]] + 2) % 4
            move_sw = np.where(p_free, primary[s_idx], sdir[s_idx])
            move[sw] = move_sw
        if actions is not None:
            actions[a, t] = move
        nx, ny = x[a] + dxs[move], y[a] + dys[move]
        cell = (ny + 1) * W2 + nx + 1
        hit = padded[world[a], cell]
        cost[a] += 1
        fresh = hit & ~known[a, cell]
        quiet[a] += 1
        quiet[a[fresh]] = 0
        known[a[hit], cell[hit]] = True
        moved = ~hit
        x[a[moved]], y[a[moved]] = nx[moved], ny[moved]
        # a sweeping agent that moves along its primary direction has passed the wall
        done_sweep = sw & moved & (move == primary[a])
        sweeping[a[done_sweep]] = False
    cost[active] = max_steps
    cost[looping] = max_steps
    if actions is not None:
        return cost.reshape(n_s, n), actions.reshape(n_s, n, max_steps)
    return cost.reshape(n_s, n)


class RolloutTable:
    """Lazy cache of ``simulate`` per start cell for one (belief set, goal)."""

    def __init__(self, belief: BeliefSet, goal: Cell, targets: Sequence[str] = TARGETS,
                 sweeps: Sequence[str] = SWEEPS) -> None:
        self.belief, self.goal = belief, goal
        self.targets, self.sweeps = tuple(targets), tuple(sweeps)
        self.h, self.w = belief.shape
        self.max_steps = step_cap(belief.shape)  # simulate's charge for a strategy that does not get there
        self.table: dict[int, np.ndarray] = {}
        self._actions: dict[int, np.ndarray] = {}
        self.simulated = 0

    def costs(self, cell: int) -> np.ndarray:
        """``float[S, n]`` strategy x world costs from flat cell index ``cell``."""
        got = self.table.get(cell)
        if got is None:
            got = simulate(self.belief.walls, (cell % self.w, cell // self.w), self.goal,
                           targets=self.targets, sweeps=self.sweeps)
            self.table[cell] = got
            self.simulated += 1
        return got

    def value(self, cell: int, idx: np.ndarray) -> float:
        """Eq. 4: min over strategies of the mean cost over the worlds ``idx`` (weighted by the
        belief set's prior weights when it has them)."""
        return float(self.belief.mean(self.costs(cell)[:, idx], idx).min())

    def best(self, cell: int, idx: np.ndarray) -> int:
        """The strategy attaining :meth:`value`."""
        return int(self.belief.mean(self.costs(cell)[:, idx], idx).argmin())

    def actions(self, cell: int, strategy: int) -> np.ndarray:
        """``int8[n, T]``: the actions of one strategy from ``cell`` in every world."""
        acts = self._actions.get(cell)
        if acts is None:
            _, acts = simulate(self.belief.walls, (cell % self.w, cell // self.w), self.goal, record=True,
                               targets=self.targets, sweeps=self.sweeps)
            self._actions[cell] = acts
        return acts[strategy]
