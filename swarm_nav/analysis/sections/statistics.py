"""The statistics of a run's cells (per algorithm and population), the paired comparison of
cardinality against can, and Table I (per arrangement and run at the paper's six robots)."""

from __future__ import annotations

from collections.abc import Sequence

from swarm_nav.analysis.claims import BASELINE, CANDIDATE
from swarm_nav.analysis.markdown import (
    fmt_estimate,
    fmt_number,
    fmt_p,
    fmt_percent,
    md_table,
)
from swarm_nav.analysis.paired import PRECISION_HALF_WIDTH, pairs_for_half_width
from swarm_nav.analysis.paper import TABLE_I_POPULATION, TABLE_I_S
from swarm_nav.analysis.run import Run
from swarm_nav.analysis.tables import arrangement_table, letter, to_markdown
from swarm_nav.stats.summary import GroupSummary
from swarm_nav.stats.survival import Estimate


def stats_table(run: Run) -> str:
    return groups_table(run.groups)


def groups_table(groups: Sequence[GroupSummary]) -> str:
    header = ["algorithm", "robots", "n", "reached", "timeout", "error",
              "success [Wilson 95 %]", "mean of reached (s) [t 95 %]", "RMST (s) [95 %]",
              "KM median (s) [95 %]", "interrupted (not counted)"]
    rows = []
    for g in groups:
        low, high = g.success_ci95
        t = g.time_to_target
        rows.append([
            g.algorithm, g.population, g.trials, g.reached, g.timeouts, g.errors,
            f"{100 * g.success_rate:.0f} % [{100 * low:.0f}, {100 * high:.0f}]",
            fmt_estimate(Estimate(t.mean, t.low, t.high)),
            fmt_estimate(g.survival.rmst) if g.survival else "-",
            fmt_estimate(g.survival.median) if g.survival and g.survival.median.value is not None
            else "not reached",
            g.interrupted or "",
        ])
    return md_table(header, rows)


def paired_table(run: Run) -> str:
    header = ["robots", "pairs", "both timed out", f"{BASELINE} (s)", f"{CANDIDATE} (s)",
              f"difference {BASELINE} - {CANDIDATE} (s) [95 %]", "relative gain [95 %]",
              "Wilcoxon p (n)",
              f"pairs for a +-{100 * PRECISION_HALF_WIDTH:g} % interval (est.)"]
    rows = []
    for c in run.comparisons:
        needed = pairs_for_half_width(c.n_pairs, c.relative_gain)
        rows.append([c.population, c.n_pairs, c.both_censored, fmt_number(c.baseline_mean_s),
                     fmt_number(c.candidate_mean_s), fmt_estimate(c.difference_s),
                     fmt_percent(c.relative_gain),
                     f"{fmt_p(c.wilcoxon_p)} ({c.wilcoxon_n})",
                     "-" if needed is None else str(needed)])
    return md_table(header, rows)



def table1_section(run: Run) -> str:
    """The paper's Table I beside this run's: every arrangement and run at its population."""
    rows = [r for r in run.rows if r["population"] == TABLE_I_POPULATION]
    theirs = ", ".join(f"{a:.2f} / {b:.2f}" for a, b in TABLE_I_S)
    return (f"From `{run.path}`. The paper's Table I: {theirs} s for configurations A to "
            f"{letter(len(TABLE_I_S) - 1)}, runs A / B (its algorithm not stated). A run that "
            f"did not reach T shows its outcome.\n\n" + to_markdown(arrangement_table(rows)))
