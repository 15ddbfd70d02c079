"""Continuous low level: drive a controller toward a subgoal cell's centre under the monitor.

The execution ends when the agent is within ``radius`` (in knowledge-map cells) of the centre
(``reached``), or the monitor fires: contact with a wall not yet known to be one (``bump`` at the
wall's cell, from the env's ``info["collision"]``: the point env's geometry or MuJoCo contacts), no progress for
``stall_steps`` steps (``stalled``), ``budget`` steps (``timeout``), or the agent can no longer
move (``failed``: the env's ``failed(obs)``, e.g. the ant flipped over), which ends the goal as failed.

A controller with a ``recovery`` (:class:`Recovery`: the ant's righting policy) is not failed when
its body tips: the monitor records ``fell`` (the cell, and the execution step ``at``), hands the body
to the recovery, records ``righted`` when it stands again and hands it back to the controller toward
the same target; the execution fails only when the recovery's ``limit`` steps pass first. Steps of
recovery are ordinary steps (samples, states, cells passed); contact during them is not a bump.
"""

from __future__ import annotations

from typing import Callable, Protocol

import numpy as np

from ink.core.grid import WALL, Cell, GridMap
from ink.envs import MazeEnv, judges_its_goal
from ink.lowlevel.monitor import Event, Execution, MonitorEvent


