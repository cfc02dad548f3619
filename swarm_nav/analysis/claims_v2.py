"""Analysis v2 of the paper's three claims (cardinality against can): a second, named rule set
beside v1 (claims.py, which stays as it was and stays in the report), fixed before any result
it judges. docs/RULES_V2.md is its pre-registration: the rules, levels, margins, boundaries and
what "decided" means; this module is those rules as code.

Primary effect, per population: theta, the mean paired log ratio log(T_can / T_cardinality)
over the shared trials (theta > 0: cardinality reaches T sooner), each time restricted at the
limit tau (a timeout enters as tau: min(T, tau), the same restriction as the RMST and v1; a
pair with a timeout is never dropped). On the scale of the paper's percentages,
gain = 1 - exp(-theta) (the relative gain of the geometric means: 1 - T_card / T_can).

Every claim is a set of one-sided hypotheses on theta, each tested with a t statistic put on
the z scale (stats/groupseq.z_from_t) against group-sequential boundaries (stats/groupseq.py:
Lan-DeMets O'Brien-Fleming spending over the information fraction n / max_pairs; with one look
at t = 1 this is the fixed-sample one-sided t test), and Holm's step-down across the units of a
family, in its graphical group-sequential form (Maurer and Bretz 2013): every non-rejected
hypothesis of a family is tested at alpha / (hypotheses of the family not yet rejected), the
level rising as others are rejected, at the current look. A unit (a population, or the pool
of claim (c)) is decided by its first rejection; its verdict is then frozen and its other
hypotheses are retired (they keep their share of alpha: conservative).

The pure decision core (`decide`) works on arrays of z statistics of many studies at once, so
that the null simulation of the tests (tests/unit/test_sequential.py) runs these very rules.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from swarm_nav.analysis.claims import (
    BASELINE,
    CANDIDATE,
    FEASIBLE_SUCCESS,
    HOLDS,
    INCONCLUSIVE,
    NOT_FEASIBLE,
    NOT_HOLDS,
    combine,
)
from swarm_nav.analysis.paired import compare, make_pairs
from swarm_nav.analysis.paper import PAPER_GAIN  # (b): the paper's 4.8 %
from swarm_nav.stats.groupseq import obf_boundaries, t_from_z, z_from_t
from swarm_nav.stats.intervals import wilson_ci95
from swarm_nav.stats.survival import Estimate

NAME = "v2"
ALPHA_DIRECTIONAL = 0.025  # one-sided, per family of (b) and (c): the 95 % two-sided intervals
ALPHA_EQUIVALENCE = 0.05  # each one-sided test of (a)'s TOST: 90 % intervals
EQUIVALENCE_MARGIN = 0.10  # (a): +-10 % of can's time; also (c)'s "much more adversely"
MIN_PAIRS = 10  # a look with fewer pairs at a unit tests nothing there
POOL_C = (10, 11, 12)  # (c) pooled over these populations
POOL = "pooled 10-12"


def theta_of_gain(gain: float) -> float:
    """The log ratio of a relative gain: gain = 1 - T_card / T_can."""
    return -math.log(1.0 - gain)


def gain_of_theta(theta: float) -> float:
    return 1.0 - math.exp(-theta)


EQ_LOW = theta_of_gain(-EQUIVALENCE_MARGIN)  # log(1 / 1.1) = -0.0953
EQ_HIGH = theta_of_gain(EQUIVALENCE_MARGIN)  # -log(0.9) = 0.1054
THETA_PAPER = theta_of_gain(PAPER_GAIN)  # 0.0492


@dataclass(frozen=True)
class Hypothesis:
    """A null hypothesis on one unit's theta. `tests`: the one-sided tests whose rejection
    rejects it, (+1, t0) showing theta > t0 and (-1, t0) showing theta < t0; `all_of` True
    (an intersection-union test, TOST: the smallest z) or False (any of them: the largest z)."""

    name: str
    family: str
    unit: int | str
    tests: tuple[tuple[int, float], ...]
    all_of: bool
    verdict: str  # what rejecting it says about the claim at the unit


FAMILY_ALPHA = {"a_equivalent": ALPHA_EQUIVALENCE, "a_different": ALPHA_EQUIVALENCE,
                "b_better": ALPHA_DIRECTIONAL, "b_short": ALPHA_DIRECTIONAL,
                "c_worse": ALPHA_DIRECTIONAL, "c_not_much_worse": ALPHA_DIRECTIONAL}


def hypotheses_of(claim: str, unit: int | str) -> tuple[Hypothesis, ...]:
    """The two hypotheses of a unit of a claim, the one that says the claim holds first."""
    if claim == "a":
        return (Hypothesis("equivalent within +-10 %", "a_equivalent", unit,
                           ((+1, EQ_LOW), (-1, EQ_HIGH)), True, HOLDS),
                Hypothesis("outside +-10 %", "a_different", unit,
                           ((+1, EQ_HIGH), (-1, EQ_LOW)), False, NOT_HOLDS))
    if claim == "b":
        return (Hypothesis("cardinality faster (gain > 0)", "b_better", unit, ((+1, 0.0),),
                           True, HOLDS),
                Hypothesis("gain below 4.8 %", "b_short", unit, ((-1, THETA_PAPER),), True,
                           NOT_HOLDS))
    if claim == "c":
        return (Hypothesis("cardinality slower (gain < 0)", "c_worse", unit, ((-1, 0.0),),
                           True, HOLDS),
                Hypothesis("cardinality at most 10 % slower", "c_not_much_worse", unit,
                           ((+1, EQ_LOW),), True, NOT_HOLDS))
    raise ValueError(f"no claim {claim!r}")


@dataclass(frozen=True)
class ClaimV2:
    key: str
    text: str
    range_text: str
    populations: Callable[[int], bool]
    rule_text: str


CLAIMS_V2 = (
    ClaimV2("a", "the performance of both algorithms is comparable when the swarm population "
                 "is sufficiently high (9 to 6)", "6 to 9 robots", lambda n: 6 <= n <= 9,
            "equivalence by two one-sided tests at +-10 % (90 % intervals, alpha 0.05 each): "
            "holds; the gain shown outside +-10 %: does not hold"),
    ClaimV2("b", "as the population reduces, our algorithm starts to perform considerably "
                 "better with a gain in performance of over 4.8 per cent", "below 6 robots",
            lambda n: n < 6,
            "gain > 0 shown (one-sided, alpha 0.025): holds, its estimate and interval held "
            "against 4.8 %; gain < 4.8 % shown: does not hold"),
    ClaimV2("c", "the results for populations higher than nine show that congestion affects "
                 "our algorithm much more adversely than the communication assisted algorithm",
            "above 9 robots (pooled 10-12)", lambda n: n > 9,
            "gain < 0 shown (cardinality slower; one-sided, alpha 0.025): holds; gain > -10 % "
            "shown (at most 10 % slower): does not hold; the pooled 10-12 verdict is the "
            "claim's"),
)


# --- statistics of a unit -------------------------------------------------------------------

@dataclass(frozen=True)
class UnitStats:
    """The paired log ratios of a unit at a look: theta's estimate, its standard error and the
    degrees of freedom of its t statistic; `testable` False when nothing may be tested."""

    n: int
    theta: float
    se: float
    df: float
    feasible: bool
    timeouts_baseline: int = 0
    timeouts_candidate: int = 0
    infeasible: bool = False  # closed: the better success rate's Wilson 95 % upper end < 50 %

    @property
    def testable(self) -> bool:
        return (self.feasible and self.n >= MIN_PAIRS and math.isfinite(self.se)
                and self.se > 0)


def z_statistics(theta: np.ndarray, se: np.ndarray, df: np.ndarray,
                 hypothesis: Hypothesis) -> np.ndarray:
    """The hypothesis's z statistic (larger: more evidence against its null), elementwise."""
    zs = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for sign, t0 in hypothesis.tests:
            zs.append(z_from_t(sign * (theta - t0) / se, df))
    stacked = np.stack(zs)
    return np.min(stacked, axis=0) if hypothesis.all_of else np.max(stacked, axis=0)


