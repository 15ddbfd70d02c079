import numpy as np
import pytest

from ink.envs.layouts import LayoutError, load_layout, parse_layout, shipped_layouts
from ink.envs.pointenv import PointEnv


def test_shipped_layouts_load():
    assert set(shipped_layouts()) >= {"u", "four_rooms", "medium", "hard"}
    for name in shipped_layouts():
        layout = load_layout(name)
        free = layout.free_cells()
        layout.check(free[0], free[-1])


@pytest.mark.parametrize("text,message", [
    ("..#\n.\n", "line 2: the row has 1 cells but the first row \\(line 1\\) has 3"),
    ("###\n###\n", "no free cell"),
    ("..x\n...\n", "line 1, column 3: unknown character 'x'; use '#' or '1' for a wall, '.' or '0'"),
    ("# a comment\n\n# another\n...\n..?\n", "line 5, column 3"),  # the file's own line numbers
    ("# only comments\n", "has no rows"),
])
def test_malformed_layouts_are_rejected(text, message):
    with pytest.raises(LayoutError, match=message):
        parse_layout(text)


def test_one_format_for_grid_and_mazes(tmp_path):
    """The grid env's map_file reads the maze layouts (comments, '#'/'.', 1/0) through the same parser."""
    from ink.build import build
    from ink.compose import compose

    hard = load_layout("hard")
    run = build(compose(["env.map_file=ink/envs/layouts/hard.txt", "env.start=[0,0]", "env.goal=[10,10]"]))
    assert np.array_equal(run.env.walls, hard.walls)
    f = tmp_path / "ones.txt"
    f.write_text("# 1 = wall\n0 0 0\n0 1 0\n0 0 0\n")
    assert np.array_equal(load_layout(str(f)).walls, parse_layout("...\n.#.\n...\n").walls)


def test_binary_and_non_utf8_files_are_clear_errors(tmp_path):
    for data in (b"\x00\x01\x02MZ", "caf\u00e9\n".encode("latin-1")):
        f = tmp_path / "bad.txt"
        f.write_bytes(data)
        with pytest.raises(LayoutError, match="not a text layout file"):
            load_layout(str(f))


def test_start_goal_problems_are_named():
    layout = parse_layout("..#.\n..#.\n")
    with pytest.raises(LayoutError, match="in a wall"):
        layout.check((2, 0), (0, 0))
    with pytest.raises(LayoutError, match="unreachable"):
        layout.check((0, 0), (3, 1))
    with pytest.raises(LayoutError, match="outside"):
        layout.check((9, 0), (0, 0))
    with pytest.raises(LayoutError, match="no layout"):
        load_layout("no_such_layout")


def test_layout_file(tmp_path):
    f = tmp_path / "mine.txt"
    f.write_text("# my maze\n...\n.#.\n...\n")
    layout = load_layout(str(f))
    assert layout.name == "mine" and layout.walls.sum() == 1
    assert layout.maze_map()[2][2] == 1 and len(layout.maze_map()) == 5  # with the outer wall


def test_pointenv_never_enters_a_wall_and_reports_collisions():
    env = PointEnv(load_layout("four_rooms"), resize=2, noise=0.3, substeps=10)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    collisions = 0
    for _ in range(3000):
        obs, _, _, _, info = env.step(rng.uniform(-1, 1, 2))
        x, y = env.maze_cell(obs)
        assert not env.walls[y, x]
        assert (obs >= 0).all() and (obs < env.size).all()
        if info["collision"] is not None:
            cx, cy = info["collision"]
            collisions += 1
            inside = 0 <= cx < 11 and 0 <= cy < 11
            assert not inside or env.walls[cy, cx], "a collision is with a wall cell or the maze's edge"
    assert collisions > 0


def test_pointenv_step_follows_action_without_noise():
    env = PointEnv(parse_layout("....\n....\n"), resize=2, noise=0.0, substeps=10)
    obs, _ = env.reset(options={"start": (0, 0), "goal": (3, 1)})
    obs2, *_ = env.step(np.array([0.5, 0.25]))
    assert np.allclose(obs2 - obs, [0.5, 0.25])


@pytest.mark.parametrize("kind", ["point", "ant"])
def test_every_wall_block_maps_to_its_own_wall_cell_on_an_asymmetric_maze(kind):
    # the U is symmetric top to bottom: a mirrored block -> cell mapping passes there, not here
    from ink.envs.layouts import parse_layout
    from ink.envs.mujoco import MAZES

    layout = parse_layout("....\n.#..\n..##\n#...\n")
    env = MAZES[kind](layout)
    try:
        walls = {(int(x), int(y)) for y, x in np.argwhere(layout.walls)}
        assert set(env._block_cell.values()) == walls and len(env._block_cell) == len(walls)
        for gid, cell in env._block_cell.items():  # each block stands where the abstraction puts its cell
            assert env.abstraction.cell_of(env.model.geom_pos[gid][:2]) == cell
    finally:
        env.close()


