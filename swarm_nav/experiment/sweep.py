"""A sweep: every (algorithm, population, arrangement, repeat) of an experiment as trials, run N
at a time on one of two backends, with a progress bar, one trial.json each, summary.csv and a
summary table.

Where the trials run:
- `processes` backend: each trial is real ROS processes; the orchestrator supervises N trials
  at once from N threads (a trial's own work happens in its child processes).
- `inprocess` backend: each trial is one call of inprocess.run_trial_inprocess; with N > 1 in a
  pool of N worker processes (the trial is CPU-bound Python).
- `--cluster`: either backend, each trial whole on one Dask worker (cluster.py).

Resuming. A trial whose trial.json is complete, carries the sweep's config digest and did not
end `interrupted` is kept as it is; any other trial directory is cleared and the trial runs
again. An interrupted trial is neither a success nor a failure (stats/summary.py leaves it out
of every rate and mean).
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import multiprocessing
import os
import shutil
import socket
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path
from typing import Any

from tqdm import tqdm

from swarm_nav.core import crowding
from swarm_nav.experiment.config import Experiment
from swarm_nav.experiment.placement import place
from swarm_nav.experiment.processes import LIVE
from swarm_nav.experiment.trial import RuntimeOptions, TrialSpec
from swarm_nav.stats.summary import format_table, summarize

CSV_FIELDS = (
    "trial_id", "algorithm", "population", "arrangement", "repeat", "seed", "backend",
    "outcome", "time_to_target_s", "ticks", "sim_duration_s", "wall_duration_s", "startup_s",
    "real_time_factor", "dropped_world", "dropped_robots", "unresponsive",
    *crowding.CSV_FIELDS, "problems",
)
# The columns that depend on the machine, not on the trial: a resumed or clustered sweep
# equals an uninterrupted local one in every other column.
WALL_TIME_FIELDS = ("wall_duration_s", "startup_s", "real_time_factor")
ATTEMPT_FILE = "attempt.json"
# A trial whose worker died is run once more; after a second death it is an error
# (docs/architecture.md §7).
MAX_WORKER_DEATHS = 1
POLL_S = 0.2


def trial_seed(base_seed: int, population: int, arrangement: int, repeat: int) -> int:
    """The same for every algorithm (common random numbers), distinct across the rest."""
    key = f"{base_seed}/{population}/{arrangement}/{repeat}".encode()
    return int.from_bytes(hashlib.sha256(key).digest()[:4], "big") & 0x7FFFFFFF


def trial_specs(experiment: Experiment,
                repeats: Mapping[int, int] | None = None) -> list[TrialSpec]:
    """Every trial of the experiment; `repeats` (population -> how many) replaces the config's
    `repeats` for a sequential study, which adds repeats population by population."""
    cfg = experiment.config
    world = experiment.world_params()
    specs = []
    for population in cfg.populations:
        count = cfg.repeats if repeats is None else repeats.get(population, 0)
        if count == 0:
            continue
        for arrangement in experiment.arrangements(population):
            roster = place(experiment.placement_spec(), cfg.arena.side_m, cfg.robot.radius_m,
                           population, arrangement, experiment.free_space())
            for repeat in range(count):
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


def runtime_options(experiment: Experiment) -> RuntimeOptions:
    return RuntimeOptions(**experiment.config.runtime.model_dump())


# --- one trial, wherever it runs ----------------------------------------------------------------

class _DaskStop:
    """The sweep's stop flag on a Dask worker: a named distributed.Event, asked at most twice a
    second (each question is a round trip to the scheduler)."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._asked = 0.0
        self._set = False

    def is_set(self) -> bool:
        now = time.monotonic()
        if not self._set and now - self._asked >= 0.5:
            from distributed import Event

            self._asked = now
            try:
                self._set = Event(self.name).is_set()
            except Exception:  # the scheduler is gone: nobody waits for this trial any more
                self._set = True
        return self._set


_WORKER_STOP: Any = None  # the stop event of a local worker process (set by _init_worker)


def _init_worker(stop: Any) -> None:
    """Initializer of the in-process backend's worker processes: Ctrl-C in the terminal reaches
    the whole process group, but only the orchestrator decides what stops (through `stop`); and
    a worker never outlives the orchestrator."""
    import signal

    from swarm_nav.experiment import supervisor

    global _WORKER_STOP
    _WORKER_STOP = stop
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    supervisor.die_with_parent()


def _previous_deaths(trial_dir: Path) -> list[dict]:
    """An attempt.json left behind is an attempt whose process died before it finished."""
    try:
        attempt = json.loads((trial_dir / ATTEMPT_FILE).read_text())
    except (OSError, ValueError):
        return []
    return [*attempt.get("worker_deaths", []), {k: attempt.get(k) for k in
                                                ("host", "pid", "started_unix_s")}]


