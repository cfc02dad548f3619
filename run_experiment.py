#!/usr/bin/env python3
"""Run a swarm_nav experiment: every trial as real ROS 2 processes, recorded to MCAP bags.

    python run_experiment.py                      # the embedded default: one 6-robot trial
    python run_experiment.py --config config/paper_fig4.yaml --jobs 2
    python run_experiment.py --set populations=[4,6] --set repeats=3 --no-record
    python run_experiment.py --config config/smoke.yaml --backend inprocess --jobs 2 --verify 2
    python run_experiment.py --resume runs/20261216-101500-smoke     # finish an interrupted sweep
    python run_experiment.py --config study.yaml --cluster tcp://head:8786   # on Dask workers
    python run_experiment.py --live               # watch it in Foxglove: ws://localhost:8765
    python run_experiment.py --config study.yaml --backend inprocess --until-decided \
        --max-pairs 300 --looks 5                 # sequential: until each claim is decided
    python run_experiment.py --config study.yaml --check   # validate only: nothing run or written

Exit codes: 0 the trials ran (whatever their outcomes), 1 runtime failure or a --verify
without agreement, 2 bad config or usage, or a --resume whose trials this code does not
reproduce (nothing started, nothing written), 130 interrupted.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import shutil
import signal
import socket
import sys
import tempfile
import threading
import time
from pathlib import Path

import yaml

from swarm_nav.core.files import write_json_atomic
from swarm_nav.experiment.config import (
    DEFAULT_CONFIG,
    ConfigError,
    Experiment,
    blame,
    first_difference,
    load_experiment,
)


def _shown(path: Path) -> str:
    """A path as the help shows it: relative to the current directory when under it."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="run_experiment.py", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", type=Path, default=None,
                        help=f"experiment YAML (default: {_shown(DEFAULT_CONFIG)}, one "
                             f"6-robot trial)")
    parser.add_argument("--out", type=Path, default=None,
                        help="output directory (default: runs/<timestamp>-<config name>)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY.PATH=VALUE", help="override a config value (repeatable)")
    parser.add_argument("--jobs", type=int, default=1, help="trials in parallel (default 1)")
    parser.add_argument("--backend", choices=("processes", "inprocess"), default=None,
                        help="processes: every robot its own ROS process (the default); "
                             "inprocess: no middleware, the fast path (= --set "
                             "runtime.backend=...)")
    parser.add_argument("--verify", type=int, default=None, metavar="K",
                        help="also run K sampled trials on the other backend and check they "
                             "agree tick by tick (= --set runtime.verify=K)")
    parser.add_argument("--resume", type=Path, default=None, metavar="DIR",
                        help="continue the sweep in DIR: its config.yaml, its finished trials "
                             "kept, the rest (interrupted ones too) run; its shortest finished "
                             "trial runs again first, and code that does not reproduce it exits 2")
    parser.add_argument("--cluster", default=None, metavar="ADDRESS",
                        help="run the trials on a Dask scheduler (tcp://host:8786), or on a "
                             "local cluster of N worker processes (local:N)")
    parser.add_argument("--no-record", action="store_true",
                        help="do not record bags (= --set runtime.record=false)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--no-plots", action="store_true",
                        help="no plots (DIR/plots/) and no trajectory pictures")
    parser.add_argument("--live", nargs="?", type=int, const=LIVE_PORT, default=None,
                        metavar="PORT", help=f"serve the running trial to Foxglove on "
                        f"ws://localhost:PORT (default {LIVE_PORT}; = --set runtime.live_port=...)"
                        f", paced at real time unless --rate says otherwise")
    parser.add_argument("--rate", type=float, default=None, metavar="R",
                        help="pace trials at R times real time (= --set runtime.realtime_rate=R; "
                             "a paced lockstep trial gives the same trajectory; processes "
                             "backend only)")
    parser.add_argument("--until-decided", action="store_true",
                        help="a sequential study (docs/RULES_V2.md): add pairs of can and "
                             "cardinality in batches, evaluate the v2 rules at each look and "
                             "stop each population once its claim is decided or at "
                             "--max-pairs; the config's repeats are not used")
    parser.add_argument("--max-pairs", type=int, default=None, metavar="N",
                        help="with --until-decided: the most pairs a population gets")
    parser.add_argument("--looks", type=int, default=None, metavar="K",
                        help=f"with --until-decided: looks up to --max-pairs (default "
                             f"{DEFAULT_LOOKS})")
    parser.add_argument("--check", action="store_true",
                        help="validate the config and the options (a --resume's too), print "
                             "what would run and exit 0; nothing is run or written (a bad "
                             "config exits 2 as it would otherwise)")
    args = parser.parse_args(argv)
    if (args.max_pairs is not None or args.looks is not None) and not args.until_decided:
        parser.error("--max-pairs and --looks are for --until-decided")
    if args.max_pairs is not None and args.max_pairs < 1:
        parser.error("--max-pairs must be at least 1")
    if args.looks is not None and args.looks < 1:
        parser.error("--looks must be at least 1")
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    if args.verify is not None and args.verify < 0:
        parser.error("--verify must be at least 0")
    if args.resume is not None and args.out is not None:
        parser.error("--resume DIR continues DIR: give no --out")
    if args.cluster is not None and args.jobs != 1:
        parser.error("--jobs is for local runs: a cluster runs as many trials as it has "
                     "worker threads")
    return args