@dataclass(frozen=True)
class UnitPairs:
    """One population's pairs in the order they were run (repeat, then arrangement): the log
    ratios of the restricted times and whether each side reached T."""

    population: int
    log_ratio: np.ndarray
    baseline_reached: np.ndarray
    candidate_reached: np.ndarray

    @property
    def n(self) -> int:
        return int(self.log_ratio.size)

    def stats(self, n: int | None = None) -> UnitStats:
        """The unit's statistics over its first n pairs (all of them by default)."""
        k = self.n if n is None else min(n, self.n)
        if k == 0:
            return UnitStats(0, math.nan, math.nan, math.nan, False)
        arrays = look_arrays(self.log_ratio[None, :], self.baseline_reached[None, :],
                             self.candidate_reached[None, :], (k,))
        return arrays.at(0, 0)


@dataclass(frozen=True)
class LookArrays:
    """A unit's statistics at each look for S studies at once: arrays of shape (S, K); a look
    a unit has not reached has n = 0 and tests nothing."""

    n: np.ndarray
    theta: np.ndarray
    se: np.ndarray
    df: np.ndarray
    feasible: np.ndarray
    infeasible: np.ndarray  # closes the population from this look on
    timeouts_baseline: np.ndarray
    timeouts_candidate: np.ndarray

    def testable(self) -> np.ndarray:
        closed = np.logical_or.accumulate(self.infeasible, axis=1)
        with np.errstate(invalid="ignore"):
            spread = np.isfinite(self.se) & (self.se > 0)
        return self.feasible & (self.n >= MIN_PAIRS) & spread & ~closed

    def at(self, study: int, look: int) -> UnitStats:
        i = (study, look)
        return UnitStats(int(self.n[i]), float(self.theta[i]), float(self.se[i]),
                         float(self.df[i]), bool(self.feasible[i]),
                         int(self.timeouts_baseline[i]), int(self.timeouts_candidate[i]),
                         bool(self.infeasible[i]))