def test_every_env_speaks_the_declared_protocols():
    from ink.envs import CellEnv, MazeEnv
    from ink.envs.gridworld import GridEnv
    from ink.envs.mujoco import MAZES

    layout = load_layout("u")
    grid = GridEnv(np.zeros((3, 3), dtype=bool), (0, 0), (2, 2))
    assert isinstance(grid, CellEnv) and not isinstance(grid, MazeEnv)
    mazes = [PointEnv(layout, 2, 0.1, 10), MAZES["point"](layout), MAZES["ant"](layout)]
    for env in mazes:
        assert isinstance(env, MazeEnv), type(env).__name__
    for env in mazes[1:]:
        env.close()


def test_the_gymnasium_robotics_standard_mazes_come_from_the_installed_maps():
    from gymnasium_robotics.envs.maze import maps

    from ink.bench.continuous import pairs
    from ink.core.search import distance_field
    from ink.envs.layouts import load_layout, shipped_layouts

    for name, rows in (("gr_medium", maps.MEDIUM_MAZE), ("gr_large", maps.LARGE_MAZE)):
        layout = load_layout(name)
        assert name in shipped_layouts()
        assert layout.maze_map(border=True) == [[int(c == 1) for c in row] for row in rows], "the map, outer wall added back"
        (s, g) = layout.pair
        assert s == (0, layout.shape[0] - 1), "the reset cell: the map's row 1, column 1 (top left inside the wall)"
        assert distance_field(layout.walls, g)[s[1], s[0]] >= 10, "the far pair"
        for a, b in pairs(name, 20, None, min_distance=5):
            assert distance_field(layout.walls, b)[a[1], a[0]] >= 5
    assert pairs("u", 3, None) == pairs("u", 3, None, min_distance=0), "no minimum: the same draws as before"


@pytest.mark.parametrize("env", ["antmaze", "pointmaze"])
def test_a_maze_run_without_a_pair_takes_its_layouts_standard_pair(env):
    """env.start / env.goal null (both mazes' defaults): the U end to end, each gr maze its D4RL far
    pair, the other layouts their first and last free cells; a given pair still wins."""
    from ink.build import build_maze
    from ink.compose import compose
    from ink.config import validate
    from ink.envs.layouts import load_layout

    def cells(*extra):
        e, start, goal = build_maze(validate(compose([f"env={env}", *extra])).env)
        e.close()
        return start, goal

    assert cells() == ((0, 0), (0, 2)), "the U traversed end to end, the benchmark pair"
    assert cells("env.layout=gr_large") == load_layout("gr_large").pair == ((0, 6), (8, 0))
    free = load_layout("four_rooms").free_cells()
    assert cells("env.layout=four_rooms") == (free[0], free[-1])
    assert cells("env.layout=gr_large", "env.start=[1,0]", "env.goal=[9,3]") == ((1, 0), (9, 3))


def test_a_maze_map_file_is_read_as_gymnasium_robotics_writes_it(tmp_path):
    """Layout.maze_map() written to a file reads back to the same walls; 'r' / 'g' give the pair."""
    import json

    from ink.envs.layouts import LayoutError, load_layout

    for name in ("u", "four_rooms", "hard", "gr_large"):
        layout = load_layout(name)
        rows = layout.maze_map()
        (tmp_path / f"{name}.json").write_text(json.dumps(rows))
        back = load_layout(str(tmp_path / f"{name}.json"))
        assert np.array_equal(back.walls, layout.walls), name
    rows = load_layout("u").maze_map()
    h = len(rows) - 2
    rows[h][1], rows[1][1] = "r", "g"  # bottom-left interior cell (0, 0), top-left (0, h - 1)
    (tmp_path / "marked.py").write_text(repr(rows))
    assert load_layout(str(tmp_path / "marked.py")).pair == ((0, 0), (0, h - 1))
    for text, message in (("[[1, 1], [1, 2]]", "unknown cell 2"), ("[[1, 1, 1], [1, 0, 1], [1, 0, 1]]", "outer wall"),
                          ("[[1, 1, 1], [1, 0]]", "every row must be as wide"), ("[[1, 1", "not a maze_map literal")):
        (tmp_path / "bad.txt").write_text(text)
        with pytest.raises(LayoutError, match=message):
            load_layout(str(tmp_path / "bad.txt"))
