"""The report's "beyond the paper" section: adaptive judged against the better of can and
cardinality on trials pooled across runs of the same setting and seed (analysis/beyond.py).

The runs are written as run_experiment.py writes them (test_report.write_run), with times
chosen so that each cell's verdict is known in advance.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_report import OVERRIDES, study_times, write_run

from swarm_nav.analysis import beyond, report
from swarm_nav.analysis.paired import PairedComparison
from swarm_nav.analysis.run import load
from swarm_nav.stats.survival import Estimate

NEW = ["populations=[4,7,11]", "timing.time_limit_s=600",
       "algorithms=[adaptive,hoff_cardinality]"]


def cmp(baseline: str, low: float, high: float, n: int = 20, success: float = 1.0
        ) -> PairedComparison:
    return PairedComparison(baseline, "adaptive", 5, n, 0, 200.0, 190.0, Estimate(10, 1, 20),
                            Estimate((low + high) / 2, low, high), 0.01, n, success, success)


@pytest.mark.parametrize(("can", "cardinality", "verdict"), [
    ((0.01, 0.2), (0.02, 0.3), beyond.BETTER),
    ((-0.05, 0.2), (0.02, 0.3), beyond.NO_WORSE),  # lo > -10 % against both
    ((-0.15, 0.2), (0.02, 0.3), beyond.NOT_SHOWN_WORSE),
    ((-0.3, -0.01), (0.02, 0.3), beyond.WORSE),  # one baseline faster, with 95 % confidence
    ((0.1, 0.3), (-0.4, -0.2), beyond.WORSE),
    ((0.0, 0.2), (0.02, 0.3), beyond.NO_WORSE),  # lo = 0 is not "better"
    ((-0.2, 0.0), (0.02, 0.3), beyond.NOT_SHOWN_WORSE),  # hi = 0 is not "worse"
])
def test_cell_rules(can, cardinality, verdict) -> None:
    assert beyond.cell_verdict([cmp("can", *can), cmp("cardinality", *cardinality)]) == verdict


def test_cells_that_cannot_be_judged() -> None:
    good = cmp("cardinality", 0.1, 0.2)
    assert beyond.cell_verdict([cmp("can", 0.1, 0.2, n=9), good]) == beyond.INCONCLUSIVE
    assert beyond.cell_verdict([cmp("can", 0.1, 0.2, success=0.4),
                                cmp("cardinality", 0.1, 0.2, success=0.4)]) == beyond.NOT_FEASIBLE
    assert beyond.cell_verdict([good]) == beyond.INCONCLUSIVE  # one baseline only


def test_goal() -> None:
    B, N, S, W = beyond.BETTER, beyond.NO_WORSE, beyond.NOT_SHOWN_WORSE, beyond.WORSE
    assert beyond.goal_verdict([B, N, S, beyond.NOT_FEASIBLE]) == beyond.MET
    assert beyond.goal_verdict([B, N, W]) == beyond.NOT_MET
    assert beyond.goal_verdict([N, S]) == beyond.PARTLY_MET
    assert beyond.goal_verdict([beyond.INCONCLUSIVE, beyond.NOT_FEASIBLE]) == beyond.INCONCLUSIVE
    assert beyond.goal_verdict([]) == beyond.INCONCLUSIVE


def adaptive_times(base: dict, rng: np.random.Generator, worse_at_11: bool) -> dict:
    """adaptive: 40 % faster than the better baseline at 4 robots, within +-1 % of it at 7,
    30 % slower at 11 (or within 1 % there too); hoff_cardinality: twice can's time."""
    best = {n: np.minimum(base[("can", n)], base[("cardinality", n)]) for n in (4, 7, 11)}
    times = {("adaptive", 4): list(best[4] * 0.6),
             ("adaptive", 7): list(best[7] * rng.uniform(0.99, 1.01, 12)),
             ("adaptive", 11): list(best[11] * (1.3 if worse_at_11
                                                else rng.uniform(0.99, 1.01, 12)))}
    times.update({("hoff_cardinality", n): list(np.array(base[("can", n)]) * 2.0)
                  for n in (4, 7, 11)})
    return times


def section(text: str) -> str:
    return text.split("## Beyond the paper", 1)[1].split("\n## ", 1)[0]


def verdict_column(block: str) -> dict[int, str]:
    rows = [line for line in block.splitlines() if line.startswith("| ") and
            line.split("|")[1].strip().isdigit()]
    return {int(r.split("|")[1]): r.split("|")[-2].strip() for r in rows}


