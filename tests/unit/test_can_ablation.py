"""bench/can_ablation.py pairs every departure with the faithful default through
swarm_nav/analysis/paired.py: one rule for error trials (a pair with one is left out, never
entered at the limit) and paired.py's interval; its --config runs a study config's trials."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from swarm_nav.analysis.paired import compare

REPO = Path(__file__).resolve().parents[2]
LIMIT = 600.0


def load_bench():
    spec = importlib.util.spec_from_file_location("can_ablation", REPO / "bench" /
                                                  "can_ablation.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["can_ablation"] = module
    spec.loader.exec_module(module)
    return module


bench = load_bench()
HOLD = "hold 10 s"


def trial(setting: str, repeat: int, outcome: str, time_s: float) -> dict:
    return {"algorithm": "can", "setting": setting, "population": 4, "arrangement": 0,
            "repeat": repeat, "seed": 100 + repeat, "outcome": outcome, "time_s": time_s,
            "limit_s": LIMIT}


# Six pairs: a timeout on the departure's side (entered at the limit), and one departure trial
# that ended in error after 30 s of simulated time.
FAITHFUL = [trial("faithful", r, "reached", t)
            for r, t in enumerate((100.0, 150.0, 200.0, 120.0, 90.0, 300.0))]
DEPARTED = [trial(HOLD, 0, "reached", 130.0), trial(HOLD, 1, "reached", 140.0),
            trial(HOLD, 2, "timeout", LIMIT), trial(HOLD, 3, "reached", 180.0),
            trial(HOLD, 4, "reached", 95.0), trial(HOLD, 5, "error", 30.0)]
EXPECTED = {("can", s, 4): 6 for s in bench.SETTINGS}


def cell(rows: list[dict], setting: str) -> dict:
    return next(r for r in rows if r["setting"].startswith(setting))


def test_an_error_trial_leaves_its_pair_out_and_the_interval_is_paired_pys() -> None:
    rows = bench.summarise(FAITHFUL + DEPARTED, EXPECTED)
    hold = cell(rows, HOLD)
    kept = [(d["time_s"], f["time_s"]) for d, f in zip(DEPARTED[:5], FAITHFUL[:5], strict=True)]
    diffs = [d - f for d, f in kept]
    assert (hold["n"], hold["errors"]) == (5, 1)
    assert hold["paired_diff_s"] == pytest.approx(sum(diffs) / 5)  # (30-10+400+60+5)/5 = 97
    # the earlier rule (the error at the limit) would have given a different mean
    assert hold["paired_diff_s"] != pytest.approx((sum(diffs) + LIMIT - 300.0) / 6)
    reference = compare(bench.paired_rows(FAITHFUL + DEPARTED), HOLD, "faithful", 4, LIMIT)
    assert (hold["ci_low_s"], hold["ci_high_s"]) == (reference.difference_s.low,
                                                     reference.difference_s.high)
    assert hold["ci_low_s"] < hold["paired_diff_s"] < hold["ci_high_s"]
    assert hold["success_rate"] == pytest.approx(4 / 5)  # the timeout, among the pairs
    assert hold["mean_time_successes_s"] == pytest.approx((130 + 140 + 180 + 95) / 4)
    faithful = cell(rows, "faithful")
    assert (faithful["n"], faithful["errors"], faithful["paired_diff_s"]) == (6, 0, None)
    assert hold["complete"] and faithful["complete"]


def test_the_table_shows_the_errors_and_a_partial_cell() -> None:
    rows = bench.summarise(FAITHFUL + DEPARTED[:3], EXPECTED)
    table = bench.markdown(rows)
    line = next(x for x in table.splitlines() if HOLD in x)
    assert "| 4 | 3 (partial) | 0 |" in line, line
    assert "| errors |" in table.splitlines()[0]


def test_config_gives_the_decisive_ablation_its_trials() -> None:
    specs = bench.specs_from_config(REPO / "config" / "decisive" / "can_ablation_2.53.yaml")
    assert {s.population for s in specs} == {4, 6, 9, 12}
    assert {s.world.arena.side_m for s in specs} == {2.53}
    assert {s.world.medium.ir_range_m for s in specs} == {0.40}
    for n in (4, 6, 9, 12):
        for algorithm in bench.ALGORITHMS:
            mine = [s for s in specs if s.population == n and s.algorithm == algorithm]
            assert len(mine) == 32, (n, algorithm, len(mine))  # 8 repeats x 4 arrangements


def test_a_config_with_other_algorithms_is_refused(tmp_path) -> None:
    out = [tmp_path / name for name in ("t.md", "t.csv", "t_trials.csv")]
    code = bench.main(["--config", str(REPO / "config" / "decisive" / "paper_2.53.yaml"),
                       "--report-only", "--out", str(out[0]), "--csv", str(out[1]),
                       "--trials-csv", str(out[2])])
    assert code == 2
    assert not any(p.exists() for p in out)
