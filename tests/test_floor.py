"""The point env's physical floor (ink.envs.floor, on ink.core.chebyshev's geodesics): known answers, lattice invariance, and no run below it."""

import math

import numpy as np
import pytest

from ink.core.chebyshev import chebyshev_length
from ink.envs.floor import floor_steps
from ink.envs.layouts import load_layout


def centre(cell, resize=2):
    return ((cell[0] + 0.5) * resize, (cell[1] + 0.5) * resize)


def maze(rows):
    """walls[y, x] from rows written top row first ('#' a wall)."""
    return np.array([[c == "#" for c in r] for r in reversed(rows)])


def test_an_empty_rooms_diagonal_is_its_longer_side():
    room = maze(["....", "....", "...."])
    assert chebyshev_length(room, 2, centre((0, 0)), centre((3, 2))) == 6.0  # 6 x 4 world units apart
    assert chebyshev_length(room, 2, centre((0, 0)), centre((2, 2))) == 4.0  # the pure diagonal


def test_a_wall_one_lattice_square_thick_is_crossed_neither_way():
    """At one lattice point a unit and one unit a cell, a wall row is one square thick; a move
    along the seam between two of its cells is along no free square, downward as upward, so the
    way from above to below goes round through the gap, the same length both ways."""
    from ink.core.chebyshev import chebyshev_field

    walls = maze(["......", "#####.", "......"])  # row y = 1 walls at x = 0 .. 4; the gap at x = 5
    down = chebyshev_length(walls, 1, (1, 3), (1, 0), per_unit=1)
    up = chebyshev_length(walls, 1, (1, 0), (1, 3), per_unit=1)
    assert down == up == 4.0 + 1.0 + 4.0  # (1,3) -> (5,2) -> (5,1) -> (1,0): through the gap (straight down: 3)
    assert chebyshev_field(walls, 2, (1.0, 1.0)).shape == (3 * 2 * 2 + 1, 6 * 2 * 2 + 1)  # 2 points a unit, by default


@pytest.mark.parametrize("seed", range(6))
def test_geodesics_are_the_same_length_both_ways(seed):
    rng = np.random.default_rng(seed)
    walls = rng.random((5, 5)) < 0.3
    free = np.argwhere(~walls)
    for resize, per_unit in ((1, 1), (2, 2)):
        for _ in range(6):
            (ay, ax), (by, bx) = free[rng.choice(len(free), 2, replace=False)]
            a, b = (float(ax * resize), float(ay * resize)), (float(bx * resize), float(by * resize))
            assert chebyshev_length(walls, resize, a, b, per_unit) == chebyshev_length(walls, resize, b, a, per_unit)


def test_a_straight_corridor_is_its_length():
    assert chebyshev_length(maze(["....."]), 2, centre((0, 0)), centre((4, 0))) == 8.0
    assert chebyshev_length(maze(["....."]), 3, centre((0, 0), 3), centre((4, 0), 3)) == 12.0


def test_an_l_goes_round_its_inner_corner():
    # free: the bottom row and the right column; the inner corner is at world (4, 2)
    ell = maze(["##.", "##.", "..."])
    # (1, 1) -> corner (4, 2): 3, corner -> (5, 5): 3; the straight line (4) is through the wall
    assert chebyshev_length(ell, 2, centre((0, 0)), centre((2, 2))) == 6.0


def test_walls_meeting_at_a_corner_cannot_be_slipped_between():
    assert math.isinf(chebyshev_length(maze(["#.", ".#"]), 2, centre((0, 0)), centre((1, 1))))
    # with one of the two walls gone, the diagonal is open again
    assert chebyshev_length(maze(["..", ".#"]), 2, centre((0, 0)), centre((1, 1))) == 2.0


@pytest.mark.parametrize("layout", ["four_rooms", "medium", "hard"])
def test_a_finer_lattice_gives_the_same_lengths(layout):
    walls = load_layout(layout).walls
    free = [tuple(c) for c in load_layout(layout).free_cells()]
    rng = np.random.default_rng(1)
    for _ in range(6):
        s, g = (free[i] for i in rng.choice(len(free), 2, replace=False))
        lengths = {k: chebyshev_length(walls, 2, centre(s), centre(g), per_unit=k) for k in (1, 2, 4)}
        assert len(set(lengths.values())) == 1, (layout, s, g, lengths)
        # never shorter than the straight-line Chebyshev distance, never longer than the 4-connected cell path
        from ink.core.search import distance_field

        assert lengths[1] >= max(abs(s[0] - g[0]), abs(s[1] - g[1])) * 2
        assert lengths[1] <= distance_field(walls, g)[s[1], s[0]] * 2


def test_floor_steps_take_off_the_radius_and_round_up():
    assert floor_steps(8.0, 0.5) == 8  # 7.5 steps of 1: the 8th ends within the radius
    assert floor_steps(8.0, 1.0) == 7
    assert floor_steps(0.4, 0.5) == 0
    assert floor_steps(math.inf, 0.5) == -1


def test_no_run_beats_the_floor():
    """An independent check of the bound: runs of the real env (its substeps, walls and the
    executor's radius) never reach the goal in fewer steps than the floor says."""
    from ink.bench.continuous import one_run, run_floor, run_overrides

    for layout, s, g in (("four_rooms", (1, 1), (9, 9)), ("medium", (1, 0), (5, 5))):
        overrides = run_overrides("pointenv", layout, "dstar", s, g, 0, 0,
                                  ["lowlevel=scripted", "env.noise=0.0", "planner.subgoals=line_of_sight"])
        res = one_run(overrides)
        assert res.goals[0].reached
        floor = run_floor(overrides)
        assert 0 < floor <= res.goals[0].samples, (layout, floor, res.goals[0].samples)


def test_the_bench_rows_carry_each_runs_floor_and_the_ratio_to_it():
    from ink.bench.continuous import floor_of, plan_layout, run_floor, run_layout
    from ink.compose import compose

    extra = ["lowlevel=scripted", "env.noise=0.0"]
    row = run_layout("pointenv", "medium", "dstar", 1, 3, 0, extra)
    floors = [run_floor(r["overrides"]) for r in plan_layout("pointenv", "medium", "dstar", 1, 3, 0, extra)]
    assert [d["floor"] for d in row["run_details"]] == floors and all(f > 0 for f in floors)
    assert row["floor_mean"] == pytest.approx(np.mean(floors))
    assert row["reached_floor_ratio"] == pytest.approx(row["reached_samples_mean"] / np.mean(floors))
    assert row["after_goals_floor_ratio"] is None, "no goals of experience, no after-N figure"
    assert floor_of(compose(["env=antmaze"]), (0, 0), (0, 2)) is None, "the ant's dynamics have no such floor here"