class Controller(Protocol):
    name: str
    trained_reach: float  # maze cells: the farthest target it is sent (planner.subgoals=line_of_sight)

    def start(self, obs: np.ndarray, target: np.ndarray) -> None:
        """A new execution toward the world position ``target`` begins (controllers with memory reset it)."""

    def act(self, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        """An action that moves the agent from ``obs`` toward the world position ``target``."""


class Recovery(Protocol):
    """Gets a fallen body back on its feet (the ant's :class:`ink.lowlevel.righting.Righting`): a
    controller may carry one as its ``recovery`` attribute, and the monitor hands it the body."""

    limit: int  # steps of recovery after which the execution fails
    hold: int  # steps of standing in a row that count as righted

    def tipped(self, obs: np.ndarray) -> bool:
        """The body has tipped past the point where the recovery takes it."""

    def standing(self, obs: np.ndarray) -> bool:
        """The body stands (this step)."""

    def start(self, obs: np.ndarray) -> None:
        """A recovery begins."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """An action toward standing."""


class ScriptedController:
    """Straight line to the target (point envs only; the explicit ``lowlevel=scripted`` option):
    ``gain (target - position) - damping velocity``, the velocity read by the env's ``velocity``."""

    name = "scripted"

    def __init__(self, gain: float = 1.0, damping: float = 0.0,
                 velocity: Callable[[np.ndarray], np.ndarray] | None = None, reach: float = np.inf) -> None:
        """``reach``: maze cells, the farthest subgoal it is sent to (``lowlevel.reach``)."""
        if damping and velocity is None:
            raise ValueError("a damped scripted controller needs the env's velocity(obs)")
        self.gain, self.damping, self.velocity = gain, damping, velocity
        self.trained_reach = float(reach)

    def start(self, obs: np.ndarray, target: np.ndarray) -> None:
        pass

    def act(self, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        a = self.gain * (target - np.asarray(obs[:2], dtype=np.float64))
        if self.damping:
            a = a - self.damping * self.velocity(obs)  # type: ignore[misc]
        return np.clip(a, -1.0, 1.0)


class MonitoredExecutor:
    """Executes one subgoal with a controller; the monitor's reports become the Execution's events.

    It knows the env only through the protocol (``abstraction``, ``position``, ``controller_obs``,
    ``state_extras``, ``failed``, ``info["collision"]``); body-specific behaviour (the ant's
    recovery) lives in the controller (:mod:`ink.lowlevel.recovery`), so its steps are monitored
    like any other.
    """

    def __init__(self, controller: Controller, radius: float, stall_steps: int, budget: int,
                 min_progress: float, handover: float = 0.0) -> None:
        """``radius``: cells from the centre at which a subgoal is reached; ``handover`` (cells, 0:
        off): a subgoal on the way to the goal is reached already this near, so the next one is
        handed over without the agent slowing down for this one (the goal keeps ``radius``)."""
        self.controller = controller
        self.name = controller.name
        self.radius, self.stall_steps, self.budget, self.min_progress = radius, stall_steps, budget, min_progress
        self.handover = handover
        self.recovery: Recovery | None = getattr(controller, "recovery", None)
        self.fallen_for: int | None = None  # steps the recovery has had the body (None: it stands), across executions
        self.held = 0  # steps the recovering body has stood in a row

    def execute(self, env: MazeEnv, obs: np.ndarray, subgoal: Cell, known: GridMap | None = None,
                final: bool = True, target: tuple[float, float] | None = None) -> tuple[np.ndarray, Execution]:
        """Drive toward ``subgoal`` (its centre, or the point ``target`` in it, knowledge-cell units);
        with the knowledge map ``known``, brushing a wall that is already known (the ant's legs along
        a corridor side) is not news and does not end the execution. ``final``: the subgoal is the
        goal (otherwise ``handover`` applies)."""
        ab = env.abstraction
        aim = ab.center(subgoal) if target is None else ab.point(target)
        early = not final and self.handover > 0
        own = final and judges_its_goal(env)
        if own:  # an env with a goal point of its own (OGBench's): it is the aim,
            aim = env.goal_point()  # and the env's own success test says when it is reached
        return self.execute_to(env, obs, aim, subgoal, known, early, in_cell=early or target is not None,
                               env_success=own)

    def execute_to(self, env: MazeEnv, obs: np.ndarray, target: np.ndarray, subgoal: Cell,
                   known: GridMap | None = None, early: bool = False,
                   in_cell: bool = False, env_success: bool = False) -> tuple[np.ndarray, Execution]:
        """Drive toward the world position ``target`` (``subgoal``: the cell its events name), e.g. a
        state waypoint of ``planner=sorb``; the same monitor as :meth:`execute`. ``early``: reached
        within ``handover`` cells rather than ``radius``; ``in_cell``: reached only inside ``subgoal``
        (a target off the cell's centre, or a hand-over radius, may reach past its edge);
        ``env_success``: reached when the env's step says ``info["goal_success"]`` (its own test)."""
        ab = env.abstraction
        target = np.asarray(target, dtype=np.float64)
        radius = (max(self.radius, self.handover) if early else self.radius) * ab.cell_size
        cobs = env.controller_obs(obs)
        self.controller.start(cobs, target)
        positions, extras, passed = [], [], []
        best = float(np.linalg.norm(env.position(obs) - target))
        since_progress = 0
        event = MonitorEvent(Event.TIMEOUT, subgoal)
        noted: list[MonitorEvent] = []  # a fall and its righting, in the order they happened
        for i in range(self.budget):
            righting = self.recovery is not None and self.fallen_for is not None
            action = self.recovery.act(cobs) if righting else self.controller.act(cobs, target)  # type: ignore[union-attr]
            obs, _, _, _, info = env.step(action)
            cobs = env.controller_obs(obs)
            pos = env.position(obs)
            positions.append(pos)
            extras.append(env.state_extras(obs))
            cell = ab.cell_of(pos)
            if not passed or passed[-1] != cell:
                passed.append(cell)
            if righting:  # the recovery has the body: no subgoal, bump or stall until it stands again
                if self._recovered(cobs):
                    noted.append(MonitorEvent(Event.RIGHTED, cell, i))
                    self.controller.start(cobs, target)  # the walker goes on from here
                    best, since_progress = float(np.linalg.norm(pos - target)), 0
                elif self.fallen_for >= self.recovery.limit:  # type: ignore[operator,union-attr]  # (still down)
                    self.fallen_for = None  # the run ends here: a later one starts from a fresh body
                    event = MonitorEvent(Event.FAILED, subgoal)  # it did not get up
                    break
                continue
            dist = float(np.linalg.norm(pos - target))
            if info.get("goal_success") if env_success else dist <= radius and (not in_cell or cell == subgoal):
                event = MonitorEvent(Event.REACHED, subgoal)
                break
            hit = info.get("collision")
            if hit is not None and (known is None or not known.in_bounds(tuple(hit)) or known[tuple(hit)] != WALL):
                event = MonitorEvent(Event.BUMP, tuple(hit))
                break
            if self.recovery is not None and self.recovery.tipped(cobs):
                noted.append(MonitorEvent(Event.FELL, cell, i))  # the recovery takes the body from the next step
                self.fallen_for, self.held = 0, 0
                self.recovery.start(cobs)
                continue
            if env.failed(obs):
                event = MonitorEvent(Event.FAILED, subgoal)  # e.g. the ant is on its back: it cannot go on
                break
            if dist < best - self.min_progress * ab.cell_size:
                best, since_progress = dist, 0
            else:
                since_progress += 1
                if since_progress >= self.stall_steps:
                    event = MonitorEvent(Event.STALLED, subgoal)
                    break
        end = ab.cell_of(env.position(obs))
        return obs, Execution(end, [*noted, event], positions, len(positions), passed, extras)

    def _recovered(self, obs: np.ndarray) -> bool:
        """One more step of recovery; True when the body has stood ``hold`` steps in a row (then it is the walker's)."""
        assert self.recovery is not None and self.fallen_for is not None
        self.fallen_for += 1
        self.held = self.held + 1 if self.recovery.standing(obs) else 0
        if self.held >= self.recovery.hold:
            self.fallen_for = None
            return True
        return False
