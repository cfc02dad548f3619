"""Ablation of the four departures from Ducatelle et al.'s navigation rules (issue 17).

    python bench/can_ablation.py [--trials 30] [--populations 4 6 9 12] [--workers 2]
                                 [--fresh | --report-only]
    python bench/can_ablation.py --config config/decisive/can_ablation_2.53.yaml [--workers 2]

For `can` and `cardinality`, the faithful default (docs/algorithms.md) against each departure
on its own and all four together, at each population, on the same trials: the same seeds and
arrangements for every setting (swarm_nav.experiment.sweep.trial_specs, common random numbers),
run in process (swarm_nav.experiment.inprocess.run_trial) in a pool of --workers processes.

Per (algorithm, setting, population) it reports n, the trials in error, the success rate, the
mean time to target of the successes, and the paired difference in time to target against the
faithful default of the same algorithm, mean over the pairs, where a timeout counts as the time
limit (so the difference is a bound, not an estimate, when either side timed out), with its 95 %
bootstrap interval. The pairs and the interval are swarm_nav/analysis/paired.py's, the rule of
the report and of analysis v2: each setting is paired with the faithful default on (population,
arrangement, repeat, seed), a pair with an error or interrupted trial on either side is left out
(counted in the errors column, never entered at the limit), and the interval is paired.py's
BCa bootstrap (scipy.stats.bootstrap, pairs resampled together, 9,999 resamples, its fixed
seed). n is the pairs (the faithful row: its finished trials).

The experiment is the default config (2 m arena, lattice placement, every arrangement, 600 s
limit) with --trials and --populations, or a config file (--config: its arena, populations,
repeats and seed; algorithms can and cardinality), e.g. the decisive study's
config/decisive/can_ablation_2.53.yaml. The settings, the populations, the trial count and the
experiment were fixed before any result was seen. Every finished trial is appended to the
trials file (docs/ablation_can_trials.csv; with --config docs/<config name>_trials.csv) at
once, and a re-run skips the trials already there (resume: an interrupted run loses at most
the trials in flight; --fresh starts over). It writes a row per cell (docs/ablation_can.csv,
docs/<config name>.csv) and the table (docs/ablation_can.md, docs/<config name>.md) and prints
the table; a cell whose trials are not all done yet is marked partial (its n is the pairs
done). Nothing here asserts: it measures.

docs/ablation_can.md was written before the bench went through paired.py (its own bootstrap
of the differences, seed 17, and an error trial counted at the limit; that run had no error
trial). It stays as it was generated.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import multiprocessing
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from swarm_nav.analysis.paired import compare, make_pairs  # noqa: E402
from swarm_nav.experiment.config import ConfigError, load_experiment  # noqa: E402
from swarm_nav.experiment.inprocess import run_trial  # noqa: E402
from swarm_nav.experiment.sweep import trial_specs  # noqa: E402

ALGORITHMS = ("can", "cardinality")
# Each departure as the ControllerParams fields that restore the reading used before issue 17.
# For cardinality, relay_odometry's faithful value is already "off" (the seed paper's relays
# re-transmit their previous message unchanged), so its odometry row turns CAN's rule on: the
# row measures the one place where the seed text overrides Ducatelle.
DEPARTURES = {
    "hold 10 s": {"relay_hold_s": 10.0},
    "odometry": None,  # per algorithm, below
    "memory 1 s": {"nav_memory_s": 1.0, "nav_arrive_m": 0.0},
    "every tick": {"nav_switch": "every_tick"},
}
ODOMETRY = {"can": {"relay_odometry": "off"}, "cardinality": {"relay_odometry": "on"}}
SETTINGS = ("faithful", *DEPARTURES, "all four")


def changes(algorithm: str, setting: str) -> dict:
    if setting == "faithful":
        return {}
    if setting == "odometry":
        return dict(ODOMETRY[algorithm])
    if setting == "all four":
        out = {}
        for values in DEPARTURES.values():
            # The earlier reading as a whole: for cardinality that is odometry off (its default).
            out.update(values if values is not None else {"relay_odometry": "off"})
        return out
    return dict(DEPARTURES[setting])


def label(algorithm: str, setting: str) -> str:
    if setting == "faithful":
        return "faithful"
    values = changes(algorithm, setting)
    return f"{setting} ({', '.join(f'{k}={v}' for k, v in values.items())})"


def specs_from_config(path: Path) -> list:
    """The trials of a config file (its populations, arrangements, repeats and seed), which
    must run can and cardinality and nothing else."""
    experiment = load_experiment(path)
    if sorted(experiment.config.algorithms) != sorted(ALGORITHMS):
        raise ConfigError(f"{path}: algorithms: the ablation runs {', '.join(ALGORITHMS)}; "
                          f"got {', '.join(experiment.config.algorithms)}")
    return trial_specs(experiment)


def specs_for(population: int, trials: int) -> list:
    """At least `trials` paired trials of one population: every arrangement, repeated."""
    probe = load_experiment(None, [f"populations=[{population}]", "placement.arrangements=all",
                                   f"algorithms=[{','.join(ALGORITHMS)}]"])
    arrangements = len(probe.arrangements(population))
    repeats = math.ceil(trials / arrangements)
    experiment = load_experiment(None, [
        f"populations=[{population}]", "placement.arrangements=all", f"repeats={repeats}",
        f"algorithms=[{','.join(ALGORITHMS)}]", "runtime.record=false"])
    return trial_specs(experiment)


TRIAL_FIELDS = ("algorithm", "setting", "population", "arrangement", "repeat", "seed",
                "outcome", "time_s", "limit_s")


def trial_key(t: dict) -> tuple:
    return (t["algorithm"], t["setting"], int(t["population"]), int(t["arrangement"]),
            int(t["repeat"]), int(t["seed"]))


def read_trials(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    for row in rows:
        for key in ("population", "arrangement", "repeat", "seed"):
            row[key] = int(row[key])
        row["time_s"], row["limit_s"] = float(row["time_s"]), float(row["limit_s"])
    return rows


def one(task: tuple) -> dict:
    algorithm, setting, spec = task
    controller = dataclasses.replace(spec.controller, **changes(algorithm, setting))
    result = run_trial(spec.world, controller, spec.roster, spec.seed)
    return {"algorithm": algorithm, "setting": setting, "population": spec.population,
            "arrangement": spec.arrangement, "repeat": spec.repeat, "seed": spec.seed,
            "outcome": result.outcome, "time_s": result.sim_time_s,
            "limit_s": spec.world.timing.time_limit_s}


FINISHED = ("reached", "timeout")  # an outcome on the referee's verdict (paired.py)


def paired_rows(trials: list[dict]) -> list[dict]:
    """The trials as paired.py reads a run's rows, each setting an algorithm of its own."""
    return [{"algorithm": t["setting"], "population": t["population"],
             "arrangement": t["arrangement"], "repeat": t["repeat"], "seed": t["seed"],
             "outcome": t["outcome"],
             "time_to_target_s": t["time_s"] if t["outcome"] == "reached" else None}
            for t in trials]