DEFAULT_LOOKS = 5


def sequential_design(args: argparse.Namespace, experiment: Experiment, out_dir: Path,
                      resumed: bool):
    """The sequential design of this run (None for a plain sweep): from the flags, or on
    --resume from run.json, where it was saved when the study started (the flags, if given,
    must match it). Raises ConfigError with the one line to print."""
    from swarm_nav.analysis.claims import BASELINE, CANDIDATE
    from swarm_nav.analysis.sequential import Design

    saved = None
    if resumed:
        saved = json.loads((out_dir / "run.json").read_text()).get("sequential")
    if saved is None and not args.until_decided:
        return None
    if saved is None and resumed:
        raise ConfigError(f"--resume {out_dir}: --until-decided: DIR holds a plain sweep, "
                          f"not a sequential study")
    if saved is None and args.max_pairs is None:
        raise ConfigError("--until-decided needs --max-pairs N")
    cfg = experiment.config
    missing = [a for a in (BASELINE, CANDIDATE) if a not in cfg.algorithms]
    if missing:
        raise ConfigError(f"algorithms: --until-decided compares {BASELINE} and {CANDIDATE}; "
                          f"missing {', '.join(missing)}")
    step = math.lcm(*(max(1, len(experiment.arrangements(n))) for n in cfg.populations))
    asked = Design(args.max_pairs if args.max_pairs is not None else saved["max_pairs"],
                   args.looks if args.looks is not None else
                   (saved["looks"] if saved else DEFAULT_LOOKS), step)
    if saved is not None and (asked.max_pairs, asked.looks, asked.step) != (
            saved["max_pairs"], saved["looks"], saved["step"]):
        raise ConfigError(f"--resume {out_dir}: its sequential design is --max-pairs "
                          f"{saved['max_pairs']} --looks {saved['looks']}; resume as it was")
    return asked


def platform_note(out_dir: Path) -> str:
    """For a resume whose recheck failed: the code and the machines the run's sessions ran,
    where they differ from this one's (run.json records each session's; older runs do not)."""
    from swarm_nav.core import libm
    from swarm_nav.core.provenance import code_identity, describe

    try:
        sessions = json.loads((out_dir / "run.json").read_text()).get("sessions", [])
    except (OSError, ValueError):
        return ""
    sessions = [s for s in sessions if isinstance(s, dict)]
    note = ""
    here_code = code_identity()
    codes = [s["code"] for s in sessions if isinstance(s.get("code"), dict)]
    other_code = next((c for c in codes if c.get("sources") != here_code["sources"]), None)
    if other_code is not None:
        note += (f"; the run's sessions ran code {describe(other_code)}, this one runs "
                 f"{describe(here_code)}")
    here = libm.platform()
    seen = [s["platform"] for s in sessions if s.get("platform")]
    other = next((p for p in seen if p != here), None)
    if other is not None:
        note += (f"; the run's sessions ran on {other}, this one runs on {here}: numpy's float64 "
                 f"code depends on the CPU (docs/architecture.md, Determinism)")
    return note