def test_pooled_across_runs_with_the_known_verdicts(tmp_path: Path) -> None:
    rng = np.random.default_rng(4)
    base = study_times()
    main = write_run(tmp_path / "main", OVERRIDES, base)
    new = write_run(tmp_path / "new", NEW, adaptive_times(base, rng, worse_at_11=True))
    other_seed = write_run(tmp_path / "seed7", [*NEW, "seed=7"],
                           adaptive_times(base, rng, worse_at_11=False))
    out = tmp_path / "docs" / "R.md"
    written = report.write_report([main, new, other_seed], out)
    block = section(out.read_text())
    first, second = block.split("### ")[1:3]
    assert f"`{main}`, `{new}`" in first  # pooled: same setting, same seed
    assert verdict_column(first) == {4: beyond.BETTER, 7: beyond.NO_WORSE, 11: beyond.WORSE}
    assert "**Goal: not met** over 3 cells" in block
    # hoff_cardinality at twice can's time: a gain of -100 % over can, every pair
    row4 = next(line for line in first.splitlines() if line.startswith("| 4 |"))
    assert "-100.0 % [-100.0, -100.0] (12)" in row4
    # A run with another seed shares no pairs with can and cardinality: not judged.
    assert f"`{other_seed}`" in second and "adaptive is not judged here" in second
    assert "beyond_fig4_time_vs_population" in written  # the primary's setting: its Fig. 4


def test_goal_met_and_the_map_over_arena_sides(tmp_path: Path) -> None:
    rng = np.random.default_rng(5)
    runs = []
    for side in (2.0, 3.0):
        base = study_times(int(side))
        runs.append(write_run(tmp_path / f"main_{side}", [*OVERRIDES, f"arena.side_m={side}"],
                              base))
        runs.append(write_run(tmp_path / f"new_{side}", [*NEW, f"arena.side_m={side}"],
                              adaptive_times(base, rng, worse_at_11=False)))
    out = tmp_path / "R.md"
    written = report.write_report(runs, out)
    block = section(out.read_text())
    assert "**Goal: met** over 6 cells" in block
    for part in block.split("### ")[1:]:
        assert verdict_column(part)[4] == beyond.BETTER
        assert verdict_column(part)[11] in (beyond.NO_WORSE, beyond.NOT_SHOWN_WORSE)
    maps = [k for k in written if k.startswith("beyond_") and k.endswith("side_m")]
    assert len(maps) == 1 and written[maps[0]].is_file()
    assert f"({out.stem}_figures/{written[maps[0]].name})" in block


def test_no_section_without_a_new_algorithm(tmp_path: Path) -> None:
    main = write_run(tmp_path / "main", OVERRIDES, study_times())
    out = tmp_path / "R.md"
    report.write_report([main], out)
    assert "Beyond the paper" not in out.read_text()


@pytest.mark.parametrize("placement", ["placement.seed=5", "placement.max_arrangements=3"])
def test_runs_whose_placements_differ_are_not_pooled(tmp_path: Path, placement: str) -> None:
    # Both keys move the F-robots of an (population, arrangement) index while its trial seed
    # stays: pooling such runs would pair trials that did not start from the same placement.
    rng = np.random.default_rng(6)
    base = study_times()
    main = load(write_run(tmp_path / "main", OVERRIDES, base))
    same = load(write_run(tmp_path / "same", NEW, adaptive_times(base, rng, worse_at_11=False)))
    moved = load(write_run(tmp_path / "moved", [*NEW, placement],
                           adaptive_times(base, rng, worse_at_11=False)))
    members = [[r.path for r in p.runs] for p in beyond.pools([main, same, moved])]
    assert members == [[main.path, same.path], [moved.path]]


def test_pools_of_one_side_range_and_seed_are_told_apart_by_what_differs(tmp_path: Path) -> None:
    """Two settings with the same arena side, IR range and seed (the ideal medium and the
    e-puck board's, say) get headings that name what differs, not two equal headings."""
    rng = np.random.default_rng(7)
    base = study_times()
    runs = [write_run(tmp_path / "main", OVERRIDES, base),
            write_run(tmp_path / "new", NEW, adaptive_times(base, rng, worse_at_11=False)),
            write_run(tmp_path / "noisy", [*NEW, "medium.preset=epuck_irrb"],
                      adaptive_times(base, rng, worse_at_11=False))]
    out = tmp_path / "R.md"
    report.write_report(runs, out)
    headings = [line for line in section(out.read_text()).splitlines()
                if line.startswith("### ")]
    assert len(headings) == 2 and headings[0] != headings[1]
    assert headings[0].endswith(", `medium.preset`=none")
    assert headings[1].endswith(", `medium.preset`=epuck_irrb")
