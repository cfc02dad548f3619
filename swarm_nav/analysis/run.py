"""A run directory as the report reads it: its config, run.json, trial rows and --verify
result, with the statistics, the paired comparison and the claims' verdicts computed once.

The model report.py formats and beyond.py pools (`Run.setting`: what a run simulates).
`Run.v2` is analysis v2 of the run (docs/RULES_V2.md): on its sequential design's looks when
it was run as a sequential study, else post hoc; `Run.relaying` the gains of can and
cardinality over the no-relaying floor random_walk_homing.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import yaml
from scipy import stats as sps

from swarm_nav.analysis import claims as claims_mod
from swarm_nav.analysis import claims_v2, sequential
from swarm_nav.analysis.claims import BASELINE, CANDIDATE, ClaimResult
from swarm_nav.analysis.claims_v2 import ClaimV2Result
from swarm_nav.analysis.paired import (
    PairedComparison,
    compare,
    compare_all,
    make_pairs,
    pair_key,
)
from swarm_nav.analysis.tables import algorithms_of, load_run
from swarm_nav.stats.summary import GroupSummary, summarize
from swarm_nav.stats.survival import Estimate

NO_RELAYING = "random_walk_homing"  # the no-relaying floor (docs/algorithms.md, "The floors")
SEQUENTIAL_FILE = "sequential.json"  # run_experiment.py --until-decided, after every look
POST_HOC = "post hoc (this run was not designed for v2)"

# Keys that say how much or how a run was run, not what was simulated: two runs that differ
# only in these simulate the same setting. placement.seed and placement.max_arrangements are
# not among them: each moves the F-robots of an (population, arrangement) index while its
# trial seed stays, so runs that differ in them hold no common pairs.
PROTOCOL_KEYS = ("name", "seed", "repeats", "populations", "algorithms", "runtime",
                 "controller.algorithm", "placement.arrangements")


def config_difference(mine: dict, theirs: dict, ignore: tuple[str, ...] = (),
                      ignore_prefixes: tuple[str, ...] = ("runtime.",)) -> dict[str, tuple]:
    """{key: (theirs, mine)} of the flat config keys (Run.flat) whose values differ, in key
    order, less the keys in `ignore` and those under `ignore_prefixes` (how a run ran)."""
    return {k: (theirs.get(k), mine.get(k)) for k in sorted(set(mine) | set(theirs))
            if mine.get(k) != theirs.get(k) and k not in ignore
            and not k.startswith(ignore_prefixes)}


def _flat(config: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in config.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flat(value, f"{name}."))
        else:
            out[name] = value
    return out


@dataclass
class Run:
    path: Path
    config: dict
    run_json: dict
    rows: list[dict]
    verify: dict | None = None  # DIR/verify.json, written by run_experiment.py --verify K
    groups: list[GroupSummary] = field(default_factory=list)
    comparisons: list[PairedComparison] = field(default_factory=list)
    claims: list[ClaimResult] = field(default_factory=list)

    @cached_property
    def v2(self) -> RunV2 | None:
        """Analysis v2 of this run (None: it does not compare can with cardinality)."""
        return evaluate_run_v2(self)

    @cached_property
    def relaying(self) -> list[RelayingCell]:
        """can and cardinality against the no-relaying floor, where the run has it."""
        return relaying_cells(self)

    @property
    def name(self) -> str:
        return str(self.config.get("name", self.path.name))

    @property
    def flat(self) -> dict:
        return _flat(self.config)

    @property
    def limit_s(self) -> float:
        return float(self.config["timing"]["time_limit_s"])

    @property
    def populations(self) -> list[int]:
        return sorted({r["population"] for r in self.rows})

    @property
    def algorithms(self) -> list[str]:
        return algorithms_of(self.rows)

    @property
    def compares(self) -> bool:
        return {BASELINE, CANDIDATE} <= set(self.algorithms)

    def setting(self, without: str = "") -> str:
        """What this run simulates, as one string: equal for runs of the same setting."""
        flat = {k: v for k, v in self.flat.items()
                if k != without and not any(k == p or k.startswith(p + ".")
                                            for p in PROTOCOL_KEYS)}
        return json.dumps(flat, sort_keys=True)

    def outcome_counts(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for r in self.rows:
            counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
        return counts

    @property
    def sessions(self) -> list[dict]:
        """run.json's sessions (one per run_experiment.py invocation, --resume adds one)."""
        return list(self.run_json.get("sessions") or [])

    @property
    def started(self) -> str:
        first = self.sessions[0] if self.sessions else self.run_json
        return str(first.get("started", "-"))

    def wall_times(self) -> tuple[float | None, float]:
        """(wall seconds of the sweep: the sum of its sessions' `wall_s` in run.json, None when
        one is missing; the sum of its trials' wall seconds)."""
        total = math.fsum(r["wall_duration_s"] or 0.0 for r in self.rows)
        walls = [x.get("wall_s") for x in self.sessions]
        return (None if not walls or None in walls else math.fsum(walls)), total

    def verify_text(self) -> str:
        """The --verify cross-check of the sweep (its DIR/verify.json), in a few words."""
        v = self.verify
        if not v:
            return "-"
        bad = [t["trial_id"] for t in v.get("trials", []) if not t.get("agree")]
        checked, sampled = v.get("checked", 0), len(v.get("sampled", []))
        if bad:
            text = f"MISMATCH in {len(bad)} of {checked}: {', '.join(bad)}"
        elif v.get("agree") is True and checked == sampled:  # older files: true, 0 checked
            text = f"{checked} of {sampled} agree"
        else:  # not all checked (an interrupt): no verdict, whatever the checked ones say
            text = f"{checked} of {sampled} checked, no verdict"
        return text + ("" if v.get("complete", True) else " (interrupted)")


