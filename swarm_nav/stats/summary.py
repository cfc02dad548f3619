"""Summary statistics of a sweep: per (algorithm, population), the success rate with its Wilson
95 % interval, the mean time to target over the trials that reached T with its Student-t 95 %
interval (intervals.py) and, given the time limit, the censored-time statistics of
`survival.py`. The sweep prints it (summary.txt), the plots and the report build on it.

`trials` counts the trials that ran to an outcome: reached, timeout or error (a runtime failure,
a failure of the trial in the success rate). An `interrupted` trial is neither a success nor a
failure: it is only counted apart. The censored-time statistics take the trials with a time:
`reached` (an event at the time to target) and `timeout` (right-censored at the time limit).

scipy is imported when first needed: the sweep imports this module before its trials start,
and scipy.stats would add about half a second to every run_experiment.py start (20 s on a
loaded machine); survival.py, which needs it, is imported only when the time limit is given.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from swarm_nav.stats.intervals import MeanCI, mean_ci95, wilson_ci95

if TYPE_CHECKING:
    from swarm_nav.stats.survival import SurvivalSummary

@dataclass(frozen=True)
class GroupSummary:
    """One (algorithm, population) cell. `trials` counts the trials that ran to an outcome
    (reached, timeout or error); interrupted ones are neither successes nor failures and are
    only counted apart."""

    algorithm: str
    population: int
    trials: int
    reached: int
    errors: int
    time_to_target: MeanCI  # over the trials that reached T
    timeouts: int = 0
    interrupted: int = 0
    survival: SurvivalSummary | None = None  # reached and timeouts, given the time limit

    @property
    def success_rate(self) -> float:
        return self.reached / self.trials if self.trials else 0.0

    @property
    def success_ci95(self) -> tuple[float, float]:
        return wilson_ci95(self.reached, self.trials)

    def as_row(self) -> dict:
        t = self.time_to_target
        low, high = self.success_ci95
        row = {
            "algorithm": self.algorithm, "population": self.population, "trials": self.trials,
            "reached": self.reached, "timeouts": self.timeouts, "errors": self.errors,
            "interrupted": self.interrupted,
            "success_rate": round(self.success_rate, 4),
            "success_ci95_low": round(low, 4), "success_ci95_high": round(high, 4),
            "mean_time_to_target_s": t.mean, "ci95_low_s": t.low, "ci95_high_s": t.high,
            "std_s": t.std,
        }
        if self.survival is not None:
            row.update(self.survival.as_row())
        return row


def _time(row: dict) -> float | None:
    value = row.get("time_to_target_s")
    return None if value is None or value == "" else float(value)


def summarize(rows: Iterable[dict], time_limit_s: float | None = None) -> list[GroupSummary]:
    """Group trial rows by (algorithm, population). The mean is over reached trials; with the
    time limit, the survival statistics treat a timeout as censored there."""
    groups: dict[tuple[str, int], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["algorithm"], int(row["population"])), []).append(row)
    out = []
    for (algorithm, population), members in sorted(groups.items()):
        outcomes = [r["outcome"] for r in members]
        times = [_time(r) for r in members if r["outcome"] == "reached" and _time(r) is not None]
        interrupted = outcomes.count("interrupted")
        timeouts = outcomes.count("timeout")
        survival = None
        if time_limit_s is not None:
            from swarm_nav.stats.survival import survival_summary

            survival = survival_summary(times, timeouts, time_limit_s)
        out.append(GroupSummary(
            algorithm, population, len(members) - interrupted, len(times),
            outcomes.count("error"), mean_ci95(times), timeouts=timeouts,
            interrupted=interrupted, survival=survival))
    return out


def format_table(summaries: Sequence[GroupSummary]) -> str:
    # 12 columns for the algorithm (the built-ins' names), wider for a plugin's longer name.
    width = max([12, *(len(s.algorithm) for s in summaries)])
    header = f"{'algorithm':<{width}} {'pop':>3} {'trials':>6} {'success':>8} " \
             f"{'mean T (s)':>10} {'95% CI (s)':>21} {'timeout':>7} {'error':>5}"
    lines = [header, "-" * len(header)]
    for s in summaries:
        t = s.time_to_target
        mean = f"{t.mean:10.1f}" if t.mean is not None else f"{'-':>10}"
        ci = f"[{t.low:8.1f}, {t.high:8.1f}]" if t.low is not None else f"{'-':>21}"
        rate = f"{100 * s.success_rate:7.0f}%" if s.trials else f"{'-':>8}"
        lines.append(f"{s.algorithm:<{width}} {s.population:>3} {s.trials:>6} {rate} {mean} "
                     f"{ci:>21} {s.timeouts:>7} {s.errors:>5}")
    interrupted = sum(s.interrupted for s in summaries)
    if interrupted:
        lines.append(f"{interrupted} trial(s) interrupted: not counted above; "
                     f"`run_experiment.py --resume DIR` runs them")
    return "\n".join(lines)