def look_arrays(d: np.ndarray, baseline_reached: np.ndarray, candidate_reached: np.ndarray,
                sizes: Sequence[int], looks: int | None = None) -> LookArrays:
    """The statistics of S studies' pairs (d, the log ratios, shape (S, N), in run order) at
    looks over their first sizes[k] pairs; `looks` pads to that many looks (not reached)."""
    s = d.shape[0]
    k_all = len(sizes) if looks is None else looks
    shape = (s, k_all)
    n = np.zeros(shape, dtype=int)
    theta, se, df = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    feasible, infeasible = np.zeros(shape, dtype=bool), np.zeros(shape, dtype=bool)
    tb, tc = np.zeros(shape, dtype=int), np.zeros(shape, dtype=int)
    for look, m in enumerate(sizes):
        m = min(int(m), d.shape[1])
        if m == 0:
            continue
        part = d[:, :m]
        n[:, look] = m
        theta[:, look] = part.mean(axis=1)
        if m > 1:
            se[:, look] = part.std(axis=1, ddof=1) / math.sqrt(m)
            df[:, look] = m - 1
        rb = baseline_reached[:, :m].sum(axis=1)
        rc = candidate_reached[:, :m].sum(axis=1)
        feasible[:, look] = np.maximum(rb, rc) >= FEASIBLE_SUCCESS * m
        best = np.maximum(rb, rc)
        infeasible[:, look] = [wilson_ci95(int(b), m)[1] < FEASIBLE_SUCCESS for b in best]
        tb[:, look], tc[:, look] = m - rb, m - rc
    return LookArrays(n, theta, se, df, feasible, infeasible, tb, tc)


def pooled_arrays(parts: Sequence[LookArrays]) -> LookArrays:
    """The pool of claim (c) at each look: the mean of its populations' theta (equal weights),
    standard error sqrt(sum se^2) / P, degrees of freedom the sum of theirs, over the
    populations testable at that look only."""
    used = np.stack([p.testable() for p in parts])  # (P, S, K)
    count = used.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        def total(x: np.ndarray) -> np.ndarray:
            return np.where(used, x, 0).sum(axis=0)

        theta = total(np.stack([p.theta for p in parts])) / count
        se = np.sqrt(total(np.stack([p.se for p in parts]) ** 2)) / count
    df = total(np.stack([p.df for p in parts]))
    ok = count > 0
    return LookArrays(total(np.stack([p.n for p in parts])).astype(int),
                      np.where(ok, theta, np.nan), np.where(ok, se, np.nan),
                      np.where(ok, df, np.nan), ok, np.zeros_like(ok),
                      total(np.stack([p.timeouts_baseline for p in parts])).astype(int),
                      total(np.stack([p.timeouts_candidate for p in parts])).astype(int))


def claim_z(claim: str, arrays: dict[int | str, LookArrays]
            ) -> tuple[np.ndarray, list[Hypothesis]]:
    """The z statistics (S, H, K) of the claim's hypotheses over its units (NaN where a unit
    tests nothing), with the hypotheses in unit order."""
    hyps = [h for u in arrays for h in hypotheses_of(claim, u)]
    first = next(iter(arrays.values()))
    z = np.full((first.n.shape[0], len(hyps), first.n.shape[1]), np.nan)
    for i, h in enumerate(hyps):
        a = arrays[h.unit]
        z[:, i, :] = np.where(a.testable(), z_statistics(a.theta, a.se, a.df, h), np.nan)
    return z, hyps


