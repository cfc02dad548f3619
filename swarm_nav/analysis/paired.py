"""Paired comparison of two algorithms on their shared trials (common random numbers).

The sweep gives every algorithm the same trial seed and arrangement for a given (population,
arrangement, repeat) (experiment/sweep.py, trial_seed): the two trials of a pair differ only in
the algorithm. Comparing within pairs removes the arrangement-to-arrangement spread from the
difference.

A pair's times are the times to target with a timeout counted at the time limit (the censored
time, min(T, tau)): the mean difference is then the difference of the two restricted means over
the pairs. A pair where either trial did not finish on the referee's verdict (error,
interrupted) is left out.

- difference: baseline - candidate, per pair (positive: the candidate reached T sooner), its
  mean with a bootstrap 95 % interval (scipy.stats.bootstrap, BCa, pairs resampled together,
  9,999 resamples from a fixed seed so that a report regenerates identically);
- relative gain: mean difference / baseline mean, same bootstrap;
- Wilcoxon signed-rank two-sided p-value (scipy.stats.wilcoxon; pairs with a zero difference,
  e.g. both timed out, carry no sign and are dropped, its default `zero_method="wilcox"`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as sps

from swarm_nav.stats.survival import Estimate

N_RESAMPLES = 9999
BOOTSTRAP_SEED = 12


@dataclass(frozen=True)
class Pair:
    key: tuple  # (population, arrangement, repeat, seed)
    baseline_s: float  # censored at the limit
    candidate_s: float
    baseline_reached: bool
    candidate_reached: bool


@dataclass(frozen=True)
class PairedComparison:
    baseline: str
    candidate: str
    population: int
    n_pairs: int
    both_censored: int
    baseline_mean_s: float | None
    candidate_mean_s: float | None
    difference_s: Estimate  # mean of baseline - candidate
    relative_gain: Estimate  # mean difference / baseline mean
    wilcoxon_p: float | None
    wilcoxon_n: int  # pairs with a non-zero difference
    baseline_success: float | None
    candidate_success: float | None


# The outcomes a pair can use: reached (at its time) and timeout (at the limit). Any other
# (an error, an interrupted trial) leaves its pair out.
REACHED, TIMEOUT = "reached", "timeout"
PAIRED_OUTCOMES = (REACHED, TIMEOUT)


def _censored_time(row: dict, limit_s: float) -> float | None:
    if row["outcome"] == REACHED and row.get("time_to_target_s") is not None:
        return min(float(row["time_to_target_s"]), limit_s)
    if row["outcome"] == TIMEOUT:
        return limit_s
    return None


def pair_key(row: dict) -> tuple:
    return (int(row["population"]), int(row["arrangement"]), int(row["repeat"]),
            row.get("seed"))


def make_pairs(rows: Sequence[dict], baseline: str, candidate: str, population: int,
               limit_s: float) -> list[Pair]:
    """The pairs of one population, in key order; unmatched or unfinished trials left out."""
    by_algorithm: dict[str, dict[tuple, dict]] = {baseline: {}, candidate: {}}
    for row in rows:
        if int(row["population"]) == population and row["algorithm"] in by_algorithm:
            by_algorithm[row["algorithm"]][pair_key(row)] = row
    pairs = []
    for key in sorted(set(by_algorithm[baseline]) & set(by_algorithm[candidate]),
                      key=lambda k: tuple(-1 if v is None else v for v in k)):
        b, c = by_algorithm[baseline][key], by_algorithm[candidate][key]
        tb, tc = _censored_time(b, limit_s), _censored_time(c, limit_s)
        if tb is None or tc is None:
            continue
        pairs.append(Pair(key, tb, tc, b["outcome"] == "reached", c["outcome"] == "reached"))
    return pairs


def _relative_gain(b: np.ndarray, c: np.ndarray, axis: int = -1) -> np.ndarray:
    mb = np.mean(b, axis=axis)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (mb - np.mean(c, axis=axis)) / mb


def _mean_difference(b: np.ndarray, c: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(b, axis=axis) - np.mean(c, axis=axis)


def paired_bootstrap(b: np.ndarray, c: np.ndarray, statistic) -> Estimate:
    """The statistic of (baseline, candidate) with its BCa bootstrap 95 % interval."""
    value = float(statistic(b, c))
    if b.size < 2 or not math.isfinite(value):
        return Estimate(value if math.isfinite(value) else None, None, None)
    d = b - c
    if np.ptp(d) == 0 and (statistic is _mean_difference or d[0] == 0 or np.ptp(b) == 0):
        # Every resample gives the same statistic (the bootstrap distribution is one point,
        # where BCa is undefined): the interval is that point.
        return Estimate(value, value, value)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=sps.DegenerateDataWarning)
        # BCa of a constant ratio divides by zero: the non-finite interval is handled below
        warnings.simplefilter("ignore", category=RuntimeWarning)
        res = sps.bootstrap((b, c), statistic, paired=True, vectorized=True,
                            n_resamples=N_RESAMPLES, confidence_level=0.95, method="BCa",
                            rng=np.random.default_rng(BOOTSTRAP_SEED))
    low, high = float(res.confidence_interval.low), float(res.confidence_interval.high)
    if not (math.isfinite(low) and math.isfinite(high)):
        spread = float(np.ptp(res.bootstrap_distribution))
        if spread <= 1e-12 * max(1.0, abs(value)):  # one point again (e.g. c = k b for the gain)
            return Estimate(value, value, value)
        return Estimate(value, None, None)
    return Estimate(value, low, high)


def wilcoxon_p(differences: np.ndarray) -> tuple[float | None, int]:
    nonzero = differences[differences != 0]
    if nonzero.size == 0:
        return None, 0
    return float(sps.wilcoxon(nonzero).pvalue), int(nonzero.size)


def compare(rows: Sequence[dict], baseline: str, candidate: str, population: int,
            limit_s: float) -> PairedComparison:
    pairs = make_pairs(rows, baseline, candidate, population, limit_s)
    b = np.array([p.baseline_s for p in pairs])
    c = np.array([p.candidate_s for p in pairs])
    none = Estimate(None, None, None)
    if not pairs:
        return PairedComparison(baseline, candidate, population, 0, 0, None, None, none, none,
                                None, 0, None, None)
    p, k = wilcoxon_p(b - c)
    gain = paired_bootstrap(b, c, _relative_gain) if float(b.mean()) > 0 else none
    return PairedComparison(
        baseline, candidate, population, len(pairs),
        sum(1 for q in pairs if not q.baseline_reached and not q.candidate_reached),
        float(b.mean()), float(c.mean()), paired_bootstrap(b, c, _mean_difference), gain,
        p, k,
        sum(q.baseline_reached for q in pairs) / len(pairs),
        sum(q.candidate_reached for q in pairs) / len(pairs))


def compare_all(rows: Sequence[dict], baseline: str, candidate: str,
                limit_s: float) -> list[PairedComparison]:
    """One comparison per population that both algorithms ran."""
    populations = sorted({int(r["population"]) for r in rows if r["algorithm"] == baseline}
                         & {int(r["population"]) for r in rows if r["algorithm"] == candidate})
    return [compare(rows, baseline, candidate, n, limit_s) for n in populations]


PRECISION_HALF_WIDTH = 0.05  # of the relative gain: what claims (a) and (b) need resolved


def pairs_for_half_width(n_pairs: int, gain: Estimate,
                         half_width: float = PRECISION_HALF_WIDTH) -> int | None:
    """How many pairs would narrow the relative gain's 95 % interval to +-`half_width`, if the
    pairs' spread stays what these `n_pairs` show: n (w / h)^2, w this interval's half-width
    (an interval narrows as 1/sqrt(n)). A planning figure, not a test; None without an
    interval."""
    if n_pairs < 2 or gain.low is None or gain.high is None or half_width <= 0:
        return None
    w = (gain.high - gain.low) / 2
    return max(n_pairs, math.ceil(n_pairs * (w / half_width) ** 2))