def design_json(design) -> dict:
    return {"rules": "v2", "max_pairs": design.max_pairs, "looks": design.looks,
            "step": design.step, "look_pairs": list(design.sizes)}


def run_until_decided(experiment: Experiment, out_dir: Path, design, jobs: int,
                      stop: threading.Event, progress: bool, pool) -> tuple[list, list[dict]]:
    """The sequential study: plan from the trials DIR has, run the batch the plan asks for,
    look again, until every population is decided or at its maximum (or a stop). The trials
    are the state (analysis/sequential.py): DIR/sequential.json is the last plan, for
    reading only. Returns every result and the spec of each (the verify sample is drawn from
    all of them, whichever session ran a trial: a study resumed when it had already finished
    runs none)."""
    from swarm_nav.analysis import sequential
    from swarm_nav.experiment.sweep import csv_row, finished_result, run_sweep, trial_specs

    cfg = experiment.config
    arrangements = {n: len(experiment.arrangements(n)) for n in cfg.populations}
    ceiling = trial_specs(experiment, repeats={
        n: 2 * math.ceil(design.max_pairs / max(1, a)) for n, a in arrangements.items()})
    results: dict[str, dict] = {}
    for spec in ceiling:  # what DIR already has (a resumed study)
        kept = finished_result(out_dir / "trials" / spec.trial_id, experiment.digest)
        if kept is not None:
            results[kept["trial_id"]] = kept
    while True:
        rows = [csv_row(r) for r in results.values()]
        plan = sequential.plan(rows, cfg.timing.time_limit_s, design, cfg.populations)
        write_json_atomic(out_dir / "sequential.json", sequential.plan_json(plan))
        print(sequential_status(plan), file=sys.stderr, flush=True)
        if plan.done or stop.is_set():
            break
        need = sequential.repeats_needed(plan, rows, arrangements)
        cap = {n: 2 * math.ceil(design.max_pairs / max(1, a)) for n, a in arrangements.items()}
        need = {n: min(k, cap[n]) for n, k in need.items()}
        specs = trial_specs(experiment, repeats=need)
        before = {k: r.get("outcome") for k, r in results.items()}
        for r in run_sweep(experiment, out_dir, jobs=jobs, stop_event=stop, progress=progress,
                           pool=pool, specs=specs):
            results[r["trial_id"]] = r
        if {k: r.get("outcome") for k, r in results.items()} == before:
            print("run_experiment.py: --until-decided: the batch added no trial (every "
                  "population at its cap of repeats): stopping", file=sys.stderr)
            break
    by_id = {spec.trial_id: spec for spec in ceiling}
    return [by_id[trial_id] for trial_id in results], list(results.values())


def sequential_status(plan) -> str:
    parts = [f"{p.population}: {p.pairs} pairs, {p.verdict}"
             + (f" at look {p.decided_at}" if p.decided_at else "")
             + (f", +{p.to_add}" if p.running else "") for p in plan.populations]
    claims = ", ".join(f"({r.claim.key}) {r.verdict}" for r in plan.claims)
    state = "done" if plan.done else "running"
    return f"sequential ({state}; v2 claims: {claims}): " + "; ".join(parts)