def summarise(trials: list[dict], expected: dict[tuple, int]) -> list[dict]:
    """A row per (algorithm, setting, population): the settings paired with the faithful
    default through paired.py (an error trial leaves its pair out)."""
    cells: dict[tuple, list[dict]] = {}
    for t in trials:
        cells.setdefault((t["algorithm"], t["setting"], t["population"]), []).append(t)
    rows = []
    for algorithm in ALGORITHMS:
        mine = paired_rows([t for t in trials if t["algorithm"] == algorithm])
        for setting in SETTINGS:
            for population in sorted({k[2] for k in cells}):
                these = cells.get((algorithm, setting, population))
                if not these:
                    continue
                limit_s = max(t["limit_s"] for t in these)
                row = {"algorithm": algorithm, "setting": label(algorithm, setting),
                       "population": population, "n": 0,
                       "errors": sum(t["outcome"] not in FINISHED for t in these),
                       "complete": len(these) == expected.get((algorithm, setting, population)),
                       "success_rate": None, "mean_time_successes_s": None,
                       "paired_diff_s": None, "ci_low_s": None, "ci_high_s": None}
                if setting == "faithful":
                    done = [t for t in these if t["outcome"] in FINISHED]
                    reached = [t["time_s"] for t in done if t["outcome"] == "reached"]
                    row["n"] = len(done)
                else:
                    base = cells.get((algorithm, "faithful", population), [])
                    row["complete"] = row["complete"] and len(base) == expected.get(
                        (algorithm, "faithful", population))
                    pairs = make_pairs(mine, setting, "faithful", population, limit_s)
                    if not pairs:
                        continue
                    c = compare(mine, setting, "faithful", population, limit_s)
                    reached = [p.baseline_s for p in pairs if p.baseline_reached]
                    row["n"] = c.n_pairs
                    # paired.py's difference is baseline - candidate: the setting's time
                    # minus the faithful default's, positive = the departure is slower
                    row["paired_diff_s"] = c.difference_s.value
                    row["ci_low_s"], row["ci_high_s"] = c.difference_s.low, c.difference_s.high
                if row["n"]:
                    row["success_rate"] = len(reached) / row["n"]
                    row["mean_time_successes_s"] = float(np.mean(reached)) if reached else None
                rows.append(row)
    return rows


