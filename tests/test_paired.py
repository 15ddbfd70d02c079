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


def test_the_sign_test_is_scipys_exact_binomial_test():
    from scipy.stats import binomtest

    from ink.bench.paired import sign_test

    for lower, higher in [(0, 1), (1, 1), (3, 4), (4, 3), (7, 30), (49, 50), (50, 50), (0, 300), (120, 180), (999, 1001)]:
        assert sign_test(lower, higher) == pytest.approx(binomtest(lower, lower + higher).pvalue, rel=1e-9, abs=1e-300)


def test_the_intervals_are_the_bootstraps_2_5_and_97_5_percentiles():
    """Against the bootstrap's known law: the mean of n = 400 resampled values is normal with sd
    std(values) / sqrt(n) (CLT; symmetric values), so its 2.5 / 97.5 percentiles sit at -/+1.96 sd;
    10,000 seeded resamples put them within 0.06 sd (a 3.5th or 96.5th percentile is 0.15 sd off)."""
    from ink.bench.paired import bootstrap_mean, bootstrap_ratio

    values = np.linspace(-1.0, 1.0, 400)
    sd = values.std() / np.sqrt(len(values))
    lo, hi = bootstrap_mean(values)
    assert lo / sd == pytest.approx(-1.96, abs=0.06) and hi / sd == pytest.approx(1.96, abs=0.06)
    lo, hi = bootstrap_ratio(1.0 + values, np.ones_like(values))  # sum(cand) / sum(ones) - 1 = the mean
    assert lo / sd == pytest.approx(-1.96, abs=0.06) and hi / sd == pytest.approx(1.96, abs=0.06)


@pytest.mark.parametrize("where", [0, -1])
def test_every_pair_is_resampled_alike(where):
    """One pair of ten differs: a resample holds it Binomial(10, 0.1) times, whose 97.5th percentile is 3
    (F(2) = 0.930, F(3) = 0.987): never drawing the first pair, or drawing the last twice as often,
    moves that to 0 or to 5."""
    from ink.bench.paired import bootstrap_mean, bootstrap_ratio

    values = np.zeros(10)
    values[where] = 10.0
    assert bootstrap_mean(values) == pytest.approx((0.0, 3.0))
    assert bootstrap_ratio(values, np.ones(10)) == pytest.approx((-1.0, 2.0))


def test_the_sign_test_and_its_counts_have_known_answers():
    from ink.bench.paired import paired_difference, sign_test

    assert sign_test(0, 8) == pytest.approx(2 / 256)  # both tails of 8 fair coins all one way
    assert sign_test(1, 7) == pytest.approx(2 * 9 / 256)
    assert sign_test(3, 3) == pytest.approx(1.0) and sign_test(0, 0) == 1.0
    p = paired_difference(np.array([9.5, 10.5, 10.0, 10.5, 3.0]), np.array([10.0, 10.0, 10.0, 10.0, 10.0]))
    assert (p["lower"], p["higher"], p["equal"]) == (2, 2, 1)
    assert p["sign_test_p"] == pytest.approx(1.0)
    q = paired_difference(np.array([1.0, 1.0, 1.0, 1.0, 1.0, 2.5]), np.zeros(6))
    assert (q["lower"], q["higher"], q["equal"]) == (0, 6, 0) and q["sign_test_p"] == pytest.approx(2 / 64)


def test_the_bootstraps_drawn_in_blocks_equal_one_whole_draw():
    """The intervals come from blocks of resamples (bounded memory on a corpus's thousands of
    pairs): exactly the numbers of the one (resamples, n) index draw they replace."""
    import numpy as np

    from ink.bench.paired import bootstrap_mean, bootstrap_ratio

    rng = np.random.default_rng(5)
    for n in (7, 3000):  # 3000 pairs: blocks of 349 resamples
        cand, rec = rng.exponential(size=n) + 1, rng.exponential(size=n) + 1
        idx = np.random.default_rng(0).integers(0, n, size=(10_000, n))
        means = cand[idx].mean(axis=1)
        assert bootstrap_mean(cand) == (float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5)))
        ratios = cand[idx].sum(axis=1) / rec[idx].sum(axis=1) - 1
        assert bootstrap_ratio(cand, rec) == (float(np.percentile(ratios, 2.5)), float(np.percentile(ratios, 97.5)))


def test_wilson_bounds_stay_inside_zero_and_one_at_the_extremes():
    """At k = 0 the lower bound is 0 exactly (the formula's rounding gave -2e-17, printed "-0%")."""
    from ink.bench.paired import wilson

    for n in (1, 7, 10, 50, 333):
        lo, hi = wilson(0, n)
        assert lo == 0.0 and 0 < hi < 1
        lo, hi = wilson(n, n)
        assert hi == 1.0 and 0 < lo < 1
        assert f"{wilson(0, n)[0]:.0%}" == "0%"
