"""Beyond the paper: adaptive judged against the better of can and cardinality, and
hoff_cardinality beside them, on trials pooled across runs of the same setting and seed
(analysis/beyond.py's rules); a table per setting, the goal's verdict, Fig. 4 with the new
algorithms and the map of adaptive's verdicts over the arena side."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from swarm_nav.analysis import beyond as beyond_mod
from swarm_nav.analysis.markdown import fmt_percent, fmt_rate, fmt_value, md_table
from swarm_nav.analysis.plots import plot_fig4, plot_sensitivity
from swarm_nav.analysis.run import Run, config_difference
from swarm_nav.analysis.sections.statistics import groups_table
from swarm_nav.stats.summary import summarize

BEYOND_MARK = {beyond_mod.BETTER: "▲", beyond_mod.NO_WORSE: "=",
               beyond_mod.NOT_SHOWN_WORSE: "≈", beyond_mod.WORSE: "▼",
               beyond_mod.INCONCLUSIVE: "?", beyond_mod.NOT_FEASIBLE: "n/f"}


# What never tells two pools' settings apart in their names (the side, IR range and seed are
# named anyway; the algorithms and populations are what a run covers, not its setting).
_NOT_NAMED = ("name", "seed", "algorithms", "populations", "arena.side_m", "medium.ir_range_m",
              "controller.algorithm")


def _pool_name(pool: beyond_mod.Pool, others: Sequence[beyond_mod.Pool] = ()) -> str:
    """The pool's arena side, IR range and seed, and whatever else of its setting differs from
    another pool's that shares those three (a noisy medium, the adaptive parameters)."""
    flat = pool.flat
    name = (f"arena side {fmt_value(flat.get('arena.side_m'))} m, IR range "
            f"{fmt_value(flat.get('medium.ir_range_m'))} m, seed {pool.runs[0].config.get('seed')}")
    shared = [o.flat for o in others if o is not pool and all(
        o.flat.get(k) == flat.get(k) for k in ("arena.side_m", "medium.ir_range_m"))
        and o.runs[0].config.get("seed") == pool.runs[0].config.get("seed")]
    differs = sorted({k for other in shared for k in config_difference(flat, other, _NOT_NAMED)})
    if differs:
        name += ", " + ", ".join(f"`{k}`={fmt_value(flat.get(k, '-'))}" for k in differs)
    return name


