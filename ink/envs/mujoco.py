"""gymnasium-robotics PointMaze (v3) and AntMaze (v5) built from InK layouts.

The layout becomes the env's ``maze_map`` (with an outer wall). InK chooses start and goal cells
(``reset(options={"start", "goal"})``) instead of the env's random reset, and drives subgoals itself,
so the env's own goal is irrelevant (``continuing_task=True``, ``reset_target=False``; its stale
``desired_goal`` is never read). Observations are flat: ``[x, y, *rest]`` with ``rest`` the velocity
(point) or the ant's torso height, orientation, joint angles and velocities.
``info["collision"]`` is the knowledge cell of a wall block the agent touches (MuJoCo contacts).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from ink.core.grid import Cell
from ink.envs.abstraction import Abstraction
from ink.envs.layouts import Layout, quiet_gymnasium_robotics


quiet_gymnasium_robotics()


def torso_up_z(quaternion: np.ndarray) -> np.ndarray:
    """The z of the up axis of a body with orientation ``quaternion`` (MuJoCo's w, x, y, z; any
    leading shape): 1 upright, 0 on its side, -1 upside down."""
    q = np.asarray(quaternion, dtype=np.float64)
    return 1.0 - 2.0 * (q[..., 1] ** 2 + q[..., 2] ** 2)


def touched_block(data: Any, block_cell: dict[int, Cell]) -> Cell | None:
    """The knowledge cell of a wall block the body touches now (MuJoCo's contacts), or None."""
    collision = None
    for k in range(data.ncon):
        c = data.contact[k]
        for gid in (int(c.geom1), int(c.geom2)):
            if gid in block_cell:
                collision = block_cell[gid]
    return collision


def ant_flipped(obs: np.ndarray, height: float = 0.3, up: float = 0.0) -> bool:
    """An ant (AntMaze's or OGBench's observation layout) cannot walk on: its torso below ``height``
    or its up axis's z below ``up`` (past lying on its side)."""
    return bool(obs[2] < height or torso_up_z(np.asarray(obs[3:7], dtype=np.float64)) < up)


def ant_extras(obs: np.ndarray) -> dict:
    """What a trace records of an ant beside its position (the layout of AntMaze's and OGBench's observations)."""
    return {"orientation": [float(v) for v in obs[3:7]], "joints": [float(v) for v in obs[7:15]]}


class FlatMaze(gym.Env):
    """A maze env whose observation starts with the body's world position (InK's maze protocol:
    ``cell_of``, ``position``, ``controller_obs``; ``abstraction`` is the subclass's)."""

    abstraction: Abstraction
    layout: Layout
    model: Any

    def _maze_cell(self, i: int, j: int) -> Cell:
        """The layout cell (x, y) of the maze_map's row ``i``, column ``j`` (as the env's blocks are named)."""
        raise NotImplementedError

    def _blocks(self) -> dict[int, Cell]:
        """MuJoCo geom id -> knowledge cell, for the maze's wall blocks inside the layout (named block_<row>_<col>)."""
        out = {}
        h, w = self.layout.shape
        r = self.abstraction.resolution
        for gid in range(self.model.ngeom):
            name = mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, gid) or ""
            if name.startswith("block_"):
                x, y = self._maze_cell(*(int(v) for v in name.split("_")[1:3]))
                if 0 <= x < w and 0 <= y < h:
                    out[gid] = self.abstraction.cell_of(self.abstraction.center((x * r, y * r)))
        return out

    def cell_of(self, obs: np.ndarray) -> Cell:
        return self.abstraction.cell_of(obs[:2])

    def position(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(obs[:2], dtype=np.float64)

    def controller_obs(self, obs: np.ndarray) -> np.ndarray:
        return obs


class MuJoCoMaze(FlatMaze):
    """One maze env for every body, subclassed per body as gymnasium-robotics' ``MazeEnv`` is
    (:class:`PointMaze`, :class:`AntMaze`): the maze owns its cell <-> position maps and contacts;
    a body says how its env is made and what its observation holds."""

    metadata = {"render_modes": []}

    def __init__(self, layout: Layout, resolution: int = 1, seed: int | None = None) -> None:
        self.layout = layout
        maze_map = layout.maze_map(border=True)
        self.inner = self._make(maze_map)
        maze = self.inner.maze
        scale = float(maze.maze_size_scaling)
        self.rows_total = len(maze_map)
        origin = (scale - maze.x_map_center, maze.y_map_center - (self.rows_total - 1) * scale)
        self.abstraction = Abstraction(layout.shape, scale, origin, resolution)
        self.grid_shape = self.abstraction.grid_shape
        self.action_space = self.inner.action_space
        sample = self._flat(self.inner.observation_space.sample())
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=sample.shape, dtype=np.float64)
        self.model, self.data = self._mj()
        self._block_cell = self._blocks()
        self._seed = seed

    # -- what a body defines ---------------------------------------------------------------------
    def _make(self, maze_map: list[list[int]]) -> Any:
        """The gymnasium-robotics env of this body on ``maze_map``."""
        raise NotImplementedError

    def _body(self) -> Any:
        """The MuJoCo env of the body inside it (its model and data)."""
        raise NotImplementedError

    def _rest(self, observation: np.ndarray) -> np.ndarray:
        """What follows the position in InK's flat observation."""
        raise NotImplementedError

    def _mj(self) -> tuple[Any, Any]:
        body = self._body()
        return body.model, body.data

    def _maze_cell(self, i: int, j: int) -> Cell:
        """The layout cell of gymnasium-robotics' maze_map row ``i``, column ``j`` (rows top first)."""
        return (j - 1, self.rows_total - 2 - i)

    def _flat(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return np.concatenate([obs["achieved_goal"], self._rest(obs["observation"])]).astype(np.float64)

    def _gym_cell(self, cell: Cell) -> np.ndarray:
        r = self.abstraction.resolution
        x, y = cell[0] // r, cell[1] // r
        return np.array([self.rows_total - 2 - y, x + 1])

    # -- what the InK loop reads ---------------------------------------------------------------
    def state_extras(self, obs: np.ndarray) -> dict:
        """What the trace records of the body beside its position (nothing, for the point)."""
        return {}

    def velocity(self, obs: np.ndarray) -> np.ndarray:
        """The planar velocity."""
        raise NotImplementedError

    def failed(self, obs: np.ndarray) -> bool:
        """The low level cannot go on (the point never fails)."""
        return False

    # -- gymnasium API ---------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = options or {}
        free = self.layout.free_cells()
        r = self.abstraction.resolution
        start = tuple(options.get("start", (free[0][0] * r, free[0][1] * r)))
        goal = tuple(options.get("goal", (free[-1][0] * r, free[-1][1] * r)))
        self.layout.check((start[0] // r, start[1] // r), (goal[0] // r, goal[1] // r))
        obs, info = self.inner.reset(seed=seed if seed is not None else self._seed,
                                     options={"reset_cell": self._gym_cell(start), "goal_cell": self._gym_cell(goal)})
        self._seed = None
        flat = self._flat(obs)
        return flat, {"cell": self.cell_of(flat)}

    def step(self, action: np.ndarray):
        obs, reward, terminated, truncated, info = self.inner.step(np.asarray(action, dtype=np.float32))
        flat = self._flat(obs)
        return flat, float(reward), False, False, {"cell": self.cell_of(flat), "collision": touched_block(self.data, self._block_cell)}

    def close(self) -> None:
        self.inner.close()


class PointMaze(MuJoCoMaze):
    """PointMaze v3: InK's observation is the position and the velocity."""

    def _make(self, maze_map: list[list[int]]) -> Any:
        from gymnasium_robotics.envs.maze.point_maze import PointMazeEnv

        return PointMazeEnv(maze_map=maze_map, continuing_task=True, reset_target=False)

    def _body(self) -> Any:
        return self.inner.point_env

    def _rest(self, observation: np.ndarray) -> np.ndarray:
        return observation[2:]

    def velocity(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(obs[2:4], dtype=np.float64)

    def goal_observation(self, obs: np.ndarray, target: np.ndarray) -> dict[str, np.ndarray]:
        """gymnasium-robotics' dict observation toward ``target`` (a model trained on PointMaze takes it)."""
        return {"observation": np.asarray(obs[:4]), "achieved_goal": np.asarray(obs[:2]), "desired_goal": np.asarray(target)}


class AntMaze(MuJoCoMaze):
    """AntMaze v5: InK's observation is the position, the torso's height and orientation, the 8
    joint angles and the 14 velocities (contact forces dropped). The ant has failed when its torso
    is below ``flip_height`` or its up axis's z below ``flip_up`` (past lying on its side): it
    cannot walk on."""

    flip_height = 0.3
    flip_up = 0.0

    def _make(self, maze_map: list[list[int]]) -> Any:
        from gymnasium_robotics.envs.maze.ant_maze_v5 import AntMazeEnv

        return AntMazeEnv(maze_map=maze_map, continuing_task=True, reset_target=False)

    def _body(self) -> Any:
        return self.inner.ant_env

    def _rest(self, observation: np.ndarray) -> np.ndarray:
        return observation[:27]

    def goal_observation(self, obs: np.ndarray, target: np.ndarray) -> dict[str, np.ndarray]:
        """gymnasium-robotics' dict observation toward ``target`` (a model trained on AntMaze takes it)."""
        return {"observation": np.asarray(obs[2:29]), "achieved_goal": np.asarray(obs[:2]), "desired_goal": np.asarray(target)}

    def state_extras(self, obs: np.ndarray) -> dict:
        return ant_extras(obs)

    def velocity(self, obs: np.ndarray) -> np.ndarray:
        """The torso's planar velocity."""
        return np.asarray(obs[15:17], dtype=np.float64)

    def failed(self, obs: np.ndarray) -> bool:
        """The ant flipped: it cannot walk on."""
        return self.flipped(obs)

    @staticmethod
    def up_z(obs: np.ndarray) -> float:
        """The z component of the ant torso's up axis (1 upright, 0 on its side, -1 on its back)."""
        return float(torso_up_z(np.asarray(obs[3:7], dtype=np.float64)))

    def flipped(self, obs: np.ndarray) -> bool:
        """The ant's torso is too low or upside down."""
        return ant_flipped(obs, self.flip_height, self.flip_up)


#: the maze env of each ``env=`` option and of each body (``"point"``, ``"ant"``)
MAZES: dict[str, type[MuJoCoMaze]] = {"pointmaze": PointMaze, "antmaze": AntMaze, "point": PointMaze, "ant": AntMaze}