def run_one(spec: TrialSpec, trial_dir: Path, options: RuntimeOptions,
            stop: Any = None) -> dict[str, Any]:
    """Run one trial on options.backend and return its trial.json content. `stop` is a
    threading.Event, the name of a Dask event (str), or None for this worker's own."""
    from swarm_nav.experiment.trial import base_result, write_result

    if isinstance(stop, str):
        stop = _DaskStop(stop)
    elif stop is None:
        stop = _WORKER_STOP
    deaths = _previous_deaths(trial_dir)
    if trial_dir.exists():
        shutil.rmtree(trial_dir)
    trial_dir.mkdir(parents=True)
    if len(deaths) > MAX_WORKER_DEATHS:
        result = base_result(spec, options, backend=options.backend)
        result["worker_deaths"] = deaths
        result["problems"] = [f"not run again: its worker died {len(deaths)} times"]
        return write_result(trial_dir, result)
    (trial_dir / ATTEMPT_FILE).write_text(json.dumps({
        "host": socket.gethostname(), "pid": os.getpid(), "started_unix_s": time.time(),
        "worker_deaths": deaths}))
    if options.backend == "inprocess":
        from swarm_nav.experiment.inprocess import run_trial_inprocess as runner
    else:
        from swarm_nav.experiment.processes import run_trial_processes as runner
    result = runner(spec, trial_dir, options, stop)
    if deaths:
        result["worker_deaths"] = deaths
        result["problems"].append(
            f"run again after its worker died ({', '.join(d['host'] or '?' for d in deaths)})")
        write_result(trial_dir, result)
    (trial_dir / ATTEMPT_FILE).unlink(missing_ok=True)
    return result


# --- resuming -----------------------------------------------------------------------------------