def beyond_section(runs: Sequence[Run], primary: Run | None, fig_dir: Path,
                   link_dir: str) -> tuple[str, list[Path]]:
    """adaptive against the better of can and cardinality, hoff_cardinality beside them, per
    setting (beyond.py's rules); ("", []) when no run has a new algorithm."""
    pools = beyond_mod.pools(runs)
    if not pools:
        return "", []
    pngs: list[Path] = []
    every: list[str] = []
    parts = [
        "The two algorithms beyond the paper (docs/algorithms.md): `adaptive` switches each "
        "robot between cardinality and can by the density it senses; `hoff_cardinality` is "
        "Hoff et al.'s beacon algorithm. Where a run of one of them simulates the same "
        "setting with the same seed as a run of can and cardinality (config/beyond/*.yaml "
        "repeat the reproduction configs so), their trials are pooled and paired: the same "
        "(population, arrangement, run) has the same robot seed and placement in both.\n",
        f"g is the paired relative gain of adaptive over a baseline (positive: adaptive "
        f"faster), [lo, hi] its 95 % interval, a timeout counted at the limit. Rules, fixed "
        f"in swarm_nav/analysis/beyond.py before any result of the new algorithms: at one "
        f"population, **better than both** when lo > 0 against can and against cardinality; "
        f"**worse** when hi < 0 against either (then worse than the better of the two); "
        f"otherwise no worse, **shown no worse** when also lo > "
        f"-{100 * beyond_mod.NON_INFERIORITY_MARGIN:g} % against both (non-inferiority at "
        f"a {100 * beyond_mod.NON_INFERIORITY_MARGIN:g} % margin), else **not shown worse** "
        f"(intervals too wide to tell). Not feasible and inconclusive as for the claims. The "
        f"goal (issue 13): no worse than the better baseline in every cell and better than "
        f"both in one or more: **met** when no cell is worse and one is better than both, "
        f"**not met** when a cell is worse, **partly met** when neither.\n"]
    body: list[str] = []
    map_cells: dict[tuple[str, float], dict] = {}
    for pool in pools:
        names = ", ".join(f"`{r.path}`" for r in pool.runs)
        body.append(f"### {_pool_name(pool, pools)}\n\nRuns pooled: {names}; algorithms: "
                    f"{', '.join(pool.algorithms)}.\n")
        if not pool.judged:
            body.append("No can and cardinality trials of this setting among the runs given: "
                        "adaptive is not judged here.\n")
        groups = summarize(pool.rows, pool.limit_s)
        success = {(g.algorithm, g.population): g.success_rate for g in groups}
        judged = beyond_mod.cells(pool) if pool.judged else []
        verdicts = {n: v for n, _, v in judged}
        populations = sorted({int(r["population"]) for r in pool.rows})
        header = ["robots", "success " + " / ".join(pool.algorithms)]
        keys = [(b, c) for c in beyond_mod.NEW_ALGORITHMS for b in beyond_mod.BASELINES
                if (b, c) in pool.comparisons]
        header += [f"gain of {c} over {b} [95 %] (pairs)" for b, c in keys]
        if pool.judged:
            header.append("adaptive: verdict")
        rows = []
        for n in populations:
            row = [n, " / ".join(fmt_rate(success.get((a, n))) for a in pool.algorithms)]
            for key in keys:
                cmp = pool.by_population(*key).get(n)
                row.append("-" if cmp is None
                           else f"{fmt_percent(cmp.relative_gain)} ({cmp.n_pairs})")
            if pool.judged:
                row.append(verdicts.get(n, "-"))
            rows.append(row)
        body.append(md_table(header, rows))
        every += list(verdicts.values())
        body += ["<details><summary>statistics per algorithm and population</summary>\n",
                 groups_table(groups), "</details>\n"]
        if any(r is primary for r in pool.runs) and len(populations) >= 2:
            setting = _pool_name(pool, pools).replace("`", "")
            png = plot_fig4(groups,
                            fig_dir / "beyond_fig4_time_vs_population.png",
                            title=f"{setting}\nrestricted mean time to target "
                                  f"(timeouts at {pool.limit_s:g} s), 95 % CI; reached/n")
            pngs.append(png)
            body.append(f"![Fig. 4 with the new algorithms]({link_dir}/{png.name})\n")
        if judged:
            side = float(pool.flat["arena.side_m"])
            rest = pool.runs[0].setting(without="arena.side_m")
            grid = map_cells.setdefault((rest, str(pool.runs[0].config.get("seed"))), {})
            for n, against, verdict in judged:
                grid.setdefault((side, n), (beyond_mod.stricter_baseline(against), verdict))
    counts = {v: every.count(v) for v in dict.fromkeys(every)}
    goal = beyond_mod.goal_verdict(every)
    parts.append(f"**Goal: {goal}** over {len(every)} cells ("
                 + (", ".join(f"{k} {v}" for k, v in counts.items()) or "none judged")
                 + ").\n")
    for grid in map_cells.values():
        if len({side for side, _ in grid}) < 2:
            continue
        name = f"beyond_{len(pngs) + 1}_adaptive_side_m.png"
        png = plot_sensitivity({k: c for k, (c, _) in grid.items()},
                               {k: BEYOND_MARK[v] for k, (_, v) in grid.items()},
                               "arena side (m)", fig_dir / name,
                               title="relative gain of adaptive over the better of can and "
                                     "cardinality (%, 95 % interval)\n▲ better than both, "
                                     "= shown no worse, ≈ not shown worse, ▼ worse, ? "
                                     "inconclusive, n/f not feasible")
        pngs.append(png)
        parts.append(f"![adaptive over the arena side]({link_dir}/{name})\n\nEach cell: the "
                     f"gain of adaptive over whichever of can and cardinality it gained least "
                     f"over there, and the cell's verdict.\n")
    return "\n".join(parts + body), pngs

