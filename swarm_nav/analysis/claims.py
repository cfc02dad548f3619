"""The seed paper's three claims about `cardinality` against `can` (Section IV), each with a
verdict rule fixed here, before any result of the study is seen.

Every rule reads the paired comparison of one population (paired.py): the relative gain
g = (mean can time - mean cardinality time) / mean can time over the shared trials, times
censored at the limit, and its bootstrap 95 % interval [lo, hi]. g > 0: cardinality reaches T
sooner.

(a) "comparable when the swarm population is sufficiently high (9 to 6)": an equivalence test
    with margin EQUIVALENCE_MARGIN (+-10 % of the can mean). At one population: holds when
    -m < lo and hi < m (the whole interval inside the margin); does not hold when lo >= m or
    hi <= -m (the whole interval outside it); inconclusive otherwise.
(b) "as the population reduces [below 6], our algorithm ... better ... gain ... of over 4.8 per
    cent": holds when lo > 4.8 %; does not hold when hi < 4.8 %; inconclusive otherwise.
(c) "for populations higher than nine ... congestion affects our algorithm much more
    adversely": cardinality slower. Holds when hi < 0; does not hold when lo >= 0 (with 95 %
    confidence cardinality is not slower); inconclusive otherwise.

A claim covers several populations. Its verdict: holds when it holds at every population of its
range that the run has and where navigation is feasible; does not hold when it does not hold at
one or more of them; inconclusive otherwise, and also when none of its populations was run.
The paper went down in population "until a solution was not feasible any further": a population
where neither algorithm reached T in at least FEASIBLE_SUCCESS of its paired trials is outside
what the paper measured and is listed as not feasible, not counted. A population with fewer than
MIN_PAIRS pairs is inconclusive whatever its interval (a bootstrap of a handful of pairs does
not cover its nominal 95 %). The four (a) populations and
three (b) ones are each tested at 95 % without a multiplicity correction; the table in the
report shows every interval so that a reader can apply a stricter rule.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from swarm_nav.analysis.paired import PairedComparison
from swarm_nav.analysis.paper import PAPER_GAIN  # (b): the paper's 4.8 %

HOLDS, NOT_HOLDS, INCONCLUSIVE, NOT_FEASIBLE = (
    "holds", "does not hold", "inconclusive", "not feasible")
EQUIVALENCE_MARGIN = 0.10
FEASIBLE_SUCCESS = 0.5
MIN_PAIRS = 10
BASELINE, CANDIDATE = "can", "cardinality"


def rule_comparable(lo: float, hi: float) -> str:
    m = EQUIVALENCE_MARGIN
    if -m < lo and hi < m:
        return HOLDS
    if lo >= m or hi <= -m:
        return NOT_HOLDS
    return INCONCLUSIVE


def rule_better(lo: float, hi: float) -> str:
    if lo > PAPER_GAIN:
        return HOLDS
    if hi < PAPER_GAIN:
        return NOT_HOLDS
    return INCONCLUSIVE


def rule_worse(lo: float, hi: float) -> str:
    if hi < 0:
        return HOLDS
    if lo >= 0:
        return NOT_HOLDS
    return INCONCLUSIVE


@dataclass(frozen=True)
class Claim:
    key: str
    text: str  # the paper's words
    rule_text: str
    populations: Callable[[int], bool]
    range_text: str
    rule: Callable[[float, float], str]


CLAIMS = (
    Claim("a", "the performance of both algorithms is comparable when the swarm population is "
               "sufficiently high (9 to 6)",
          f"the 95 % interval of the relative gain lies inside +-{100 * EQUIVALENCE_MARGIN:g} % "
          f"(holds), wholly outside it (does not hold), else inconclusive",
          lambda n: 6 <= n <= 9, "6 to 9 robots", rule_comparable),
    Claim("b", "as the population reduces, our algorithm starts to perform considerably better "
               "with a gain in performance of over 4.8 per cent",
          f"lower bound of the gain's 95 % interval > {100 * PAPER_GAIN:g} % (holds), upper "
          f"bound < {100 * PAPER_GAIN:g} % (does not hold), else inconclusive",
          lambda n: n < 6, "below 6 robots", rule_better),
    Claim("c", "the results for populations higher than nine show that congestion affects our "
               "algorithm much more adversely than the communication assisted algorithm",
          "upper bound of the gain's 95 % interval < 0, cardinality slower (holds), lower bound "
          ">= 0 (does not hold), else inconclusive",
          lambda n: n > 9, "above 9 robots", rule_worse),
)


def feasible(cmp: PairedComparison) -> bool:
    rates = [r for r in (cmp.baseline_success, cmp.candidate_success) if r is not None]
    return bool(rates) and max(rates) >= FEASIBLE_SUCCESS


def cell_verdict(claim: Claim, cmp: PairedComparison) -> str:
    """The claim's rule at one population (whatever its range)."""
    if cmp.n_pairs == 0:
        return INCONCLUSIVE
    if not feasible(cmp):
        return NOT_FEASIBLE
    if cmp.n_pairs < MIN_PAIRS:
        return INCONCLUSIVE
    g = cmp.relative_gain
    if g.low is None or g.high is None:
        return INCONCLUSIVE
    return claim.rule(g.low, g.high)


@dataclass(frozen=True)
class ClaimResult:
    claim: Claim
    verdict: str
    cells: tuple[tuple[PairedComparison, str], ...]  # the populations in the claim's range


def combine(verdicts: Sequence[str]) -> str:
    counted = [v for v in verdicts if v != NOT_FEASIBLE]
    if not counted:
        return INCONCLUSIVE
    if NOT_HOLDS in counted:
        return NOT_HOLDS
    if all(v == HOLDS for v in counted):
        return HOLDS
    return INCONCLUSIVE


def evaluate(comparisons: Sequence[PairedComparison]) -> list[ClaimResult]:
    out = []
    for claim in CLAIMS:
        cells = tuple((c, cell_verdict(claim, c)) for c in comparisons
                      if claim.populations(c.population))
        out.append(ClaimResult(claim, combine([v for _, v in cells]), cells))
    return out
