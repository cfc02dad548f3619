"""The reproduction report from run directories whose numbers are known, and the study configs.

The run directories here are written the way run_experiment.py writes them (config.yaml from
the validated config, run.json, summary.csv), with trial times chosen so that each claim's
verdict is known in advance. tests/system/test_tools_report.py runs the verb on a real sweep.
"""

from __future__ import annotations

import csv
import json
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from swarm_nav.analysis import paper, report
from swarm_nav.analysis.claims import HOLDS
from swarm_nav.analysis.sections.settings import setup_link
from swarm_nav.experiment.config import load_experiment
from swarm_nav.experiment.sweep import CSV_FIELDS, trial_specs

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / "config"


# The code two sessions ran (core/provenance.py code_identity), the second from a changed tree.
CODE_A = {"version": "0.1.0", "sources": "a" * 64, "git": {"commit": "1" * 40, "dirty": False}}
CODE_B = {"version": "0.1.0", "sources": "b" * 64, "git": {"commit": "2" * 40, "dirty": True}}


def write_run(run_dir: Path, overrides: list[str], times: dict[tuple[str, int], list],
              repeats: int | dict[int, int] = 3, run_json: dict | None = None) -> Path:
    """A run directory: times[(algorithm, population)] = one time (or None: a timeout) per
    (arrangement, repeat) in order, 4 arrangements x `repeats` (3, or per population);
    `run_json`: more keys of run.json (a sequential study's design)."""
    experiment = load_experiment(CONFIG / "smoke.yaml", overrides)
    run_dir.mkdir(parents=True)
    (run_dir / "config.yaml").write_text(yaml.safe_dump(experiment.resolved, sort_keys=False))
    (run_dir / "run.json").write_text(json.dumps({
        "config_source": "config/smoke.yaml", "overrides": overrides, "backend": "inprocess",
        "record": False, "trials": 72, "sessions": [
            {"started": "2026-12-16T08:00:00", "pid": 1, "jobs": 2, "cluster": None,
             "wall_s": 100.0, "exit_code": 130, "results": 40, "code": CODE_A},
            {"started": "2026-12-16T09:00:00", "pid": 2, "jobs": 2, "cluster": None,
             "wall_s": 50.0, "exit_code": 0, "results": 32, "code": CODE_B}],
        **(run_json or {})}))
    limit = experiment.config.timing.time_limit_s
    with open(run_dir / "summary.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=CSV_FIELDS, extrasaction="ignore")
        writer.writeheader()
        for (algorithm, population), values in times.items():
            for k, t in enumerate(values):
                arrangement, repeat = divmod(
                    k, repeats if isinstance(repeats, int) else repeats[population])
                writer.writerow({
                    "trial_id": f"{algorithm}-n{population:02d}-a{arrangement:02d}-r{repeat:02d}",
                    "algorithm": algorithm, "population": population,
                    "arrangement": arrangement, "repeat": repeat, "seed": 100 + k,
                    "outcome": "reached" if t is not None else "timeout",
                    "time_to_target_s": t, "sim_duration_s": limit if t is None else t,
                    "wall_duration_s": 2.0})
    return run_dir


def study_times(seed: int = 0) -> dict[tuple[str, int], list]:
    rng = np.random.default_rng(seed)
    can = {n: list(rng.uniform(100.0, 300.0, size=12)) for n in (4, 7, 11)}
    return {
        ("can", 4): can[4],
        ("cardinality", 4): [t * rng.uniform(0.75, 0.8) for t in can[4]],  # 20-25 % faster
        ("can", 7): can[7],
        ("cardinality", 7): [t * rng.uniform(0.99, 1.01) for t in can[7]],  # the same
        ("can", 11): can[11],
        ("cardinality", 11): [t * rng.uniform(1.2, 1.3) for t in can[11]],  # slower
    }


OVERRIDES = ["populations=[4,7,11]", "timing.time_limit_s=600", "algorithms=[can,cardinality]"]


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, list[Path]]:
    root = tmp_path_factory.mktemp("report")
    primary = write_run(root / "main", OVERRIDES, study_times())
    runs = [primary]
    for k, side in enumerate((2.0, 3.0)):
        runs.append(write_run(root / f"side_{side}", [*OVERRIDES, f"arena.side_m={side}"],
                              study_times(k + 1)))
    runs.append(write_run(root / "ir_0.3", [*OVERRIDES, "medium.ir_range_m=0.3"],
                          study_times(9)))
    for run, agree in ((runs[0], True), (runs[1], False)):  # as run_experiment.py --verify 2
        (run / "verify.json").write_text(json.dumps({
            "requested": 2, "sampled": ["can-n04-a00-r01", "can-n07-a01-r00"], "checked": 2,
            "complete": True, "agree": agree, "trials": [
                {"trial_id": "can-n04-a00-r01", "agree": agree},
                {"trial_id": "can-n07-a01-r00", "agree": True}]}))
    out = root / "docs" / "REPRODUCTION.md"
    return out, report.write_report(runs, out), runs


