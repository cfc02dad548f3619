"""The plots of a run directory (`swarm-nav plot RUN_DIR`), into RUN_DIR/plots/:

- time_vs_population.png: the paper's Fig. 4, mean time for D to reach T against population,
  one line per algorithm, with the Student-t 95 % confidence band (stats.mean_ci95) over the
  trials that reached T (all arrangements and repeats of that population). A population whose
  trials never reached T has no point; one with a single success has a point and no band.
- success_vs_population.png: the fraction of trials that reached T, with Wilson 95 % intervals
  (a rate from a handful of trials is uncertain, and the Wilson interval stays inside [0, 1]).
- arrangement_table.csv / .md: the paper's Table I for every population (tables.py).

matplotlib's Agg canvas only: no display needed.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from swarm_nav.analysis.stats import MeanCI, mean_ci95
from swarm_nav.analysis.tables import (
    algorithms_of,
    arrangement_table,
    load_run,
    write_csv,
    write_markdown,
)

ALGORITHM_COLORS = {"random_walk": "#7f7f7f", "can": "#ff7f0e", "cardinality": "#1f77b4"}
Z95 = 1.959963984540054


@dataclass(frozen=True)
class GroupPoint:
    algorithm: str
    population: int
    trials: int
    reached: int
    time: MeanCI

    @property
    def success_rate(self) -> float:
        return self.reached / self.trials if self.trials else 0.0


def wilson_ci95(successes: int, trials: int) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 %)."""
    if trials <= 0:
        return (0.0, 1.0)
    p = successes / trials
    z2 = Z95 * Z95
    centre = (p + z2 / (2 * trials)) / (1 + z2 / trials)
    half = Z95 * math.sqrt(p * (1 - p) / trials + z2 / (4 * trials * trials)) / (1 + z2 / trials)
    # The interval always holds p itself (rounding could leave 1 - 1e-16 above p = 1).
    return (max(0.0, min(p, centre - half)), min(1.0, max(p, centre + half)))


def group_points(rows: Sequence[dict]) -> list[GroupPoint]:
    groups: dict[tuple[str, int], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["algorithm"], row["population"]), []).append(row)
    points = []
    for (algorithm, population), members in sorted(groups.items()):
        times = [r["time_to_target_s"] for r in members
                 if r["outcome"] == "reached" and r["time_to_target_s"] is not None]
        points.append(GroupPoint(algorithm, population, len(members), len(times),
                                 mean_ci95(times)))
    return points


def _figure() -> Figure:
    fig = Figure(figsize=(6.4, 4.2), dpi=100, layout="tight")
    FigureCanvasAgg(fig)
    return fig


def _populations_axis(ax, points: Sequence[GroupPoint]) -> None:
    populations = sorted({p.population for p in points})
    ax.set_xticks(populations)
    ax.set_xlabel("population (robots)")
    ax.grid(True, lw=0.3, alpha=0.6)


def plot_time_vs_population(points: Sequence[GroupPoint], out: str | os.PathLike[str],
                            title: str = "") -> Path:
    fig = _figure()
    ax = fig.add_subplot(1, 1, 1)
    for algorithm in algorithms_of([{"algorithm": p.algorithm} for p in points]):
        mine = [p for p in points if p.algorithm == algorithm and p.time.mean is not None]
        if not mine:
            continue
        color = ALGORITHM_COLORS.get(algorithm)
        xs = [p.population for p in mine]
        ax.plot(xs, [p.time.mean for p in mine], "o-", color=color, label=algorithm, lw=1.6)
        banded = [p for p in mine if p.time.low is not None]
        if banded:
            ax.fill_between([p.population for p in banded], [p.time.low for p in banded],
                            [p.time.high for p in banded], color=color, alpha=0.2, lw=0)
        for p in mine:
            ax.annotate(f"{p.reached}/{p.trials}", (p.population, p.time.mean), fontsize=6,
                        textcoords="offset points", xytext=(4, 4), color=color)
    _populations_axis(ax, points)
    ax.set_ylabel("time for D to reach T (s)")
    ax.set_title(title or "time to target (mean of reached trials, 95 % CI; label: reached/run)",
                 fontsize=9)
    if ax.lines:
        ax.legend(fontsize=8)
    path = Path(out)
    fig.savefig(path)
    return path


def plot_success_vs_population(points: Sequence[GroupPoint], out: str | os.PathLike[str],
                               title: str = "") -> Path:
    fig = _figure()
    ax = fig.add_subplot(1, 1, 1)
    algorithms = algorithms_of([{"algorithm": p.algorithm} for p in points])
    # Side by side so the intervals of different algorithms do not hide each other.
    offsets = {a: (i - (len(algorithms) - 1) / 2) * 0.08 for i, a in enumerate(algorithms)}
    for algorithm in algorithms:
        mine = [p for p in points if p.algorithm == algorithm]
        rates = [p.success_rate for p in mine]
        intervals = [wilson_ci95(p.reached, p.trials) for p in mine]
        xs = [p.population + offsets[algorithm] for p in mine]
        ax.errorbar(xs, rates, yerr=[[r - lo for r, (lo, _) in zip(rates, intervals, strict=True)],
                                     [hi - r for r, (_, hi) in zip(rates, intervals, strict=True)]],
                    fmt="o-", color=ALGORITHM_COLORS.get(algorithm), capsize=3, lw=1.4,
                    label=algorithm)
    _populations_axis(ax, points)
    ax.set_ylim(-0.03, 1.05)
    ax.set_ylabel("success rate (D reached T)")
    ax.set_title(title or "success rate (Wilson 95 % interval)", fontsize=9)
    if points:
        ax.legend(fontsize=8)
    path = Path(out)
    fig.savefig(path)
    return path


TABLE_CAPTION = ("Time to target (s) per arrangement (configuration) and run, as in the "
                 "paper's Table I; a run that did not reach T shows its outcome.")


def make_plots(run_dir: str | os.PathLike[str], out_dir: str | os.PathLike[str] | None = None
               ) -> dict[str, Path]:
    rows = load_run(run_dir)
    out = Path(out_dir) if out_dir else Path(run_dir) / "plots"
    out.mkdir(parents=True, exist_ok=True)
    points = group_points(rows)
    table = arrangement_table(rows)
    return {
        "time_vs_population": plot_time_vs_population(points, out / "time_vs_population.png"),
        "success_vs_population": plot_success_vs_population(
            points, out / "success_vs_population.png"),
        "arrangement_table_csv": write_csv(table, out / "arrangement_table.csv"),
        "arrangement_table_md": write_markdown(table, out / "arrangement_table.md",
                                               TABLE_CAPTION),
    }