def finished_result(trial_dir: Path, digest: str) -> dict | None:
    """The trial's result if it can be kept on resume: trial.json whole, the same config
    digest, and not interrupted."""
    try:
        result = json.loads((trial_dir / "trial.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(result, dict) or result.get("config_digest") != digest:
        return None
    if result.get("outcome") in (None, "interrupted") or (trial_dir / ATTEMPT_FILE).exists():
        return None
    return result


# The fields of a trial.json that its trajectory alone decides, whichever backend ran it (the
# ROS path and the in-process one give the same bits). What a resume checks the code against.
REPRODUCED_FIELDS = ("outcome", "ticks", "time_to_target_s", "sim_duration_s")


def recheck_resumed(specs: Iterable[TrialSpec], out_dir: Path, experiment: Experiment,
                    scratch: Path) -> str | None:
    """Before a resumed sweep adds a trial: run again, in-process, the finished trial of out_dir
    with the fewest ticks (the first by id among equals) and compare what its trajectory
    decides. A run carried across sessions and machines must be continued by code that
    computes the same trajectories as the code that began it; the config digest cannot tell
    (the code is not in the config). None when the trial comes out as it did (or out_dir has
    no finished trial of a reached or timed-out outcome yet), else the one line to print."""
    kept = []
    for spec in specs:
        result = finished_result(out_dir / "trials" / spec.trial_id, experiment.digest)
        if result is not None and result.get("outcome") in ("reached", "timeout") \
                and not result.get("problems"):
            kept.append((int(result.get("ticks") or 0), spec.trial_id, spec, result))
    if not kept:
        return None
    _, trial_id, spec, before = min(kept, key=lambda k: k[:2])
    from swarm_nav.experiment.inprocess import run_trial_inprocess

    options = dataclasses.replace(runtime_options(experiment), record=False, live_port=0)
    again = run_trial_inprocess(spec, scratch / trial_id, options)
    if before.get("backend") == "inprocess":
        fields = (*REPRODUCED_FIELDS, "d_path_length_m")
    else:
        fields = REPRODUCED_FIELDS
    differ = [f"{name} {before.get(name)!r} -> {again.get(name)!r}" for name in fields
              if before.get(name) != again.get(name)]
    if not differ:
        return None
    return (f"this code does not reproduce {out_dir}'s trial {trial_id} ({'; '.join(differ)}): "
            f"its trajectories differ from the code that ran those trials; continue the run "
            f"with that code, or start a new run")


# --- summaries ----------------------------------------------------------------------------------

def _rounded(value: float | None, digits: int) -> float | None:
    return None if value is None else round(value, digits)


def csv_row(result: dict) -> dict:
    return {
        "trial_id": result["trial_id"], "algorithm": result["algorithm"],
        "population": result["population"], "arrangement": result["arrangement"],
        "repeat": result["repeat"], "seed": result["seed"],
        "backend": result.get("backend", "processes"), "outcome": result["outcome"],
        "time_to_target_s": result["time_to_target_s"], "ticks": result.get("ticks"),
        "sim_duration_s": result["sim_duration_s"],
        "wall_duration_s": _rounded(result["wall_duration_s"], 3),
        "startup_s": _rounded(result["startup_s"], 3),
        "real_time_factor": _rounded(result["real_time_factor"], 2),
        "dropped_world": result["dropped_messages"]["world"].get("total", 0),
        "dropped_robots": result["dropped_messages"]["robots_total"],
        "unresponsive": len(result["unresponsive"]),
        **crowding.csv_columns(result.get("crowding")),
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


# --- the sweep ----------------------------------------------------------------------------------

@dataclasses.dataclass
class Pool:
    """Where trials go: submit(spec, trial_dir) -> a future (.done(), .result())."""

    submit: Callable[[TrialSpec, Path], Any]
    slots: int
    on_stop: Callable[[], None]
    close: Callable[[], None]


def local_pool(options: RuntimeOptions, jobs: int, stop_event: threading.Event) -> Pool:
    if options.backend == "inprocess" and jobs > 1:
        context = multiprocessing.get_context("spawn")  # no fork of a threaded orchestrator
        worker_stop = context.Event()
        executor: Executor = ProcessPoolExecutor(
            max_workers=jobs, mp_context=context, initializer=_init_worker,
            initargs=(worker_stop,))
        stop_arg: Any = None
        on_stop = worker_stop.set
    else:
        executor = ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="trial")
        stop_arg, on_stop = stop_event, (lambda: None)
    return Pool(
        submit=lambda spec, d: executor.submit(run_one, spec, d, options, stop_arg),
        slots=jobs, on_stop=on_stop,
        close=lambda: executor.shutdown(wait=True, cancel_futures=True))


def _failed(spec: TrialSpec, options: RuntimeOptions, out_dir: Path,
            exc: BaseException) -> dict:
    from swarm_nav.experiment.trial import base_result, write_result

    result = base_result(spec, options, backend=options.backend)
    result["problems"] = [f"the trial's worker failed: {exc!r}"]
    trial_dir = out_dir / "trials" / spec.trial_id
    trial_dir.mkdir(parents=True, exist_ok=True)
    return write_result(trial_dir, result)


def _postfix(last: str | None, live: str | None) -> str:
    return ", ".join(part for part in (last, live and f"live: {live}") if part)


def run_sweep(
    experiment: Experiment, out_dir: Path, jobs: int = 1,
    stop_event: threading.Event | None = None, progress: bool = True,
    pool: Pool | None = None, specs: Iterable[TrialSpec] | None = None,
) -> list[dict]:
    """Run every trial not already finished in out_dir (see finished_result) and return all
    their results, kept and new. Ctrl-C (stop_event) ends the running trials as `interrupted`
    and submits no more."""
    specs = list(trial_specs(experiment) if specs is None else specs)
    options = runtime_options(experiment)
    stop_event = stop_event or threading.Event()
    results: list[dict] = []
    queue = []
    for spec in specs:
        kept = finished_result(out_dir / "trials" / spec.trial_id, experiment.digest)
        if kept is not None:
            results.append(kept)
        else:
            queue.append(spec)
    if queue and options.backend == "processes":
        from swarm_nav.experiment import supervisor

        supervisor.precompile_package()  # before the first trial starts its interpreters
    own_pool = pool is None
    pool = pool or local_pool(options, jobs, stop_event)
    bar = tqdm(total=len(specs), initial=len(results), unit="trial", disable=not progress,
               dynamic_ncols=True)
    pending: dict[Any, TrialSpec] = {}
    stopped = False
    last = live = None  # the progress line: the last trial done, the one served live (--live)
    try:
        while queue or pending:
            if stop_event.is_set() and not stopped:
                stopped = True
                pool.on_stop()
            while queue and len(pending) < pool.slots and not stopped:
                spec = queue.pop(0)
                pending[pool.submit(spec, out_dir / "trials" / spec.trial_id)] = spec
            if not pending:
                break
            done = [f for f in pending if f.done()]
            if options.live_port and LIVE.trial_id != live:
                live = LIVE.trial_id
                bar.set_postfix_str(_postfix(last, live))
            if not done:
                time.sleep(POLL_S)
                continue
            for future in done:
                spec = pending.pop(future)
                try:
                    result = future.result()
                except Exception as exc:  # the trial's worker failed (or died too often)
                    result = _failed(spec, options, out_dir, exc)
                results.append(result)
                last = f"{result['trial_id']}: {result['outcome']}"
                bar.set_postfix_str(_postfix(last, live))
                bar.update()
    except BaseException:
        # A second Ctrl-C, or a failure: every running trial stops before the pool lets go.
        stop_event.set()
        pool.on_stop()
        for future in list(pending):
            try:
                results.append(future.result())
            except BaseException:  # its own failure is in its log
                continue
        raise
    finally:
        bar.close()
        if own_pool:
            pool.close()
    return results