def test_verdicts_are_the_known_ones(written) -> None:
    out, _, _ = written
    text = out.read_text()
    verdicts = text.split("## Verdicts", 1)[1].split("## How to regenerate", 1)[0]
    lines = [line for line in verdicts.splitlines() if line.startswith("| (")]
    assert [line.split("|")[3].strip() for line in lines] == [f"**{HOLDS}**"] * 3


def test_primary_paired_numbers_are_the_papers_definition(written) -> None:
    out, _, runs = written
    times = study_times()
    text = out.read_text()
    section = text.split("## Paired comparison", 1)[1].split("##", 1)[0]
    row = next(line for line in section.splitlines() if line.startswith("| 4 |"))
    cells = [c.strip() for c in row.split("|")[1:-1]]
    can, card = np.array(times[("can", 4)]), np.array(times[("cardinality", 4)])
    assert cells[1] == "12" and cells[2] == "0"
    assert cells[3] == f"{can.mean():.1f}" and cells[4] == f"{card.mean():.1f}"
    assert cells[5].startswith(f"{(can - card).mean():.1f} [")
    assert cells[6].startswith(f"{100 * (can.mean() - card.mean()) / can.mean():.1f} % [")
    assert runs[0].name in text


def test_commands_wall_times_and_differences(written) -> None:
    out, _, runs = written
    text = out.read_text()
    assert (f"python run_experiment.py --config config/smoke.yaml --out {runs[1]} "
            + " ".join(f"--set {o}" for o in [*OVERRIDES, "arena.side_m=2.0"])
            + " --jobs 2") in text
    assert f"swarm-nav report {' '.join(str(r) for r in runs)} -o {out}" in text
    runs_section = text.split("## Runs", 1)[1].split("##", 1)[0]
    # Two sessions of 100 s and 50 s; 72 trials of 2.0 s each, summed
    assert runs_section.count("| 2026-12-16T08:00:00 | 2 | 1111111 (aaaaaaaaaaaa), "
                              "2222222+changes (bbbbbbbbbbbb) | 2.5 min | 2.4 min |") == 4
    assert "| 2 of 2 agree |" in runs_section
    assert "| MISMATCH in 1 of 2: can-n04-a00-r01 |" in runs_section
    assert "`arena.side_m`=2.0" in runs_section and "`medium.ir_range_m`=0.3" in runs_section
    assert setup_link(REPO / "docs" / "REPRODUCTION.md") == "REPRODUCTION_SETUP.md"
    assert f"[docs/REPRODUCTION_SETUP.md]({setup_link(out)})" in text


def test_sensitivity_maps_one_per_axis(written) -> None:
    out, files, runs = written
    maps = sorted(k for k in files if k.startswith("sensitivity"))
    assert maps == ["sensitivity_1_side_m", "sensitivity_2_ir_range_m"]
    for key in ("fig4", *maps):
        assert files[key].parent == out.parent / "REPRODUCTION_figures"
        with Image.open(files[key]) as image:
            assert image.format == "PNG"
        assert f"(REPRODUCTION_figures/{files[key].name})" in out.read_text()
    text = out.read_text()
    # The side map: 2.0, 2.53 (the primary) and 3.0; the IR map: 0.3 and the primary's 0.4.
    assert f"2: `{runs[1]}`, 2.53: `{runs[0]}`, 3: `{runs[2]}`" in text
    assert f"0.3: `{runs[3]}`, 0.4: `{runs[0]}`" in text


def test_the_report_regenerates_identically(tmp_path: Path) -> None:
    times = {k: v for k, v in study_times().items() if k[1] == 4}
    run = write_run(tmp_path / "run", ["populations=[4]", "algorithms=[can,cardinality]"], times)
    first = report.write_report([run], tmp_path / "R.md")["report"].read_text()
    assert report.write_report([run], tmp_path / "R.md")["report"].read_text() == first


def test_no_comparison_no_claims(tmp_path: Path) -> None:
    run = write_run(tmp_path / "rw", ["populations=[4]", "algorithms=[random_walk]"],
                    {("random_walk", 4): [50.0, None, 70.0]})
    out = report.write_report([run], tmp_path / "R.md")["report"]
    text = out.read_text()
    assert "no claim can be tested" in text and "| random_walk | 4 | 3 | 2 |" in text