@dataclass(frozen=True)
class RunV2:
    """Analysis v2 of a run. `design`: the sequential design it was run with (run.json's
    `sequential`, saved when the study started; else the design in DIR/sequential.json), None
    for a run that was not a sequential study: then one look at all its pairs, post hoc.
    Verdicts are replayed from the trials (the runner's own rule: the trials are the state);
    `saved` is DIR/sequential.json as the runner last wrote it."""

    design: sequential.Design | None
    claims: tuple[ClaimV2Result, ...]
    plan: sequential.StudyPlan | None
    saved: dict | None
    pairs_run: dict[int, int]  # can-cardinality pairs per population in the run
    secondary: dict[tuple[str, int | str], Estimate]  # RMST gain on the verdict's pairs

    @property
    def post_hoc(self) -> bool:
        return self.design is None

    def pairs_spent(self) -> int:
        return sum(self.pairs_run.values())

    def fixed_pairs(self) -> int | None:
        """The pairs a fixed design at max_pairs in every population would have run."""
        if self.design is None or self.plan is None:
            return None
        return self.design.max_pairs * len(self.plan.populations)

    def saved_agrees(self) -> bool | None:
        """Whether DIR/sequential.json is the replay's plan (None: no file or no design)."""
        if self.saved is None or self.plan is None:
            return None
        return json.loads(json.dumps(sequential.plan_json(self.plan))) == self.saved

    def unit_pairs_run(self, unit: int | str) -> int:
        if unit == claims_v2.POOL:
            return sum(n for p, n in self.pairs_run.items() if p in claims_v2.POOL_C)
        return self.pairs_run.get(int(unit), 0)


@dataclass(frozen=True)
class RelayingCell:
    """At one population: an algorithm that relays (can, cardinality) against the floor that
    uses nothing relayed (random_walk_homing), paired. `gain`: 1 - exp(-mean log(T_floor /
    T_algorithm)) with a 95 % Student interval on the mean (timeouts at the limit; v2's effect
    scale, no verdict); `rmst_gain`: paired.py's relative gain of the restricted means."""

    algorithm: str
    population: int
    pairs: int
    gain: Estimate
    rmst_gain: Estimate
    floor_success: float | None
    success: float | None


def log_ratio_gain(d: np.ndarray) -> Estimate:
    """The gain 1 - exp(-mean d) of paired log ratios d with its 95 % t interval."""
    if d.size == 0:
        return Estimate(None, None, None)
    theta = float(d.mean())
    if d.size < 2:
        return Estimate(claims_v2.gain_of_theta(theta), None, None)
    half = float(sps.t.ppf(0.975, d.size - 1)) * float(d.std(ddof=1)) / math.sqrt(d.size)
    return Estimate(*(claims_v2.gain_of_theta(x) for x in (theta, theta - half, theta + half)))