def unit_decisions(rejected_at: np.ndarray, hyps: Sequence[Hypothesis], unit: int | str
                   ) -> tuple[np.ndarray, np.ndarray]:
    """For each study: the look at which the unit was decided (-1: not decided) and whether
    that decision is "holds" (a hypothesis that says so was rejected there)."""
    idx = [i for i, h in enumerate(hyps) if h.unit == unit]
    r = rejected_at[:, idx]
    hit = np.where(r >= 0, r, np.iinfo(int).max)
    first = hit.min(axis=1)
    decided = np.where(first == np.iinfo(int).max, -1, first)
    says_holds = np.array([hyps[i].verdict == HOLDS for i in idx])
    holds = ((r == decided[:, None]) & (decided[:, None] >= 0) & says_holds).any(axis=1)
    return decided, holds


def secondary_rmst_gain(rows: Sequence[dict], population: int, limit_s: float,
                        baseline: str = BASELINE, candidate: str = CANDIDATE) -> Estimate:
    """The secondary effect, reported and never deciding: the censored RMST gain
    (RMST_can - RMST_card) / RMST_can with its paired BCa bootstrap 95 % interval (every
    censoring is at the limit, where the RMST is the mean of min(T, tau): paired.py's gain)."""
    return compare(rows, baseline, candidate, population, limit_s).relative_gain


def run_order(key: tuple) -> tuple:
    _population, arrangement, repeat, seed = key
    return (repeat, arrangement, -1 if seed is None else seed)