def markdown(rows: list[dict]) -> str:
    def num(v: float | None, digits: int = 1) -> str:
        return "-" if v is None else f"{v:.{digits}f}"

    def signed(v: float | None) -> str:
        return "?" if v is None else f"{v:+.1f}"

    lines = ["| algorithm | setting | robots | n | errors | success | "
             "mean time, successes (s) | paired Δ time vs faithful (s) [95 % CI] |",
             "|---|---|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        diff = "-" if r["paired_diff_s"] is None else (
            f"{r['paired_diff_s']:+.1f} [{signed(r['ci_low_s'])}, {signed(r['ci_high_s'])}]")
        n = f"{r['n']}" if r["complete"] else f"{r['n']} (partial)"
        success = "-" if r["success_rate"] is None else f"{100 * r['success_rate']:.0f} %"
        lines.append(f"| {r['algorithm']} | {r['setting']} | {r['population']} | {n} | "
                     f"{r['errors']} | {success} | {num(r['mean_time_successes_s'])} | "
                     f"{diff} |")
    return "\n".join(lines)


def experiment_text(specs: list) -> str:
    """The experiment the trials come from, in words (arena, IR range, time limit)."""
    spec = specs[0]
    world = spec.world
    return (f"{world.arena.side_m:g} m arena, {world.medium.ir_range_m:g} m IR range, "
            f"{world.timing.time_limit_s:g} s limit, populations "
            f"{', '.join(str(n) for n in sorted({s.population for s in specs}))}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", type=Path, default=None,
                        help="the experiment (arena, populations, repeats, seed) from this "
                             "config; without it the default config with --trials and "
                             "--populations")
    parser.add_argument("--trials", type=int, default=None,
                        help="paired trials per cell, at least (default 30; not with --config)")
    parser.add_argument("--populations", type=int, nargs="+", default=None,
                        help="default 4 6 9 12 (not with --config)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None,
                        help="the table (default docs/ablation_can.md; with --config "
                             "docs/<config name>.md)")
    parser.add_argument("--csv", type=Path, default=None, help="a row per cell (default "
                        "docs/ablation_can.csv; with --config docs/<config name>.csv)")
    parser.add_argument("--trials-csv", type=Path, default=None,
                        help="every trial (default docs/ablation_can_trials.csv; with "
                             "--config docs/<config name>_trials.csv)")
    parser.add_argument("--fresh", action="store_true", help="ignore trials already done")
    parser.add_argument("--report-only", action="store_true",
                        help="run nothing: tabulate the trials already done")
    args = parser.parse_args(argv)
    if args.config is not None and (args.trials is not None or args.populations is not None):
        parser.error("--trials and --populations come from --config's repeats and populations")
    started = time.monotonic()
    if args.config is not None:
        try:
            specs = specs_from_config(args.config)
        except ConfigError as exc:
            print(f"can_ablation.py: config error: {exc}", file=sys.stderr)
            return 2
        stem = str(load_experiment(args.config).config.name)
        given = [f"--config {args.config}"]
    else:
        args.trials = 30 if args.trials is None else args.trials
        args.populations = [4, 6, 9, 12] if args.populations is None else args.populations
        specs = [spec for population in args.populations
                 for spec in specs_for(population, args.trials)]
        stem = "ablation_can"
        given = [f"--trials {args.trials}", "--populations", *map(str, args.populations)]
    args.out = args.out or REPO / "docs" / f"{stem}.md"
    args.csv = args.csv or REPO / "docs" / f"{stem}.csv"
    args.trials_csv = args.trials_csv or REPO / "docs" / f"{stem}_trials.csv"
    tasks = [(spec.algorithm, setting, spec) for spec in specs for setting in SETTINGS]
    expected: dict[tuple, int] = {}
    for algorithm, setting, spec in tasks:
        key = (algorithm, setting, spec.population)
        expected[key] = expected.get(key, 0) + 1
    if args.fresh and args.trials_csv.exists():
        args.trials_csv.unlink()
    wanted = {(a, st, sp.population, sp.arrangement, sp.repeat, sp.seed) for a, st, sp in tasks}
    trials = [t for t in read_trials(args.trials_csv) if trial_key(t) in wanted]
    done = {trial_key(t) for t in trials}
    todo = [(a, st, sp) for a, st, sp in tasks
            if (a, st, sp.population, sp.arrangement, sp.repeat, sp.seed) not in done
            and not args.report_only]
    print(f"{len(tasks)} trials, {len(trials)} already done, {len(todo)} to run on "
          f"{args.workers} workers", file=sys.stderr)
    new_file = not args.trials_csv.exists()
    with args.trials_csv.open("a", newline="") as fh, \
            multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        writer = csv.DictWriter(fh, fieldnames=TRIAL_FIELDS)
        if new_file:
            writer.writeheader()
        for k, result in enumerate(pool.imap_unordered(one, todo, chunksize=1), 1):
            writer.writerow(result)
            fh.flush()
            trials.append(result)
            if k % 50 == 0:
                print(f"  {k}/{len(todo)} after {time.monotonic() - started:.0f} s",
                      file=sys.stderr)
    wall_s = time.monotonic() - started
    rows = summarise(trials, expected)
    if not rows:
        print("no trial done yet: nothing to tabulate", file=sys.stderr)
        return 0
    with args.csv.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    table = markdown(rows)
    command = "python bench/can_ablation.py " + " ".join([*given, f"--workers {args.workers}"])
    limit_s = specs[0].world.timing.time_limit_s
    args.out.write_text(
        "# Ablation: the four departures from Ducatelle et al.'s rules\n\n"
        "Generated by `bench/can_ablation.py` (its docstring says what is measured and how); "
        "docs/algorithms.md discusses it. Do not edit by hand: re-run\n\n"
        f"    {command}\n\n"
        f"{len(trials)} of {len(tasks)} in-process trials done ({experiment_text(specs)})"
        + (" (tabulated from the per-trial file). " if args.report_only else
           f"; this run: {len(todo)} trials, {wall_s:.0f} s wall on {args.workers} workers. ")
        + "Paired "
        "Δ: the mean over the pairs (the same population, arrangement, repeat and seed) of the "
        "setting's time to target minus the faithful default's, a timeout counted as the time "
        f"limit ({limit_s:g} s); positive = the departure is slower. 95 % BCa bootstrap "
        "interval of that mean. Pairs and interval are swarm_nav/analysis/paired.py's: a pair "
        "with an error trial on either side is left out (errors: the cell's trials in "
        "error).\n\n"
        f"{table}\n")
    print(table)
    print(f"\n{len(trials)}/{len(tasks)} trials done; this run {len(todo)} trials, "
          f"wall {wall_s:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
