"""The report's definitions: what each statistic, interval and verdict word means."""

from __future__ import annotations

from swarm_nav.analysis import claims as claims_mod
from swarm_nav.analysis.claims import BASELINE, CANDIDATE
from swarm_nav.analysis.paired import N_RESAMPLES, PRECISION_HALF_WIDTH


def definitions() -> str:
    return f"""\
- **Floors** (docs/algorithms.md, "The floors"): `random_walk` acts on no message (the
  no-information floor); `random_walk_homing` steers to T only while it hears T itself and uses
  nothing relayed (the no-relaying floor).
- **Trials.** n counts the trials that ran to an outcome: `reached` (D touched T; its time to
  target), `timeout` (right-censored at the time limit) or `error` (a runtime failure: a failure
  in the success rate, as in the sweep's summary, and left out of the time statistics, which
  need a time). `interrupted` trials are neither successes nor failures: counted apart only.
- **Success rate** reached / n, with the Wilson score 95 % interval (scipy.stats.binomtest).
- **Mean of reached**: over the trials that reached T only, with a Student-t 95 % interval:
  optimistic for an algorithm that often times out; shown because the paper averages times.
- **RMST**: restricted mean survival time, the area under the Kaplan-Meier curve up to the time
  limit (scipy.stats.ecdf on CensoredData): the mean time to target with every trial capped at
  the limit; 95 % interval from its Greenwood-type standard error.
- **KM median**: the first time the Kaplan-Meier estimate of P(not yet reached) is <= 0.5, its
  95 % interval from the pointwise log-log band (Brookmeyer-Crowley); "not reached" when more
  than half the trials time out, "> limit" for an upper end beyond the limit.
- **Pairs.** `{BASELINE}` and `{CANDIDATE}` trials of the same (population, arrangement, run)
  share the trial seed and the arrangement (common random numbers). A pair's times count a
  timeout **at the time limit** (censored time), so the mean difference is a difference of
  restricted means and understates the gap where many trials time out. Difference =
  {BASELINE} - {CANDIDATE} (positive: {CANDIDATE} faster); relative gain = mean difference /
  mean {BASELINE} time. 95 % intervals: paired BCa bootstrap (scipy.stats.bootstrap,
  {N_RESAMPLES} resamples, fixed seed). Wilcoxon signed-rank two-sided p (scipy.stats.wilcoxon)
  over the pairs with a non-zero difference. *Pairs for a +-{100 * PRECISION_HALF_WIDTH:g} %
  interval (est.)*: n (w / {PRECISION_HALF_WIDTH:g})^2, w the half-width of the relative
  gain's interval from these n pairs: about how many pairs the same spread would need for an
  interval that narrow (intervals narrow as 1/sqrt(n)); a planning figure, not a test.
- **Verdicts**, fixed in swarm_nav/analysis/claims.py before the study ran: equivalence margin
  +-{100 * claims_mod.EQUIVALENCE_MARGIN:g} % of the {BASELINE} mean for (a); the paper's
  {100 * claims_mod.PAPER_GAIN:g} % for (b); zero for (c). A population is *not feasible* (left
  out of a claim, as the paper stopped "until a solution was not feasible") when neither
  algorithm reached T in at least {100 * claims_mod.FEASIBLE_SUCCESS:g} % of its paired trials;
  one with fewer than {claims_mod.MIN_PAIRS} pairs is inconclusive. No correction for testing
  several populations: every interval is shown.
"""

