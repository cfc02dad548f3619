"""The paper's claims by v1's rules (analysis/claims.py): the verdicts, a section per claim
with its cells, every run's verdicts, and the sensitivity maps of runs that differ from each
other in one setting only (the arena side or the IR range). `claim_heading` writes a claim's
heading for v1 and v2 alike."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from swarm_nav.analysis import claims as claims_mod
from swarm_nav.analysis.claims import BASELINE, CANDIDATE
from swarm_nav.analysis.markdown import (
    fmt_estimate,
    fmt_p,
    fmt_percent,
    fmt_rate,
    fmt_value,
    md_table,
)
from swarm_nav.analysis.plots import plot_sensitivity
from swarm_nav.analysis.run import Run

SENSITIVITY_AXES = {"arena.side_m": "arena side (m)", "medium.ir_range_m": "IR range (m)"}
NOT_RUN = "No population of this range was run: inconclusive.\n"


def claim_heading(level: str, claim, verdict: str, rule: str, judged: bool) -> list[str]:
    """A claim's heading (`level`: "###", ...) with its verdict, the line of its rule under it,
    and when nothing of its range was run (`judged` False) the line that says so."""
    heading = f"{level} ({claim.key}) {claim.range_text}: **{verdict}**\n\n{rule}\n"
    return [heading] if judged else [heading, NOT_RUN]


def claim_sections(run: Run) -> str:
    parts = [f"g is the relative gain of {CANDIDATE} over {BASELINE} on their paired trials, "
             f"[lo, hi] its 95 % interval. A claim holds when its rule holds at every feasible "
             f"population of its range, does not hold when its rule does not hold at one or "
             f"more of them, and is inconclusive otherwise (also when none was run). A "
             f"population is not feasible when neither algorithm reached T in "
             f"{100 * claims_mod.FEASIBLE_SUCCESS:g} % of its pairs; one with fewer than "
             f"{claims_mod.MIN_PAIRS} pairs is inconclusive.\n"]
    for result in run.claims:
        claim = result.claim
        parts += claim_heading("###", claim, result.verdict,
                               f"The paper: \"{claim.text}\". Rule at one population: "
                               f"{claim.rule_text}.", bool(result.cells))
        if not result.cells:
            continue
        rows = [[c.population, c.n_pairs,
                 f"{fmt_rate(c.baseline_success)} / {fmt_rate(c.candidate_success)}",
                 fmt_percent(c.relative_gain), fmt_estimate(c.difference_s),
                 fmt_p(c.wilcoxon_p), v]
                for c, v in result.cells]
        parts.append(md_table(["robots", "pairs", f"success {BASELINE} / {CANDIDATE}",
                               "relative gain [95 %]", "difference (s) [95 %]", "Wilcoxon p",
                               "verdict"], rows))
    return "\n".join(parts)


def verdict_summary(run: Run) -> str:
    rows = []
    for result in run.claims:
        numbers = "; ".join(f"{c.population}: {fmt_percent(c.relative_gain)} ({v})"
                            for c, v in result.cells) or "no population run"
        rows.append([f"({result.claim.key})", result.claim.range_text,
                     f"**{result.verdict}**", numbers])
    return md_table(["claim", "populations", "verdict",
                   "relative gain of cardinality over can per population [95 %] (verdict)"],
                  rows)


def claims_by_run(runs: Sequence[Run]) -> str:
    rows = []
    for run in runs:
        if not run.claims:
            continue
        flat = run.flat
        rows.append([f"`{run.path}`", fmt_value(flat.get("arena.side_m")),
                     fmt_value(flat.get("medium.ir_range_m")),
                     f"{run.populations[0]}..{run.populations[-1]}"]
                    + [r.verdict for r in run.claims])
    return md_table(["run", "arena side (m)", "IR range (m)", "robots"]
                  + [f"({c.key}) {c.range_text}" for c in claims_mod.CLAIMS], rows)


CELL_MARK = {claims_mod.HOLDS: "✓", claims_mod.NOT_HOLDS: "✗", claims_mod.INCONCLUSIVE: "?",
             claims_mod.NOT_FEASIBLE: "n/f"}


def sensitivity_maps(runs: Sequence[Run], fig_dir: Path,
                     link_dir: str) -> list[tuple[str, Path]]:
    """One map per axis along which two or more runs differ in nothing else: (Markdown, PNG)."""
    parts: list[tuple[str, Path]] = []
    order = {id(r): i for i, r in enumerate(runs)}
    for key, label in SENSITIVITY_AXES.items():
        groups: dict[str, list[Run]] = {}
        for run in runs:
            if run.compares:
                groups.setdefault(run.setting(without=key), []).append(run)
        for members in groups.values():
            by_value: dict[float, Run] = {}
            for run in sorted(members, key=lambda r: (-len(r.populations), -len(r.rows),
                                                      order[id(r)])):
                by_value.setdefault(float(run.flat[key]), run)
            if len(by_value) < 2:
                continue
            cells, marks = {}, {}
            for value, run in by_value.items():
                for result in run.claims:
                    for cmp, verdict in result.cells:
                        cells[(value, cmp.population)] = cmp
                        marks[(value, cmp.population)] = (
                            f"{result.claim.key} {CELL_MARK[verdict]}")
                for cmp in run.comparisons:
                    cells.setdefault((value, cmp.population), cmp)
            name = f"sensitivity_{len(parts) + 1}_{key.split('.')[-1]}.png"
            png = plot_sensitivity(cells, marks, label, fig_dir / name,
                             title=f"relative gain of {CANDIDATE} over {BASELINE} (%, 95 % "
                                   f"interval)\nclaim (a) 6-9, (b) < 6, (c) > 9 robots: "
                                   f"✓ holds, ✗ does not hold, ? inconclusive, n/f not "
                                   f"feasible")
            used = ", ".join(f"{v:g}: `{r.path}`" for v, r in sorted(by_value.items()))
            parts.append((f"![sensitivity to the {label}]({link_dir}/{name})\n\n"
                          f"The {label} varies, nothing else ({used}). Each cell: the paired "
                          f"relative gain of {CANDIDATE} over {BASELINE} in % with its 95 % "
                          f"interval, and the verdict of the claim whose population range "
                          f"holds the cell (the rules of the claims section).\n", png))
    return parts