def check_text(experiment: Experiment, out_dir: Path, resumed: bool, design) -> str:
    """What --check prints: the validated experiment and what it would run (its trials, for a
    sequential study the most it can run and the looks)."""
    cfg = experiment.config
    arrangements = {n: len(experiment.arrangements(n)) for n in cfg.populations}
    if design is None:
        trials = cfg.repeats * sum(arrangements.values()) * len(cfg.algorithms)
        plan = f"{trials} trial(s) ({cfg.repeats} repeat(s) of every arrangement)"
    else:
        most = sum(math.ceil(design.max_pairs / max(1, a)) * a for a in arrangements.values())
        plan = (f"at most {most * len(cfg.algorithms)} trial(s), a sequential study (v2 rules: "
                f"--max-pairs {design.max_pairs} --looks {design.looks}, looks at "
                f"{', '.join(map(str, design.sizes))} pairs a population)")
    where = "resume" if resumed else "out"
    return (f"config ok: '{cfg.name}' from {experiment.source}: {plan}; algorithms "
            f"{', '.join(cfg.algorithms)}; populations {', '.join(map(str, cfg.populations))}; "
            f"{cfg.runtime.backend} backend; --{where} {out_dir}; nothing run (--check)")


class StopOnSignal:
    """The first SIGINT/SIGTERM only sets the sweep's stop event: every running trial then stops
    its processes in order and reports itself aborted. Raising KeyboardInterrupt at whatever
    line the main thread was on instead could land inside the thread pool's own locking and
    surface as a RuntimeError ('release unlocked lock'). A second signal does raise it: the
    sweep still collects its running trials' results, then every child left is stopped."""

    def __init__(self, event: threading.Event) -> None:
        self.event = event
        self.signum: int | None = None

    def __call__(self, signum, frame) -> None:
        if self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum
        self.event.set()
        print("\ninterrupted: stopping every process", file=sys.stderr)


# A trajectory picture per trial costs about half a second: drawn for small runs only (any
# bag can be drawn later with `swarm-nav render`).
MAX_PICTURES = 4


def write_plots(out_dir: Path, results: list[dict]) -> None:
    from swarm_nav.analysis.plots import make_plots
    from swarm_nav.analysis.render import render_bag

    try:
        made = make_plots(out_dir)
        pictures = []
        recorded = [r for r in results if r.get("bag") and Path(r["bag"]).is_dir()]
        if len(recorded) <= MAX_PICTURES:
            for r in recorded:
                picture = Path(r["bag"]).parent / "trajectory.png"
                render_bag(r["bag"], picture)
                pictures.append(picture)
    except Exception as exc:  # the results are written; a plot problem must not hide them
        print(f"run_experiment.py: warning: plotting failed: {exc!r}", file=sys.stderr)
        return
    print(f"plots: {made['time_vs_population'].parent}/"
          + "".join(f"\ntrajectory: {p}" for p in pictures))


LIVE_PORT = 8765  # Foxglove's default WebSocket port


def flag_overrides(args: argparse.Namespace) -> dict[str, str]:
    """The options that are config values: each as its --set assignment, with the flag as the
    user gave it (what an error about that value names)."""
    flags = {}
    if args.backend is not None:
        flags[f"runtime.backend={args.backend}"] = f"--backend {args.backend}"
    if args.verify is not None:
        flags[f"runtime.verify={args.verify}"] = f"--verify {args.verify}"
    if args.no_record:
        flags["runtime.record=false"] = "--no-record"
    if args.live is not None:
        flags[f"runtime.live_port={args.live}"] = (
            "--live" if args.live == LIVE_PORT else f"--live {args.live}")
    if args.rate is not None:
        flags[f"runtime.realtime_rate={args.rate!r}"] = f"--rate {args.rate:g}"
    return flags


def cli_overrides(args: argparse.Namespace) -> list[str]:
    """The options that are config values, as --set assignments (so they are in config.yaml,
    in the digest, and checked on --resume like any other key)."""
    return [*args.overrides, *flag_overrides(args)]


def error(message: str) -> int:
    print(f"run_experiment.py: {message}", file=sys.stderr)
    return 2


