"""The report's crowding section: per algorithm and population, from summary.csv's crowding
columns, with numbers chosen so that every cell is known in advance."""

from __future__ import annotations

import csv

from test_report import OVERRIDES, study_times, write_run

from swarm_nav.analysis import report
from swarm_nav.analysis.run import load
from swarm_nav.analysis.sections.crowding import crowding_table
from swarm_nav.experiment.sweep import CSV_FIELDS


def add_crowding(run_dir, per_trial: dict[str, dict]) -> None:
    """Give every trial of an algorithm the same crowding columns."""
    path = run_dir / "summary.csv"
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for row in rows:
        row.update(per_trial[row["algorithm"]])
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=CSV_FIELDS)
        writer.writeheader()
        writer.writerows(rows)


CAN = {"robot_contacts": 2, "robot_avoidances": 6, "wall_avoidances": 3, "corrective_moves": 0,
       "d_walk_share": 0.5, "d_avoid_share": 0.1, "d_steer_share": 0.4}
CARD = {"robot_contacts": 4, "robot_avoidances": 10, "wall_avoidances": 1, "corrective_moves": 8,
        "d_walk_share": 0.2, "d_avoid_share": 0.3, "d_steer_share": 0.5}


def test_crowding_rates_per_minute_and_mean_shares(tmp_path) -> None:
    times = study_times()
    run_dir = write_run(tmp_path / "run", OVERRIDES, times)
    add_crowding(run_dir, {"can": CAN, "cardinality": CARD})
    run = load(run_dir)
    table = crowding_table(run.rows)
    lines = {tuple(cell.strip() for cell in line.strip("|").split("|")[:2]): line
             for line in table.splitlines()[2:]}
    minutes = sum(r["sim_duration_s"] for r in run.rows
                  if (r["algorithm"], r["population"]) == ("cardinality", 11)) / 60
    cells = [c.strip() for c in lines[("cardinality", "11")].strip("|").split("|")]
    assert cells[2] == "12"
    assert cells[3] == f"{12 * 4 / minutes:.2f}"  # contacts per minute
    assert cells[4] == f"{12 * 10 / minutes:.2f}"
    assert cells[5] == f"{12 * 1 / minutes:.2f}"
    assert cells[6] == f"{12 * 8 / minutes:.2f}"
    assert cells[7:] == ["20 %", "30 %", "50 %"]
    # One line per (algorithm, population), populations in order, can before cardinality.
    assert list(lines) == [(a, str(n)) for n in (4, 7, 11) for a in ("can", "cardinality")]
    out = report.write_report([run_dir], tmp_path / "report.md")["report"]
    assert "## Crowding: what claim (c)'s congestion is made of" in out.read_text()


def test_no_crowding_columns_no_section(tmp_path) -> None:
    run_dir = write_run(tmp_path / "old", OVERRIDES, study_times())
    run = load(run_dir)
    assert crowding_table(run.rows) == ""
    assert "## Crowding" not in report.write_report(
        [run_dir], tmp_path / "report.md")["report"].read_text()