def unit_pairs(rows: Sequence[dict], population: int, limit_s: float,
               baseline: str = BASELINE, candidate: str = CANDIDATE) -> UnitPairs:
    """The pairs of paired.make_pairs (a timeout at the limit; error or interrupted trials are
    no pair), ordered as a sequential study adds them: repeat by repeat."""
    pairs = sorted(make_pairs(rows, baseline, candidate, population, limit_s),
                   key=lambda p: run_order(p.key))
    b = np.array([p.baseline_s for p in pairs], dtype=float)
    c = np.array([p.candidate_s for p in pairs], dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.log(b / c) if pairs else np.zeros(0)
    return UnitPairs(population, d, np.array([p.baseline_reached for p in pairs], dtype=bool),
                     np.array([p.candidate_reached for p in pairs], dtype=bool))


# --- the decision core ----------------------------------------------------------------------

def boundary_table(hypotheses: Sequence[Hypothesis], fractions: np.ndarray) -> np.ndarray:
    """c[h, j, k]: hypothesis h's boundary at look k when j hypotheses of its family are not
    yet rejected (its level alpha_family / j); j = 0 unused."""
    families = [h.family for h in hypotheses]
    size = {f: families.count(f) for f in families}
    width = max(size.values()) + 1 if size else 1
    out = np.full((len(hypotheses), width, fractions.shape[1]), np.inf)
    for i, h in enumerate(hypotheses):
        alpha = FAMILY_ALPHA[h.family]
        for j in range(1, size[h.family] + 1):
            out[i, j] = obf_boundaries(fractions[i], alpha / j)
    return out


def decide(z: np.ndarray, hypotheses: Sequence[Hypothesis], fractions: np.ndarray,
           ) -> np.ndarray:
    """The look at which each hypothesis is rejected (-1: never), for S studies at once.

    z: (S, H, K) z statistics (NaN: not tested at that look); fractions: (H, K) the
    information fractions of each hypothesis's looks. At each look, Holm's step-down runs
    until it rejects nothing more: a hypothesis is tested when it is not rejected and its unit
    was not decided at an earlier look, at its family's alpha over the number of the family's
    hypotheses not yet rejected."""
    s, h, k = z.shape
    table = boundary_table(hypotheses, fractions)
    families = sorted({x.family for x in hypotheses})
    member = np.array([[x.family == f for x in hypotheses] for f in families])  # (F, H)
    family_of = np.array([families.index(x.family) for x in hypotheses])
    units = sorted({str(x.unit) for x in hypotheses})
    unit_of = np.array([units.index(str(x.unit)) for x in hypotheses])
    rejected_at = np.full((s, h), -1)
    rows = np.arange(h)
    for look in range(k):
        rejected = rejected_at >= 0
        unit_done = np.zeros((s, len(units)), dtype=bool)
        for u in range(len(units)):
            unit_done[:, u] = rejected[:, unit_of == u].any(axis=1)
        open_ = ~rejected & ~unit_done[:, unit_of]
        zk = np.nan_to_num(z[:, :, look], nan=-np.inf)
        for _ in range(h):
            remaining = (~(rejected_at >= 0)).astype(int) @ member.T  # (S, F)
            j = remaining[:, family_of]  # (S, H)
            c = table[rows[None, :], j, look]
            new = open_ & (zk >= c)
            if not new.any():
                break
            rejected_at[new] = look
            open_ &= ~new
    return rejected_at


# --- a run's evaluation ---------------------------------------------------------------------

@dataclass(frozen=True)
class UnitResult:
    claim: str
    unit: int | str
    verdict: str
    looks: int  # looks at which the unit was evaluated (up to its decision)
    decided_at: int | None  # the look (1-based) of its decision
    stats: UnitStats  # at its decision, or at the last look
    rejected: tuple[str, ...]  # the hypotheses rejected at the decision
    z: dict[str, float] = field(default_factory=dict)  # at that look, per hypothesis
    boundary: dict[str, float] = field(default_factory=dict)  # the boundary it was held to
    # the gain's estimate and repeated interval (90 % for (a), else 95 %) at that look
    gain: tuple[float, float, float] | None = None
    paper_gain: str | None = None  # (b): the interval against 4.8 %: above, below, spans


@dataclass(frozen=True)
class ClaimV2Result:
    claim: ClaimV2
    verdict: str
    units: tuple[UnitResult, ...]


def schedule(max_pairs: int, looks: int, step: int = 1) -> tuple[int, ...]:
    """The pair counts of the looks: k max_pairs / looks for k = 1..looks, rounded up to a
    multiple of `step` (a batch adds whole repeats of every arrangement), the last max_pairs."""
    if max_pairs < 1 or looks < 1 or step < 1:
        raise ValueError("max_pairs, looks and step must be >= 1")
    sizes = []
    for k in range(1, looks + 1):
        n = max_pairs if k == looks else min(max_pairs, step * math.ceil(
            k * max_pairs / looks / step))
        if not sizes or n > sizes[-1]:
            sizes.append(n)
    return tuple(sizes)


def evaluate_v2(rows: Sequence[dict], limit_s: float, looks: Sequence[int] | None = None,
                max_pairs: int | None = None, baseline: str = BASELINE,
                candidate: str = CANDIDATE) -> list[ClaimV2Result]:
    """The v2 verdicts of a run's rows. `looks`: the pair counts per population at which the
    study looked (a sequential study's schedule); None: one look at every pair there is, at
    information fraction 1 (a fixed-sample study). `max_pairs`: the planned maximum (the
    information fractions are n / max_pairs); by default the last look."""
    populations = sorted({int(r["population"]) for r in rows if r["algorithm"] == baseline}
                         & {int(r["population"]) for r in rows if r["algorithm"] == candidate})
    data = {n: unit_pairs(rows, n, limit_s, baseline, candidate) for n in populations}
    out = []
    for claim in CLAIMS_V2:
        mine = [n for n in populations if claim.populations(n)]
        out.append(_evaluate_claim(claim, mine, data, looks, max_pairs))
    return out


def _evaluate_claim(claim: ClaimV2, populations: list[int], data: dict[int, UnitPairs],
                    looks: Sequence[int] | None, max_pairs: int | None) -> ClaimV2Result:
    if not populations:
        return ClaimV2Result(claim, INCONCLUSIVE, ())
    if looks is None:
        sizes = {n: (data[n].n,) if data[n].n else () for n in populations}
        plan_max = {n: max(1, data[n].n) for n in populations}
    else:
        full = tuple(looks)
        sizes = {n: tuple(m for m in full if m <= data[n].n) for n in populations}
        plan_max = {n: max_pairs or full[-1] for n in populations}
    k = max(len(v) for v in sizes.values())
    units: list[int | str] = list(populations)
    pool_members = [n for n in populations if n in POOL_C] if claim.key == "c" else []
    if pool_members:
        units.append(POOL)
    if k == 0:  # no look yet anywhere
        empty = UnitStats(0, math.nan, math.nan, math.nan, False)
        return ClaimV2Result(claim, INCONCLUSIVE, tuple(
            UnitResult(claim.key, u, INCONCLUSIVE, 0, None, empty, ()) for u in units))
    arrays: dict[int | str, LookArrays] = {}
    fractions: dict[int | str, list[float]] = {}
    for n in populations:
        u = data[n]
        arrays[n] = look_arrays(u.log_ratio[None, :], u.baseline_reached[None, :],
                                u.candidate_reached[None, :], sizes[n], k)
        fr = [m / plan_max[n] for m in sizes[n]]
        fractions[n] = fr + [fr[-1] if fr else 1.0] * (k - len(fr))
    if pool_members:
        arrays[POOL] = pooled_arrays([arrays[n] for n in pool_members])
        fractions[POOL] = list(np.mean([fractions[n] for n in pool_members], axis=0))
    z, hyps = claim_z(claim.key, arrays)
    fr_table = np.array([_ascending(fractions[h.unit]) for h in hyps])
    rejected_at = decide(z, hyps, fr_table)
    table = boundary_table(hyps, fr_table)
    rejected_at, z = rejected_at[0], z[0]
    results = []
    for u in units:
        idx = [i for i, h in enumerate(hyps) if h.unit == u]
        decided, holds = unit_decisions(rejected_at[None, :], hyps, u)
        done_look = int(decided[0]) if decided[0] >= 0 else None
        shut_looks = np.flatnonzero(arrays[u].infeasible[0]) if u != POOL else []
        shut = int(shut_looks[0]) if len(shut_looks) else None
        reached = np.flatnonzero(arrays[u].n[0] > 0)
        at = (done_look if done_look is not None else shut if shut is not None
              else int(reached[-1]) if reached.size else None)
        st = arrays[u].at(0, at) if at is not None else None
        if done_look is not None:
            rejected = tuple(hyps[i].name for i in idx if rejected_at[i] == done_look)
            verdict = HOLDS if holds[0] else NOT_HOLDS
        else:
            rejected = ()
            verdict = (NOT_FEASIBLE if shut is not None or (st is not None and not st.feasible)
                       else INCONCLUSIVE)
        zs = {hyps[i].name: float(z[i, at]) for i in idx} if at is not None else {}
        bounds = {}
        if at is not None:
            for i in idx:
                # its family's hypotheses not rejected before it in Holm's order
                j = sum(1 for m, h in enumerate(hyps) if h.family == hyps[i].family and not (
                    0 <= rejected_at[m] < at or (rejected_at[m] == at == rejected_at[i]
                                                 and z[m, at] > z[i, at])))
                bounds[hyps[i].name] = float(table[i, max(1, j), at])
        gain, paper = None, None
        if st is not None and st.testable and at is not None:
            level = ALPHA_EQUIVALENCE if claim.key == "a" else ALPHA_DIRECTIONAL
            c = float(t_from_z(obf_boundaries(_ascending(fractions[u])[: at + 1],
                                              level)[-1], st.df))
            gain = (gain_of_theta(st.theta), gain_of_theta(st.theta - c * st.se),
                    gain_of_theta(st.theta + c * st.se))
            if claim.key == "b":
                paper = ("above" if gain[1] > PAPER_GAIN else
                         "below" if gain[2] < PAPER_GAIN else "spans")
        results.append(UnitResult(claim.key, u, verdict, (at + 1) if at is not None else 0,
                                  None if done_look is None else done_look + 1,
                                  st or UnitStats(0, math.nan, math.nan, math.nan, False),
                                  rejected, zs, bounds, gain, paper))
    return ClaimV2Result(claim, combine_v2(claim, results), tuple(results))


def _ascending(values: list[float]) -> list[float]:
    out, top = [], 0.0
    for v in values:
        top = max(top, min(1.0, v))
        out.append(top)
    return out


def combine_v2(claim: ClaimV2, units: Sequence[UnitResult]) -> str:
    """(a), (b): holds when it holds at every feasible population, does not hold when it does
    not hold at one or more, else inconclusive. (c): the pooled unit's verdict; without a pool
    (none of 10-12 run), the same combination over its populations."""
    if claim.key == "c":
        pool = [u for u in units if u.unit == POOL]
        if pool and pool[0].verdict != NOT_FEASIBLE:
            return pool[0].verdict
    return combine([u.verdict for u in units if u.unit != POOL])  # v1's combination