def port_free(port: int) -> bool:
    """Whether the live bridge will be able to listen on 127.0.0.1:port."""
    with socket.socket() as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def load(args: argparse.Namespace) -> tuple[Experiment, Path, bool]:
    """The experiment and its output directory (and whether it is a resumed sweep).
    Raises ConfigError with the one line to print."""
    overrides = cli_overrides(args)
    origins = flag_overrides(args)
    if args.resume is None:
        experiment = load_experiment(args.config, overrides, origins)
        stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
        out_dir = args.out or Path("runs") / f"{stamp}-{experiment.config.name}"
        if out_dir.exists() and any(out_dir.iterdir()):
            raise ConfigError(f"--out {out_dir}: exists and is not empty")
        return experiment, out_dir, False
    out_dir = args.resume
    saved = out_dir / "config.yaml"
    if not (saved.is_file() and (out_dir / "run.json").is_file()):
        raise ConfigError(f"--resume {out_dir}: holds no sweep (no config.yaml and run.json)")
    experiment = load_experiment(saved)
    if args.config is not None or overrides:
        asked = load_experiment(args.config or saved, overrides, origins)
        if asked.digest != experiment.digest:
            where = first_difference(experiment.resolved, asked.resolved)
            raise ConfigError(f"--resume {out_dir}: the config given differs from its "
                              f"config.yaml at {where}; resume as it was, or start a new sweep")
    return experiment, out_dir, True


