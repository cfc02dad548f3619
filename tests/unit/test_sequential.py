"""The sequential runner's decision core (analysis/sequential.py) on synthetic trials whose
truth is known: it stops where it should, continues from a run directory's rows, and, over
thousands of synthetic studies under the null, keeps the false-verdict rate at its nominal
level (the vectorised path runs the very functions evaluate_v2 runs: look_arrays,
pooled_arrays, claim_z, decide)."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from swarm_nav.analysis import claims_v2, sequential
from swarm_nav.analysis.claims import HOLDS, NOT_HOLDS
from swarm_nav.experiment.sweep import CSV_FIELDS
from swarm_nav.stats.intervals import wilson_ci95

LIMIT = 600.0
ARRANGEMENTS = 4


def synthetic_trials(population: int, repeat: int, theta: float, sd: float) -> list[dict]:
    """One batch (a repeat of every arrangement) of a population: can's time log-normal, the
    pair's log ratio N(theta, sd^2); the same (population, repeat) always gives the same
    trials, as a seeded sweep does."""
    rng = np.random.default_rng([population, repeat, 25])
    out = []
    for arrangement in range(ARRANGEMENTS):
        base = float(np.exp(rng.normal(math.log(180.0), 0.5)))
        card = base * math.exp(-rng.normal(theta, sd))
        seed = 100000 * population + 100 * repeat + arrangement
        for algorithm, t in (("can", base), ("cardinality", card)):
            reached = t < LIMIT
            out.append({"trial_id": f"{algorithm}-{seed}", "algorithm": algorithm,
                        "population": population, "arrangement": arrangement,
                        "repeat": repeat, "seed": seed,
                        "outcome": "reached" if reached else "timeout",
                        "time_to_target_s": round(t, 1) if reached else None})
    return out


def run_study(truth: dict[int, tuple[float, float]], design: sequential.Design,
              rows: list[dict] | None = None, max_sessions: int = 50, finish: bool = True):
    """The runner's loop: plan, add the batches the plan asks for, until it is done (or, with
    finish False, after max_sessions batches: an interrupted study)."""
    rows = list(rows or [])
    populations = sorted(truth)
    plans = []
    for _ in range(max_sessions):
        p = sequential.plan(rows, LIMIT, design, populations)
        plans.append(p)
        if p.done:
            return p, rows, plans
        for n, add in p.to_add().items():
            have = max((int(r["repeat"]) for r in rows if int(r["population"]) == n),
                       default=-1)
            for repeat in range(have + 1, have + 1 + math.ceil(add / ARRANGEMENTS)):
                rows += synthetic_trials(n, repeat, *truth[n])
    if not finish:
        return sequential.plan(rows, LIMIT, design, populations), rows, plans
    raise AssertionError("the study did not finish")


DESIGN = sequential.Design(max_pairs=200, looks=5, step=ARRANGEMENTS)


def test_a_large_effect_stops_at_the_first_look_with_the_right_verdict() -> None:
    final, _, plans = run_study({3: (0.5, 0.3), 4: (0.5, 0.3), 5: (0.5, 0.3)}, DESIGN)
    first = DESIGN.sizes[0]
    assert first == 40
    assert all(p.verdict == HOLDS and p.decided_at == 1 and p.pairs == first
               for p in final.populations)
    assert len(plans) == 2  # one batch, one look, done
    b = next(r for r in final.claims if r.claim.key == "b")
    assert b.verdict == HOLDS and all(u.paper_gain == "above" for u in b.units)
    assert final.pairs_spent() == 3 * first


def test_a_true_equivalence_is_declared_equivalent() -> None:
    truth = {n: (0.0, 0.25) for n in (6, 7, 8, 9)}
    final, _, _ = run_study(truth, DESIGN)
    a = next(r for r in final.claims if r.claim.key == "a")
    assert a.verdict == HOLDS
    assert all(u.rejected == ("equivalent within +-10 %",) for u in a.units)
    assert all(p.pairs <= DESIGN.max_pairs for p in final.populations)


def test_a_population_without_the_papers_gain_is_refuted_and_others_run_on() -> None:
    # 3 robots: no gain (refuted: the gain is shown below 4.8 %); 4 robots: a gain of about
    # 2.5 %, between 0 and 4.8 %: neither quickly; 5 robots: a large gain (early).
    truth = {3: (0.0, 0.2), 4: (0.025, 0.4), 5: (0.4, 0.3)}
    final, _, plans = run_study(truth, DESIGN)
    by_n = {p.population: p for p in final.populations}
    assert by_n[3].verdict == NOT_HOLDS
    assert by_n[5].verdict == HOLDS and by_n[5].decided_at == 1
    # the early-decided population stopped receiving pairs at its decision
    assert by_n[5].pairs == DESIGN.sizes[0]
    assert by_n[4].pairs > by_n[5].pairs
    second = plans[1]
    assert 5 not in second.to_add() and second.to_add()[4] == DESIGN.sizes[1] - DESIGN.sizes[0]


def test_pool_members_run_on_while_the_pool_is_open() -> None:
    # 10: strongly slower (its own unit decides at once); 11, 12: no difference. The pool 10-12
    # is then slower on average by about 12 %: 10 keeps running while the pool is open.
    truth = {10: (-0.35, 0.2), 11: (0.0, 0.3), 12: (0.0, 0.3)}
    final, _, plans = run_study(truth, DESIGN)
    first = plans[1]
    ten = next(p for p in first.populations if p.population == 10)
    pool = next(u for r in first.claims if r.claim.key == "c" for u in r.units
                if u.unit == claims_v2.POOL)
    assert ten.verdict == HOLDS and ten.decided_at == 1
    assert pool.decided_at is None and ten.running and ten.to_add > 0
    c = next(r for r in final.claims if r.claim.key == "c")
    final_pool = next(u for u in c.units if u.unit == claims_v2.POOL)
    assert final_pool.decided_at is not None and c.verdict == final_pool.verdict


def test_the_rows_are_the_state_across_sessions(tmp_path) -> None:
    truth = {4: (0.1, 0.4), 7: (0.0, 0.4)}
    once, rows, plans = run_study(truth, DESIGN)
    assert len(plans) > 3  # the study takes more than the first session's two batches
    # the first session stops after two batches; the second starts from its summary.csv
    # (strings, as the sweep writes them)
    stopped, partial, _ = run_study(truth, DESIGN, max_sessions=2, finish=False)
    assert not stopped.done
    path = tmp_path / "summary.csv"
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=CSV_FIELDS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(partial)
    read = sequential.read_rows(tmp_path)
    assert len(read) == len(partial)
    resumed, _, _ = run_study(truth, DESIGN, rows=read)
    assert [(p.population, p.verdict, p.decided_at, p.pairs) for p in resumed.populations] == [
        (p.population, p.verdict, p.decided_at, p.pairs) for p in once.populations]
    # the order of the rows does not matter
    shuffled = list(reversed(rows))
    again = sequential.plan(shuffled, LIMIT, DESIGN, sorted(truth))
    assert [p.verdict for p in again.populations] == [p.verdict for p in once.populations]
    assert sequential.read_rows(tmp_path / "nothing") == []


def test_a_batch_stopped_half_way_is_finished_as_planned_not_topped_up() -> None:
    """repeats_needed: what the runner schedules next. A session that ends in the middle of a
    batch leaves some cells of the batch's repeats run and others not; the resumed batch must
    end at the look's pair count, as the uninterrupted one does."""
    truth = (0.0, 0.6)  # population 7, claim (a): nowhere near decided at the first look
    rows = [r for k in range(10) for r in synthetic_trials(7, k, *truth)]  # look 1: 40 pairs

    def need(rows: list[dict]) -> int:
        p = sequential.plan(rows, LIMIT, DESIGN, [7])
        (pop,) = p.populations
        assert pop.running and pop.target == DESIGN.sizes[1] == 80
        return sequential.repeats_needed(p, rows, {7: ARRANGEMENTS})[7]

    assert need(rows) == 20  # the second look's 80 pairs: repeats 0-19
    # the batch stopped half-way: repeats 10-19 ran for two of the four arrangements only
    half = rows + [r for k in range(10, 20) for r in synthetic_trials(7, k, *truth)
                   if r["arrangement"] < 2]
    assert need(half) == 20
    # a cell whose cardinality trial ended in an error gives no pair: one more repeat
    broken = [dict(r, outcome="error", time_to_target_s=None)
              if (r["algorithm"], r["arrangement"], r["repeat"]) == ("cardinality", 1, 3)
              else r for r in half]
    assert need(broken) == 21
    # a cell one of whose trials has not run yet is still to come, not lost
    pending = [r for r in half
               if (r["algorithm"], r["arrangement"], r["repeat"]) != ("can", 0, 15)]
    assert need(pending) == 20
    interrupted = [dict(r, outcome="interrupted", time_to_target_s=None)
                   if (r["algorithm"], r["arrangement"], r["repeat"]) == ("can", 0, 15) else r
                   for r in half]
    assert need(interrupted) == 20  # run again by the resume: still to come


