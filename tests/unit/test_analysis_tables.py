"""Table I per arrangement, and reading a run directory's results."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from swarm_nav.analysis import tables


def trial(algorithm: str, population: int, arrangement: int, repeat: int,
          time_s: float | None, outcome: str | None = None) -> dict:
    return {
        "trial_id": f"{algorithm}-n{population:02d}-a{arrangement:02d}-r{repeat:02d}",
        "algorithm": algorithm, "population": population, "arrangement": arrangement,
        "repeat": repeat, "outcome": outcome or ("reached" if time_s is not None else "timeout"),
        "time_to_target_s": time_s, "d_path_length_m": None,
    }


ROWS = [
    trial("cardinality", 6, 0, 0, 198.27), trial("cardinality", 6, 0, 1, 198.46),
    trial("cardinality", 6, 1, 0, 197.84), trial("cardinality", 6, 1, 1, None),
    trial("can", 6, 0, 0, 190.0), trial("can", 6, 0, 1, None, "error"),
    trial("can", 6, 1, 0, 185.5), trial("can", 6, 1, 1, 186.5),
    trial("cardinality", 4, 0, 0, 300.0),
]


def test_letters_name_arrangements_and_runs() -> None:
    assert [tables.letter(i) for i in (0, 1, 25, 26, 27, 51, 52)] == [
        "A", "B", "Z", "AA", "AB", "AZ", "BA"]


def test_arrangement_table_rows_columns_and_cells() -> None:
    table = tables.arrangement_table(ROWS)
    assert table.columns == [
        "population", "arrangement", "configuration",
        "can run A", "can run B", "can mean (s)", "can reached",
        "cardinality run A", "cardinality run B", "cardinality mean (s)", "cardinality reached",
    ]
    assert [(r[0], r[1], r[2]) for r in table.rows] == [(4, 0, "A"), (6, 0, "A"), (6, 1, "B")]
    by_key = {(r[0], r[1]): dict(zip(table.columns, r, strict=True)) for r in table.rows}
    six_a = by_key[(6, 0)]
    assert six_a["cardinality run A"] == 198.27 and six_a["cardinality run B"] == 198.46
    assert six_a["cardinality mean (s)"] == pytest.approx((198.27 + 198.46) / 2)
    assert six_a["cardinality reached"] == "2/2"
    assert six_a["can run B"] == "error"
    assert six_a["can mean (s)"] == 190.0 and six_a["can reached"] == "1/2"
    six_b = by_key[(6, 1)]
    assert six_b["cardinality run B"] == "timeout"
    assert six_b["cardinality mean (s)"] == 197.84
    four = by_key[(4, 0)]
    assert four["can run A"] == "" and four["can mean (s)"] is None and four["can reached"] == "0/0"
    assert four["cardinality run B"] == ""
    assert four["cardinality reached"] == "1/1"


def test_csv_and_markdown(tmp_path: Path) -> None:
    table = tables.arrangement_table(ROWS)
    with open(tables.write_csv(table, tmp_path / "t.csv"), newline="") as fh:
        read = list(csv.reader(fh))
    assert read[0] == table.columns
    assert len(read) == 1 + len(table.rows)
    assert read[2][table.columns.index("cardinality run A")] == "198.27"
    md = tables.to_markdown(table, "caption").splitlines()
    assert md[0] == "caption"
    body = [line for line in md if line.startswith("| ")]
    assert len(body) == 1 + len(table.rows)  # header + rows
    mean = f"{(198.27 + 198.46) / 2:.2f}"
    assert f"| 6 | 0 | A | 190.00 | error | 190.00 | 1/2 | 198.27 | 198.46 | {mean} | 2/2 |" in md


def test_load_run_merges_summary_and_trial_files(tmp_path: Path) -> None:
    fields = ["trial_id", "algorithm", "population", "arrangement", "repeat", "seed", "outcome",
              "time_to_target_s"]
    with open(tmp_path / "summary.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        for row in ROWS[:2]:
            writer.writerow({**row, "seed": 1, "time_to_target_s": row["time_to_target_s"]})
    for row in ROWS[:3]:  # the third is not in summary.csv (an interrupted sweep)
        d = tmp_path / "trials" / row["trial_id"]
        d.mkdir(parents=True)
        (d / "trial.json").write_text(json.dumps({**row, "d_path_length_m": 1.5}))
    rows = tables.load_run(tmp_path)
    assert {r["trial_id"] for r in rows} == {r["trial_id"] for r in ROWS[:3]}
    assert all(r["d_path_length_m"] == 1.5 for r in rows)
    times = {r["trial_id"]: r["time_to_target_s"] for r in rows}
    assert times == {r["trial_id"]: r["time_to_target_s"] for r in ROWS[:3]}


def test_load_run_without_results(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        tables.load_run(tmp_path)