def write_run_json(out_dir: Path, experiment: Experiment, args: argparse.Namespace,
                   trials: int, resumed: bool, **extra) -> dict:
    path = out_dir / "run.json"
    run = json.loads(path.read_text()) if resumed else {
        "config_source": experiment.source, "config_digest": experiment.digest,
        "overrides": cli_overrides(args), "backend": experiment.config.runtime.backend,
        "record": experiment.config.runtime.record, "trials": trials, "sessions": []}
    run.update(extra)
    write_json_atomic(path, run)
    return run


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        experiment, out_dir, resumed = load(args)
        design = sequential_design(args, experiment, out_dir, resumed)
    except ConfigError as exc:
        return error(f"config error: {exc}" if "--resume" not in str(exc)
                     and "--out" not in str(exc) and "--until" not in str(exc)
                     else f"error: {exc}")
    if args.check:
        print(check_text(experiment, out_dir, resumed, design))
        return 0
    live_port = experiment.config.runtime.live_port
    if live_port and args.cluster is not None:
        return error("error: --live serves trials that run on this machine, not with --cluster")
    if live_port and not port_free(live_port):
        given = blame(("runtime.live_port",), cli_overrides(args), flag_overrides(args))
        return error(f"error: {given[0] + ': ' if given else ''}runtime.live_port: "
                     f"{live_port} is in use on 127.0.0.1")

    # Imported late: a bad config is reported without loading the heavier modules.
    from swarm_nav.core import libm
    from swarm_nav.core.provenance import code_identity
    from swarm_nav.experiment import supervisor
    from swarm_nav.experiment.sweep import (
        recheck_resumed,
        run_sweep,
        runtime_options,
        trial_specs,
        write_summaries,
    )
    from swarm_nav.experiment.verify import format_report, verify_sample

    cluster = None
    if args.cluster is not None:
        from swarm_nav.experiment.cluster import Cluster, ClusterError

        try:
            cluster = Cluster(args.cluster)  # before anything is written
        except ClusterError as exc:
            return error(f"error: {exc}")
    created = not out_dir.exists()
    out_dir.mkdir(parents=True, exist_ok=True)
    if cluster is not None:
        try:
            cluster.check_output_dir(out_dir)
        except ClusterError as exc:
            cluster.close()
            if created:
                shutil.rmtree(out_dir, ignore_errors=True)
            return error(f"error: {exc}")

    if design is None:
        specs = trial_specs(experiment)
    else:  # the most a sequential study can run (run.json's count)
        specs = trial_specs(experiment, repeats={
            n: math.ceil(design.max_pairs / max(1, len(experiment.arrangements(n))))
            for n in experiment.config.populations})
    options = runtime_options(experiment)
    if resumed:
        # The code must compute the trajectories the run's trials were computed with: one of
        # them (the shortest) runs again before anything is added or written.
        interrupted, differs = False, None
        try:
            with tempfile.TemporaryDirectory(prefix="swarm_nav-recheck-") as scratch:
                differs = recheck_resumed(specs, out_dir, experiment, Path(scratch))
        except KeyboardInterrupt:  # nothing was added or written yet
            interrupted = True
        if interrupted or differs is not None:
            if cluster is not None:
                cluster.close()
            if differs is not None:
                differs += platform_note(out_dir)
            return 130 if interrupted else error(f"error: --resume {out_dir}: {differs}")
    else:
        (out_dir / "config.yaml").write_text(
            yaml.safe_dump(experiment.resolved, sort_keys=False))
    session = {"started": datetime.datetime.now().isoformat(timespec="seconds"),
               "pid": os.getpid(), "jobs": args.jobs, "cluster": args.cluster,
               "platform": libm.platform(), "code": code_identity()}
    extra = {} if design is None or resumed else {"sequential": design_json(design)}
    run = write_run_json(out_dir, experiment, args, len(specs), resumed, **extra)
    verb = "resuming" if resumed else "running"
    where = f"on cluster {args.cluster}" if cluster else f"{args.jobs} at a time"
    print(f"{verb} {len(specs)} trial(s) of '{experiment.config.name}' "
          f"({options.backend} backend, {where}) -> {out_dir}", file=sys.stderr)
    if live_port:
        print(f"live: Foxglove WebSocket on ws://localhost:{live_port} (layout: "
              f"config/foxglove/swarm_nav.json)", file=sys.stderr)

    stop = threading.Event()
    on_signal = StopOnSignal(stop)
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_signal)
    results: list[dict] = []
    code = 0
    started = time.monotonic()
    try:
        pool = cluster.pool(options) if cluster is not None else None
        if design is None:
            results = run_sweep(experiment, out_dir, jobs=args.jobs, stop_event=stop,
                                progress=not args.quiet, pool=pool, specs=specs)
        else:
            specs, results = run_until_decided(experiment, out_dir, design, args.jobs, stop,
                                               not args.quiet, pool)
        if on_signal.signum is not None:
            code = 130
        elif options.verify:
            report = verify_sample(specs, results, out_dir, options, experiment.config.seed,
                                   stop, say=lambda line: print(line, file=sys.stderr,
                                                                flush=True))
            print(format_report(report), file=sys.stderr)
            if on_signal.signum is not None:
                code = 130
            elif report["agree"] is not True:  # a mismatch, or nothing to check
                code = 1
    except KeyboardInterrupt:
        code = 130
    except Exception as exc:  # report any runtime failure as exit 1
        print(f"run_experiment.py: runtime failure: {exc!r}", file=sys.stderr)
        code = 1
    finally:
        stop.set()
        supervisor.stop_everything(timeout_s=10.0)
        if cluster is not None:
            cluster.close()
    session.update(wall_s=round(time.monotonic() - started, 3), exit_code=code,
                   results=len(results))
    write_run_json(out_dir, experiment, args, len(specs), True,
                   sessions=[*run.get("sessions", []), session])
    done = sorted({r["trial_id"]: r for r in results}.values(), key=lambda r: r["trial_id"])
    if done:
        table = write_summaries(out_dir, done)
        print(table)
        if not args.no_plots:
            write_plots(out_dir, done)
    if code == 0 and any(r["outcome"] == "error" for r in done):
        print("some trials ended in error: see their trial.json 'problems'", file=sys.stderr)
    checked = (", verify.json" + (", verify/<id>/" if (out_dir / "verify").is_dir() else "")
               if (out_dir / "verify.json").is_file() else "")
    print(f"results: {out_dir.resolve()}  (summary.csv, trials/<id>/trial.json"
          f"{', trials/<id>/bag/' if options.record else ''}{checked})")
    return code


if __name__ == "__main__":
    sys.exit(main())