def test_design_is_checked() -> None:
    with pytest.raises(ValueError):
        sequential.Design(max_pairs=0, looks=3)
    assert sequential.Design(300, 5, 4).sizes == (60, 120, 180, 240, 300)


# --- the null simulation ----------------------------------------------------------------------

STUDIES = 2000
NULL_DESIGN = sequential.Design(max_pairs=200, looks=5, step=ARRANGEMENTS)


def censored_log_ratios(rng: np.random.Generator, shape: tuple[int, ...], theta: float,
                        sd: float = 0.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Paired restricted log ratios: a shared arrangement effect, each algorithm's own noise,
    cardinality's time scaled by exp(-theta), both restricted at the limit (timeouts)."""
    base = rng.normal(math.log(200.0), 0.7, size=shape)
    log_can = base + rng.normal(0.0, sd, size=shape)
    log_card = base + rng.normal(0.0, sd, size=shape) - theta
    cap = math.log(LIMIT)
    d = np.minimum(log_can, cap) - np.minimum(log_card, cap)
    return d, log_can < cap, log_card < cap


def simulate(claim: str, populations: list[int], theta: float, seed: int,
             censored: bool = True) -> tuple[np.ndarray, dict, list]:
    """STUDIES synthetic sequential studies of one claim; returns, per unit, the look of its
    decision and whether it said "holds"."""
    rng = np.random.default_rng(seed)
    sizes = NULL_DESIGN.sizes
    n_max = NULL_DESIGN.max_pairs
    arrays = {}
    for n in populations:
        if censored:
            d, rb, rc = censored_log_ratios(rng, (STUDIES, n_max), theta)
        else:
            d = rng.normal(theta, 0.5, size=(STUDIES, n_max))
            rb = rc = np.ones_like(d, dtype=bool)
        arrays[n] = claims_v2.look_arrays(d, rb, rc, sizes)
    members = [n for n in populations if n in claims_v2.POOL_C] if claim == "c" else []
    if members:
        arrays[claims_v2.POOL] = claims_v2.pooled_arrays([arrays[n] for n in members])
    z, hyps = claims_v2.claim_z(claim, arrays)
    fractions = np.tile(np.array(sizes) / n_max, (len(hyps), 1))
    rejected_at = claims_v2.decide(z, hyps, fractions)
    out = {u: claims_v2.unit_decisions(rejected_at, hyps, u) for u in arrays}
    return rejected_at, out, hyps


def false_rate(out: dict, wrong_holds: bool) -> tuple[float, int]:
    """The share of studies with at least one false verdict: a "holds" (wrong_holds) or a
    "does not hold" anywhere."""
    bad = np.zeros(STUDIES, dtype=bool)
    for decided, holds in out.values():
        bad |= (decided >= 0) & (holds if wrong_holds else ~holds)
    return float(bad.mean()), int(bad.sum())


def within_nominal(count: int, alpha: float) -> bool:
    """The binomial tolerance: at the nominal level exactly, a count above
    alpha + 2.576 sd (one-sided 99.5 %) would occur in 1 study of 200."""
    limit = STUDIES * alpha + 2.576 * math.sqrt(STUDIES * alpha * (1 - alpha))
    return count <= limit


@pytest.mark.parametrize(("claim", "populations", "theta", "alpha", "wrong_holds", "censored"), [
    # (b) no gain at all: a false "holds" (cardinality better) has probability <= 0.025
    ("b", [3, 4, 5], 0.0, claims_v2.ALPHA_DIRECTIONAL, True, True),
    # (b) exactly the paper's 4.8 %: a false "does not hold" (gain below 4.8 %) <= 0.025
    ("b", [3, 4, 5], claims_v2.THETA_PAPER, claims_v2.ALPHA_DIRECTIONAL, False, False),
    # (a) at the margin, +10 %: a false "equivalent" <= 0.05
    ("a", [6, 7, 8, 9], claims_v2.EQ_HIGH, claims_v2.ALPHA_EQUIVALENCE, True, False),
    # (c) no difference, per population and pooled: a false "slower" <= 0.025
    ("c", [10, 11, 12], 0.0, claims_v2.ALPHA_DIRECTIONAL, True, True),
    # (c) exactly 10 % slower: a false "at most 10 % slower" (does not hold) <= 0.025
    ("c", [10, 11, 12], claims_v2.EQ_LOW, claims_v2.ALPHA_DIRECTIONAL, False, False),
])
def test_null_false_verdict_rate_stays_at_the_nominal_level(claim, populations, theta, alpha,
                                                            wrong_holds, censored) -> None:
    _, out, _ = simulate(claim, populations, theta, seed=2025, censored=censored)
    rate, count = false_rate(out, wrong_holds)
    low, high = wilson_ci95(count, STUDIES)
    print(f"{claim} theta={theta:.4f}: false verdicts {count}/{STUDIES} = {rate:.4f} "
          f"[{low:.4f}, {high:.4f}], nominal {alpha}")
    assert within_nominal(count, alpha), (rate, (low, high), alpha)


def test_the_null_simulation_can_fail() -> None:
    """The same simulation with Holm and the boundaries switched off (each population tested
    at the full alpha at every look, naive repeated testing) exceeds the tolerance: the check
    above is able to see an inflated error rate."""
    rng = np.random.default_rng(7)
    sizes = NULL_DESIGN.sizes
    bad = np.zeros(STUDIES, dtype=bool)
    for _ in (3, 4, 5):
        d, rb, rc = censored_log_ratios(rng, (STUDIES, NULL_DESIGN.max_pairs), 0.0)
        a = claims_v2.look_arrays(d, rb, rc, sizes)
        h = claims_v2.hypotheses_of("b", 3)[0]
        z = claims_v2.z_statistics(a.theta, a.se, a.df, h)
        bad |= (z >= 1.959964).any(axis=1)
    assert not within_nominal(int(bad.sum()), claims_v2.ALPHA_DIRECTIONAL)


def test_under_the_alternative_the_studies_stop_early_and_decide() -> None:
    """Power and savings of the design: a 20 % gain at every (b) population is found "holds"
    in nearly every study, most often before the last look."""
    _, out, _ = simulate("b", [3, 4, 5], claims_v2.theta_of_gain(0.2), seed=11)
    for decided, holds in out.values():
        assert (holds & (decided >= 0)).mean() > 0.95
        assert np.median(decided[decided >= 0]) < len(NULL_DESIGN.sizes) - 1
