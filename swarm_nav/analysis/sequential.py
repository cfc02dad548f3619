"""The sequential runner's decision core (docs/RULES_V2.md §5): given the trials a run
directory has (its summary.csv rows: the whole state, so a study continues across sessions
with --resume), which populations are decided, which still run, and how many pairs each needs
next. Pure: it reads rows and returns a plan; the runner runs the trials.

A design is (max_pairs, looks, step): looks at claims_v2.schedule(max_pairs, looks, step)
pairs per population, step the pairs one batch adds (a repeat of every arrangement). Every
verdict comes from claims_v2.evaluate_v2 on that schedule, so replaying the rows gives the
same verdicts however many sessions produced them.

A population runs on while its unit is undecided and below max_pairs. A population of the
pool 10-12 also runs on while the pool is undecided and it is testable (not closed as not
feasible), even once its own verdict is frozen. Its next target is the next look's pair count
above the pairs it has (the pairs of a batch that ended in error are made up by the next).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from swarm_nav.analysis import claims_v2
from swarm_nav.analysis.claims import BASELINE, CANDIDATE, INCONCLUSIVE, NOT_FEASIBLE
from swarm_nav.analysis.claims_v2 import POOL, POOL_C, ClaimV2Result, UnitResult
from swarm_nav.analysis.paired import PAIRED_OUTCOMES


@dataclass(frozen=True)
class Design:
    max_pairs: int
    looks: int
    step: int = 1  # pairs per batch: the config's arrangements

    def __post_init__(self) -> None:
        claims_v2.schedule(self.max_pairs, self.looks, self.step)  # raises on a bad design

    @property
    def sizes(self) -> tuple[int, ...]:
        return claims_v2.schedule(self.max_pairs, self.looks, self.step)


@dataclass(frozen=True)
class PopulationPlan:
    population: int
    claim: str
    pairs: int  # the pairs it has (trials of both algorithms that ran to an outcome)
    looks_done: int
    verdict: str
    decided_at: int | None  # the look (1-based)
    running: bool
    target: int  # the pairs it should have after the next batch

    @property
    def to_add(self) -> int:
        return max(0, self.target - self.pairs) if self.running else 0


@dataclass(frozen=True)
class StudyPlan:
    design: Design
    claims: tuple[ClaimV2Result, ...]
    populations: tuple[PopulationPlan, ...]

    @property
    def done(self) -> bool:
        return not any(p.running for p in self.populations)

    def to_add(self) -> dict[int, int]:
        """Pairs to add per population before the next look (only those still running)."""
        return {p.population: p.to_add for p in self.populations if p.running}

    def pairs_spent(self) -> int:
        return sum(p.pairs for p in self.populations)


def _claim_of(population: int) -> str:
    return next(c.key for c in claims_v2.CLAIMS_V2 if c.populations(population))


def _unit(results: Sequence[ClaimV2Result], unit: int | str, claim: str) -> UnitResult | None:
    for r in results:
        if r.claim.key == claim:
            for u in r.units:
                if u.unit == unit:
                    return u
    return None


def plan(rows: Sequence[dict], limit_s: float, design: Design, populations: Sequence[int],
         baseline: str = BASELINE, candidate: str = CANDIDATE) -> StudyPlan:
    """The state of a sequential study from its rows and what to run next. `populations`: the
    config's (a population without a trial yet gets its first batch)."""
    sizes = design.sizes
    results = tuple(claims_v2.evaluate_v2(rows, limit_s, looks=sizes,
                                          max_pairs=design.max_pairs, baseline=baseline,
                                          candidate=candidate))
    pool = _unit(results, POOL, "c")
    pool_open = pool is not None and pool.verdict == INCONCLUSIVE and pool.decided_at is None
    out = []
    for n in sorted(set(populations)):
        claim = _claim_of(n)
        u = _unit(results, n, claim)
        have = claims_v2.unit_pairs(rows, n, limit_s, baseline, candidate).n
        looks_done = sum(1 for m in sizes if m <= have)
        verdict = u.verdict if u is not None else INCONCLUSIVE
        decided = u is not None and (u.decided_at is not None or verdict == NOT_FEASIBLE)
        at_max = have >= design.max_pairs
        running = not at_max and (not decided or (
            claim == "c" and n in POOL_C and pool_open and verdict != NOT_FEASIBLE))
        target = next((m for m in sizes if m > have), design.max_pairs) if running else have
        out.append(PopulationPlan(n, claim, have, looks_done, verdict,
                                  u.decided_at if u is not None else None, running, target))
    return StudyPlan(design, results, tuple(out))