# -- the study configs ------------------------------------------------------------------------

def test_derived_arena_side() -> None:
    # sqrt(12 pi) = 6.139960; x 0.4 = 2.455984; + 0.074 = 2.529984
    assert paper.derived_arena_side_m() == pytest.approx(2.529984, abs=1e-6)
    assert paper.disc_coverage(6, 2.529984, 0.4, 0.037) == pytest.approx(0.5, abs=1e-6)


def cells(name: str) -> tuple[object, Counter]:
    experiment = load_experiment(CONFIG / name)
    return experiment, Counter((s.population, s.algorithm) for s in trial_specs(experiment))


def test_fig4_config_is_the_papers_protocol() -> None:
    experiment, count = cells("paper_fig4.yaml")
    cfg = experiment.config
    assert cfg.arena.side_m == round(paper.derived_arena_side_m(), 2)
    assert cfg.medium.ir_range_m == 0.40 and cfg.placement.mode == "lattice"
    assert cfg.placement.arrangements == "all"
    assert cfg.populations == list(range(3, 13))
    assert cfg.algorithms == ["random_walk", "can", "cardinality"]
    assert min(count.values()) >= 20 and len(count) == 30


def test_table1_and_smoke_configs() -> None:
    experiment, count = cells("paper_table1.yaml")
    assert experiment.config.populations == [6] and experiment.config.repeats == 2
    assert experiment.arrangements(6) == [0, 1, 2, 3]
    assert set(count.values()) == {8}
    smoke, count = cells("smoke.yaml")
    assert smoke.config.algorithms == experiment.config.algorithms
    assert any(n < 6 for n in smoke.config.populations)
    assert any(6 <= n <= 9 for n in smoke.config.populations)
    assert any(n > 9 for n in smoke.config.populations)


def test_sensitivity_configs_bracket_the_derived_side() -> None:
    derived = round(paper.derived_arena_side_m(), 2)
    configs = [load_experiment(p).config for p in sorted((CONFIG / "sensitivity").glob("*.yaml"))]
    sides = sorted(c.arena.side_m for c in configs if c.medium.ir_range_m == 0.40)
    assert len(sides) >= 5 and sides[0] < derived < sides[-1] and derived in sides
    ranges = sorted(c.medium.ir_range_m for c in configs if c.arena.side_m == derived)
    assert ranges == [0.3, 0.4, 0.5]
    for c in configs:
        assert c.populations == list(range(3, 17))
        assert c.algorithms == ["can", "cardinality"]
        assert c.seed == configs[0].seed  # common random numbers along each axis
    assert len({c.name for c in configs}) == len(configs)
    assert not math.isnan(derived)


def test_the_verb_refuses_what_is_not_a_run(tmp_path: Path, capsys) -> None:
    from swarm_nav.tools import cli

    assert cli.main(["report", str(tmp_path), "-o", str(tmp_path / "R.md")]) == 2
    assert "no config.yaml" in capsys.readouterr().err
    run = write_run(tmp_path / "run", ["populations=[4]"], {})
    assert cli.main(["report", str(run), "-o", str(tmp_path / "R.md")]) == 2
    assert "no summary.csv and no trials" in capsys.readouterr().err  # a sweep with no trial
    assert cli.main(["report", str(run), "-o", str(tmp_path / "R.txt")]) == 2
    assert "name it FILE.md" in capsys.readouterr().err
    assert not (tmp_path / "R.md").exists()


@pytest.mark.parametrize("beyond", sorted((CONFIG / "beyond").glob("*.yaml")), ids=lambda p: p.stem)
def test_beyond_configs_repeat_their_counterparts_but_for_the_algorithms(beyond: Path) -> None:
    """Each beyond-the-paper config is its reproduction counterpart with other algorithms: the
    same setting and seed, so the report pairs their trials (issue 13, part 3)."""
    counterpart = (CONFIG / "paper_fig4.yaml" if beyond.stem == "fig4"
                   else CONFIG / "sensitivity" / beyond.name)
    ours, theirs = (load_experiment(p) for p in (beyond, counterpart))
    assert set(ours.config.algorithms) == {"adaptive", "hoff_cardinality"}
    assert not set(ours.config.algorithms) & set(theirs.config.algorithms)

    def simulated(e) -> dict:
        return {k: v for k, v in e.resolved.items() if k not in ("name", "algorithms", "runtime")}

    assert simulated(ours) == simulated(theirs)

    def trials(e) -> dict:
        return {(s.population, s.arrangement, s.repeat): (s.seed, s.roster)
                for s in trial_specs(e)}

    assert trials(ours) == trials(theirs)
