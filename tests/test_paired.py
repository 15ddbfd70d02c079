"""The paired statistic of the benches and replay (ink.bench.paired) on known answers."""

import numpy as np
import pytest

from ink.bench.continuous import paired_lines
from ink.bench.paired import paired_difference


def test_a_scaled_candidate_gives_its_scale_with_no_spread():
    base = np.array([1000.0, 1400.0, 800.0, 2500.0])
    p = paired_difference(0.9 * base, base)
    assert p["relative"] == pytest.approx(-0.1) and p["relative_ci"] == pytest.approx([-0.1, -0.1])
    assert p["difference"] == pytest.approx(-0.1 * base.mean())
    assert p["lower"] == 4 and p["higher"] == p["equal"] == 0
    assert paired_difference(np.array([1.0, 2.0]), np.zeros(2))["relative"] is None  # no total to compare with


def test_the_interval_holds_the_estimate_and_the_counts_add_up():
    rng = np.random.default_rng(3)
    base = rng.uniform(800, 1600, 40)
    cand = base + rng.normal(-50, 200, 40)
    cand[:5] = base[:5]
    p = paired_difference(cand, base)
    assert p["relative_ci"][0] <= p["relative"] <= p["relative_ci"][1]
    assert p["difference_ci"][0] <= p["difference"] <= p["difference_ci"][1]
    assert p["lower"] + p["higher"] + p["equal"] == 40 and p["equal"] >= 5


def test_the_bench_pairs_run_by_run_and_only_runs_both_reached():
    def row(planner, samples, outcomes):
        return {"env": "antmaze", "layout": "u", "planner": planner, "runs": len(samples),
                "run_details": [{"first_goal_samples": s, "outcome": o} for s, o in zip(samples, outcomes)]}

    base = row("dstar", [1000, 1200, 300, 900], ["reached", "reached", "failed", "reached"])
    cand = row("bwts", [500, 600, 2000, 450], ["reached", "reached", "reached", "reached"])
    other = dict(row("dstar", [1, 2], ["reached"] * 2), layout="gr_large")  # another layout: its own base
    lines = paired_lines([base, cand, other])
    assert len(lines) == 1 and lines[0].startswith("bwts vs dstar (antmaze u, 3 of 4 runs paired")
    assert cand["paired_with"]["relative"] == pytest.approx(-0.5) and cand["paired_with"]["pairs"] == 3
    assert "paired_with" not in base and "paired_with" not in other


def test_the_sign_test_has_its_textbook_values():
    from ink.bench.paired import sign_test

    assert sign_test(5, 5) == 1.0 and sign_test(0, 0) == 1.0
    assert sign_test(10, 0) == pytest.approx(2 / 1024)  # all ten one way: 2 * 0.5**10
    assert sign_test(2, 8) == pytest.approx(sign_test(8, 2)) == pytest.approx(2 * (1 + 10 + 45) / 1024)
