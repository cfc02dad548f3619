#!/usr/bin/env python3
"""Run a swarm_nav experiment: every trial as real ROS 2 processes, recorded to MCAP bags.

    python run_experiment.py                      # the embedded default: one 6-robot trial
    python run_experiment.py --config config/paper_sweep.yaml --jobs 2
    python run_experiment.py --set populations=[4,6] --set repeats=3 --no-record

Exit codes: 0 the trials ran (whatever their outcomes), 1 runtime failure, 2 bad config or
usage (nothing started, nothing written), 130 interrupted.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import signal
import sys
import threading
from pathlib import Path

import yaml

from swarm_nav.experiment.config import DEFAULT_CONFIG, ConfigError, load_experiment


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="run_experiment.py", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", type=Path, default=None,
                        help=f"experiment YAML (default: {DEFAULT_CONFIG.name})")
    parser.add_argument("--out", type=Path, default=None,
                        help="output directory (default: runs/<timestamp>)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY.PATH=VALUE", help="override a config value (repeatable)")
    parser.add_argument("--jobs", type=int, default=1, help="trials in parallel (default 1)")
    parser.add_argument("--no-record", action="store_true", help="do not record bags")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--no-plots", action="store_true",
                        help="no plots (DIR/plots/) and no trajectory pictures")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    return args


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


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        experiment = load_experiment(args.config, args.overrides)
    except ConfigError as exc:
        print(f"run_experiment.py: config error: {exc}", file=sys.stderr)
        return 2
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    out_dir = args.out or Path("runs") / f"{stamp}-{experiment.config.name}"
    if out_dir.exists() and any(out_dir.iterdir()):
        print(f"run_experiment.py: error: --out {out_dir}: exists and is not empty",
              file=sys.stderr)
        return 2

    # Imported late: a bad config is reported without loading the heavier modules.
    from swarm_nav.experiment import supervisor
    from swarm_nav.experiment.sweep import run_sweep, trial_specs, write_summaries

    specs = trial_specs(experiment)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "config.yaml").write_text(yaml.safe_dump(experiment.resolved, sort_keys=False))
    (out_dir / "run.json").write_text(json.dumps({
        "config_source": experiment.source, "config_digest": experiment.digest,
        "overrides": args.overrides, "jobs": args.jobs, "record": not args.no_record
        and experiment.config.runtime.record, "trials": len(specs), "pid": os.getpid(),
        "started": datetime.datetime.now().isoformat(timespec="seconds"),
    }, indent=2))
    print(f"{len(specs)} trial(s) of '{experiment.config.name}' -> {out_dir}", file=sys.stderr)

    stop = threading.Event()
    on_signal = StopOnSignal(stop)
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_signal)
    results: list[dict] = []
    code = 0
    try:
        results = run_sweep(experiment, out_dir, jobs=args.jobs,
                            record=False if args.no_record else None, stop_event=stop,
                            progress=not args.quiet)
        if on_signal.signum is not None:
            code = 130
    except KeyboardInterrupt:
        code = 130
    except Exception as exc:  # report any runtime failure as exit 1
        print(f"run_experiment.py: runtime failure: {exc!r}", file=sys.stderr)
        code = 1
    finally:
        stop.set()
        supervisor.stop_everything(timeout_s=10.0)
    done = sorted({r["trial_id"]: r for r in results}.values(), key=lambda r: r["trial_id"])
    if done:
        table = write_summaries(out_dir, done)
        print(table)
        if not args.no_plots:
            write_plots(out_dir, done)
    if code == 0 and any(r["outcome"] == "error" for r in done):
        print("some trials ended in error: see their trial.json 'problems'", file=sys.stderr)
    print(f"results: {out_dir.resolve()}  (summary.csv, trials/<id>/trial.json"
          f"{', trials/<id>/bag/' if not args.no_record else ''})")
    return code


if __name__ == "__main__":
    sys.exit(main())
