"""Mean and 95 % confidence intervals of the summary table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm_nav.analysis.stats import mean_ci95, summarize, t_quantile_975


def test_known_interval() -> None:
    # n = 4, mean 2.5, sample std sqrt(5/3); t(0.975, 3) = 3.182.
    ci = mean_ci95([1.0, 2.0, 3.0, 4.0])
    half = 3.182 * math.sqrt(5 / 3) / 2
    assert ci.mean == pytest.approx(2.5)
    assert (ci.low, ci.high) == (pytest.approx(2.5 - half), pytest.approx(2.5 + half))


def test_degenerate_samples() -> None:
    assert mean_ci95([]).mean is None
    one = mean_ci95([7.0])
    assert one.mean == 7.0 and one.low is None


def test_t_quantiles_approach_normal() -> None:
    assert t_quantile_975(1) == pytest.approx(12.706)
    assert t_quantile_975(35) == t_quantile_975(30)  # conservative between table entries
    assert t_quantile_975(1000) == pytest.approx(1.96)
    with pytest.raises(ValueError):
        t_quantile_975(0)


def test_coverage_is_about_95_percent() -> None:
    rng = np.random.default_rng(0)
    hits = 0
    trials = 2000
    for _ in range(trials):
        ci = mean_ci95(list(rng.normal(10.0, 3.0, size=8)))
        hits += ci.low <= 10.0 <= ci.high
    # Binomial(2000, 0.95): std 0.49 %; allow 4 std either way.
    assert abs(hits / trials - 0.95) < 0.02


def test_summarize_groups_and_success_rate() -> None:
    rows = [
        {"algorithm": "can", "population": 6, "outcome": "reached", "time_to_target_s": 10.0},
        {"algorithm": "can", "population": 6, "outcome": "timeout", "time_to_target_s": None},
        {"algorithm": "can", "population": 6, "outcome": "reached", "time_to_target_s": 20.0},
        {"algorithm": "cardinality", "population": 6, "outcome": "error",
         "time_to_target_s": None},
    ]
    groups = {(g.algorithm, g.population): g for g in summarize(rows)}
    can = groups[("can", 6)]
    assert (can.trials, can.reached) == (3, 2)
    assert can.success_rate == pytest.approx(2 / 3)
    assert can.time_to_target.mean == pytest.approx(15.0)
    card = groups[("cardinality", 6)]
    assert card.errors == 1 and card.time_to_target.n == 0