# A trial that ended in none of paired.PAIRED_OUTCOMES ends the same way when run again (an
# error), except an interrupted one, which a resume runs again to an outcome.
PENDING_OUTCOMES = (None, "interrupted")


def repeats_needed(study: StudyPlan, rows: Sequence[dict], arrangements: dict[int, int],
                   baseline: str = BASELINE, candidate: str = CANDIDATE) -> dict[int, int]:
    """How many repeats each population should have after the next batch (trial_specs runs
    repeats 0 .. k-1 of every arrangement).

    A running population gets the fewest repeats whose cells (arrangement, repeat) give the
    plan's target of pairs, a cell counting unless one of its two trials already ended in a way
    no pair can use (an error); a later repeat stands in for such a cell. A cell not run yet,
    or run only in part, is still to come: a batch stopped half-way (a session's end) and
    resumed is finished as planned, not topped up with a batch of its own. Never fewer repeats
    than the population has trials for."""
    have: dict[int, int] = {}
    lost: dict[int, set[tuple[int, int]]] = {}
    for r in rows:
        n, repeat = int(r["population"]), int(r["repeat"])
        have[n] = max(have.get(n, 0), repeat + 1)
        outcome = r.get("outcome")
        if (r["algorithm"] in (baseline, candidate) and outcome not in PAIRED_OUTCOMES
                and outcome not in PENDING_OUTCOMES):
            lost.setdefault(n, set()).add((int(r["arrangement"]), repeat))
    out = {}
    for p in study.populations:
        n = p.population
        k = have.get(n, 0)
        if p.running:
            per = max(1, arrangements.get(n, 1))
            cells = lost.get(n, set())
            repeats = math.ceil(p.target / per)
            while repeats * per - sum(1 for _, rep in cells if rep < repeats) < p.target:
                repeats += 1
            k = max(k, repeats)
        out[n] = k
    return out


def plan_json(study: StudyPlan) -> dict:
    """The plan as DIR/sequential.json holds it (written after every look)."""
    d = study.design
    return {
        "rules": claims_v2.NAME,
        "design": {"max_pairs": d.max_pairs, "looks": d.looks, "step": d.step,
                   "look_pairs": list(d.sizes)},
        "done": study.done,
        "pairs_spent": study.pairs_spent(),
        "claims": {r.claim.key: r.verdict for r in study.claims},
        "units": [{"claim": u.claim, "unit": u.unit, "verdict": u.verdict,
                   "decided_at_look": u.decided_at, "pairs": u.stats.n,
                   "rejected": list(u.rejected),
                   "gain": None if u.gain is None else [round(g, 6) for g in u.gain]}
                  for r in study.claims for u in r.units],
        "populations": [{"population": p.population, "claim": p.claim, "pairs": p.pairs,
                         "looks_done": p.looks_done, "verdict": p.verdict,
                         "decided_at_look": p.decided_at, "running": p.running,
                         "to_add": p.to_add} for p in study.populations],
    }


def read_rows(run_dir: Path) -> list[dict]:
    """The trials of a run directory (its summary.csv), or none."""
    path = Path(run_dir) / "summary.csv"
    if not path.exists():
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))
