"""A sweep: every (algorithm, population, arrangement, repeat) of an experiment as trials,
run N at a time, with a progress bar, one trial.json each, summary.csv and a summary table."""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import hashlib
import json
import threading
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from pathlib import Path

from tqdm import tqdm

from swarm_nav.analysis.stats import format_table, summarize
from swarm_nav.experiment import supervisor
from swarm_nav.experiment.config import Experiment
from swarm_nav.experiment.placement import place
from swarm_nav.experiment.trial import RuntimeOptions, TrialSpec, run_trial_processes

CSV_FIELDS = (
    "trial_id", "algorithm", "population", "arrangement", "repeat", "seed", "outcome",
    "time_to_target_s", "sim_duration_s", "wall_duration_s", "startup_s", "real_time_factor",
    "dropped_world", "dropped_robots", "unresponsive", "problems",
)


def trial_seed(base_seed: int, population: int, arrangement: int, repeat: int) -> int:
    """The same for every algorithm (common random numbers), distinct across the rest."""
    key = f"{base_seed}/{population}/{arrangement}/{repeat}".encode()
    return int.from_bytes(hashlib.sha256(key).digest()[:4], "big") & 0x7FFFFFFF


def trial_specs(experiment: Experiment) -> list[TrialSpec]:
    cfg = experiment.config
    world = experiment.world_params()
    specs = []
    for population in cfg.populations:
        for arrangement in experiment.arrangements(population):
            roster = place(experiment.placement_spec(), cfg.arena.side_m, cfg.robot.radius_m,
                           population, arrangement)
            for repeat in range(cfg.repeats):
                seed = trial_seed(cfg.seed, population, arrangement, repeat)
                for algorithm in cfg.algorithms:
                    specs.append(TrialSpec(
                        trial_id=f"{algorithm}-n{population:02d}-a{arrangement:02d}"
                                 f"-r{repeat:02d}",
                        algorithm=algorithm, population=population, arrangement=arrangement,
                        repeat=repeat, seed=seed, roster=roster, world=world,
                        controller=experiment.controller_params(algorithm),
                        config_digest=experiment.digest))
    return specs


def runtime_options(experiment: Experiment, record: bool | None = None) -> RuntimeOptions:
    options = RuntimeOptions(**experiment.config.runtime.model_dump())
    return options if record is None else dataclasses.replace(options, record=record)


def csv_row(result: dict) -> dict:
    return {
        "trial_id": result["trial_id"], "algorithm": result["algorithm"],
        "population": result["population"], "arrangement": result["arrangement"],
        "repeat": result["repeat"], "seed": result["seed"], "outcome": result["outcome"],
        "time_to_target_s": result["time_to_target_s"],
        "sim_duration_s": result["sim_duration_s"],
        "wall_duration_s": round(result["wall_duration_s"], 3),
        "startup_s": None if result["startup_s"] is None else round(result["startup_s"], 3),
        "real_time_factor": None if result["real_time_factor"] is None
        else round(result["real_time_factor"], 2),
        "dropped_world": result["dropped_messages"]["world"].get("total", 0),
        "dropped_robots": result["dropped_messages"]["robots_total"],
        "unresponsive": len(result["unresponsive"]),
        "problems": "; ".join(result["problems"]),
    }


def write_summaries(out_dir: Path, results: list[dict]) -> str:
    rows = [csv_row(r) for r in sorted(results, key=lambda r: r["trial_id"])]
    with open(out_dir / "summary.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=CSV_FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    groups = summarize(rows)
    (out_dir / "summary.json").write_text(
        json.dumps([g.as_row() for g in groups], indent=2))
    table = format_table(groups)
    (out_dir / "summary.txt").write_text(table + "\n")
    return table


def run_sweep(
    experiment: Experiment, out_dir: Path, jobs: int = 1, record: bool | None = None,
    stop_event: threading.Event | None = None, progress: bool = True,
    runner: Callable[..., dict] = run_trial_processes,
) -> list[dict]:
    specs = trial_specs(experiment)
    options = runtime_options(experiment, record)
    supervisor.precompile_package()  # before the first trial starts its interpreters
    stop_event = stop_event or threading.Event()
    results: list[dict] = []
    bar = tqdm(total=len(specs), unit="trial", disable=not progress, dynamic_ncols=True)
    with ThreadPoolExecutor(max_workers=max(1, jobs), thread_name_prefix="trial") as pool:
        pending: dict[Future, TrialSpec] = {}
        queue = list(specs)
        try:
            while queue or pending:
                while queue and len(pending) < jobs and not stop_event.is_set():
                    spec = queue.pop(0)
                    pending[pool.submit(runner, spec, out_dir / "trials" / spec.trial_id,
                                        options, stop_event)] = spec
                if not pending:
                    break
                done, _ = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                for future in done:
                    pending.pop(future)
                    result = future.result()
                    results.append(result)
                    bar.set_postfix_str(f"{result['trial_id']}: {result['outcome']}")
                    bar.update()
        except BaseException:
            # Ctrl-C or SIGTERM: every running trial stops its processes before the pool
            # lets go; their (aborted) results are kept.
            stop_event.set()
            for future in list(pending):
                with contextlib.suppress(Exception):  # its own failure is in its log
                    results.append(future.result())
            raise
        finally:
            bar.close()
    return results
