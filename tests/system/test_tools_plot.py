"""swarm-nav plot on a real recorded sweep: Fig. 4, success rate and Table I."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from PIL import Image
from tools_runs import swarm_nav, sweep_run, tool_env

from swarm_nav.analysis.tables import letter


@pytest.fixture(scope="module")
def plotted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[dict], str]:
    run_dir = sweep_run(tmp_path_factory)
    done = swarm_nav(["plot", str(run_dir)], tool_env(tmp_path_factory.mktemp("plot_tools")))
    assert done.returncode == 0, done.stderr
    with open(run_dir / "summary.csv", newline="") as fh:
        summary = list(csv.DictReader(fh))
    return run_dir / "plots", summary, done.stdout


def test_plot_writes_its_four_files(plotted) -> None:
    plots, _, stdout = plotted
    names = ["time_vs_population.png", "success_vs_population.png", "arrangement_table.csv",
             "arrangement_table.md"]
    assert stdout.split() == [str(plots / n) for n in names]
    for name in names[:2]:
        with Image.open(plots / name) as image:
            assert image.format == "PNG" and image.size == (640, 420)


def test_table_has_a_row_per_population_and_arrangement(plotted) -> None:
    plots, summary, _ = plotted
    with open(plots / "arrangement_table.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    keys = sorted({(int(r["population"]), int(r["arrangement"])) for r in summary})
    assert [(int(r["population"]), int(r["arrangement"])) for r in rows] == keys
    assert [r["configuration"] for r in rows] == [letter(a) for _, a in keys]
    table = {(int(r["population"]), int(r["arrangement"])): r for r in rows}
    for trial in summary:  # every trial is one cell: its time, or its outcome
        row = table[(int(trial["population"]), int(trial["arrangement"]))]
        cell = row[f"{trial['algorithm']} run {letter(int(trial['repeat']))}"]
        if trial["outcome"] == "reached":
            assert float(cell) == pytest.approx(float(trial["time_to_target_s"]), abs=1e-9)
        else:
            assert cell == trial["outcome"]
    for (population, arrangement), row in table.items():
        for algorithm in {t["algorithm"] for t in summary}:
            mine = [t for t in summary if t["algorithm"] == algorithm
                    and int(t["population"]) == population
                    and int(t["arrangement"]) == arrangement]
            times = [float(t["time_to_target_s"]) for t in mine if t["outcome"] == "reached"]
            assert row[f"{algorithm} reached"] == f"{len(times)}/{len(mine)}"
            mean = row[f"{algorithm} mean (s)"]
            if times:
                assert float(mean) == pytest.approx(sum(times) / len(times), abs=1e-9)
            else:
                assert mean == ""


def test_markdown_table_matches_the_csv(plotted) -> None:
    plots, _, _ = plotted
    with open(plots / "arrangement_table.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    lines = [line for line in (plots / "arrangement_table.md").read_text().splitlines()
             if line.startswith("|")]
    assert lines[0] == "| " + " | ".join(rows[0]) + " |"
    assert len(lines) == 1 + 1 + len(rows) - 1  # header, rule, one line per row