def _saved_design(run_json: dict, saved: dict | None) -> sequential.Design | None:
    design = run_json.get("sequential") or (saved or {}).get("design")
    if not design:
        return None
    return sequential.Design(int(design["max_pairs"]), int(design["looks"]),
                             int(design.get("step", 1)))


def first_pairs_rows(rows: list[dict], population: int, limit_s: float, n: int) -> list[dict]:
    """The population's can and cardinality rows of its first n pairs in run order."""
    pairs = sorted(make_pairs(rows, BASELINE, CANDIDATE, population, limit_s),
                   key=lambda p: claims_v2.run_order(p.key))[:n]
    keys = {p.key for p in pairs}
    return [r for r in rows if r["algorithm"] in (BASELINE, CANDIDATE)
            and int(r["population"]) == population and pair_key(r) in keys]


def evaluate_run_v2(run: Run) -> RunV2 | None:
    if not run.compares:
        return None
    saved_file = run.path / SEQUENTIAL_FILE
    saved = json.loads(saved_file.read_text()) if saved_file.is_file() else None
    design = _saved_design(run.run_json, saved)
    plan = None
    if design is not None:
        populations = run.config.get("populations") or run.populations
        plan = sequential.plan(run.rows, run.limit_s, design, populations)
        claims = plan.claims
    else:
        claims = tuple(claims_v2.evaluate_v2(run.rows, run.limit_s))
    pairs_run = {c.population: c.n_pairs for c in run.comparisons}
    by_population = {c.population: c for c in run.comparisons}
    secondary: dict[tuple[str, int | str], Estimate] = {}
    for result in claims:
        for u in result.units:
            if u.unit == claims_v2.POOL or u.stats.n == 0:
                continue
            n = int(u.unit)
            if u.stats.n == pairs_run.get(n):
                secondary[(u.claim, n)] = by_population[n].relative_gain
            else:
                rows = first_pairs_rows(run.rows, n, run.limit_s, u.stats.n)
                secondary[(u.claim, n)] = compare(rows, BASELINE, CANDIDATE, n,
                                                  run.limit_s).relative_gain
    return RunV2(design, claims, plan, saved, pairs_run, secondary)


def relaying_cells(run: Run) -> list[RelayingCell]:
    """can and cardinality against random_walk_homing at every population that has both."""
    out = []
    algorithms = set(run.algorithms)
    if NO_RELAYING not in algorithms:
        return out
    for n in run.populations:
        for algorithm in (BASELINE, CANDIDATE):
            if algorithm not in algorithms:
                continue
            units = claims_v2.unit_pairs(run.rows, n, run.limit_s, NO_RELAYING, algorithm)
            if units.n == 0:
                continue
            c = compare(run.rows, NO_RELAYING, algorithm, n, run.limit_s)
            out.append(RelayingCell(algorithm, n, units.n, log_ratio_gain(units.log_ratio),
                                    c.relative_gain, c.baseline_success, c.candidate_success))
    return out


def load(path: str | os.PathLike[str]) -> Run:
    run_dir = Path(path)
    config_file = run_dir / "config.yaml"
    if not config_file.is_file():
        raise FileNotFoundError(f"{run_dir}: no config.yaml (not a run directory)")
    config = yaml.safe_load(config_file.read_text()) or {}
    run_file = run_dir / "run.json"
    run_json = json.loads(run_file.read_text()) if run_file.is_file() else {}
    verify_file = run_dir / "verify.json"  # swarm_nav.experiment.verify.VERIFY_FILE
    verify = json.loads(verify_file.read_text()) if verify_file.is_file() else None
    run = Run(run_dir, config, run_json, load_run(run_dir), verify)
    run.groups = summarize(run.rows, run.limit_s)
    if run.compares:
        run.comparisons = compare_all(run.rows, BASELINE, CANDIDATE, run.limit_s)
        run.claims = claims_mod.evaluate(run.comparisons)
    return run
