"""Sweep throughput: trials per minute of one sweep, on each way of running it.

    python bench/sweep_throughput.py [--trials 200] [--modes processes-1 processes-2 ...]
                                     [--against CHECKOUT] [--rounds 1]
                                     [--out bench/sweep_results.json]

The sweep: populations 6 to 12, the default 2 m arena, can and cardinality, random placements
(as many arrangements as it takes to reach --trials), no bags, a 600 s sim-time limit: the
shape of a study. Each mode runs the same trials with run_experiment.py, exactly as a user
would, and the figure is trials / wall minutes of the whole command (start-up, summary and
plots included). Modes:
- processes-1 / processes-2: every robot its own ROS process, --jobs 1 / 2;
- inprocess-2: the in-process backend, --jobs 2 (two worker processes);
- cluster-local-2: the in-process backend on `--cluster local:2` (two Dask worker processes).
Also the in-process runner's real-time factor at 12 robots (one trial, median of 5 repeats)
and a profile of where its time goes (cProfile, top functions by own time).
--against runs every mode a second time with another checkout's run_experiment.py and
swarm_nav (e.g. an export of main), alternating the two --rounds times (which goes first
alternates too), and prints each mode's median trials per minute of both and the median of the
per-round ratios (this checkout / the other): both see the same machine load.
Nothing here asserts: it prints numbers and adds them to --out (one entry per invocation).
"""

from __future__ import annotations

import argparse
import cProfile
import csv
import io
import json
import os
import pstats
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from swarm_nav.experiment.config import load_experiment  # noqa: E402
from swarm_nav.experiment.inprocess import run_trial  # noqa: E402
from swarm_nav.experiment.sweep import trial_specs  # noqa: E402

MODES = {
    "processes-1": ["--jobs", "1"],
    "processes-2": ["--jobs", "2"],
    "inprocess-2": ["--backend", "inprocess", "--jobs", "2"],
    "cluster-local-2": ["--backend", "inprocess", "--cluster", "local:2"],
}
POPULATIONS = [6, 7, 8, 9, 10, 11, 12]
# Issue 26: the in-process sweep at least this many times today's main's trials per minute.
SWEEP_TARGET = 3.0
ALGORITHMS = ["can", "cardinality"]


def sweep_overrides(trials: int) -> list[str]:
    per_cell = max(1, -(-trials // (len(POPULATIONS) * len(ALGORITHMS))))
    return [f"populations={POPULATIONS}", f"algorithms=[{','.join(ALGORITHMS)}]",
            "placement.mode=random", f"placement.max_arrangements={per_cell}",
            "placement.arrangements=all", "timing.time_limit_s=600", "name=throughput"]


def run_mode(mode: str, overrides: list[str], work: Path, checkout: Path = REPO) -> dict:
    out = work / mode
    argv = [sys.executable, str(checkout / "run_experiment.py"), "--out", str(out), "--quiet",
            "--no-record", "--no-plots", *MODES[mode]]
    for item in overrides:
        argv += ["--set", item]
    # The checkout's own swarm_nav in the command and its workers, whatever is installed.
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    started = time.monotonic()
    cpu_before = _children_cpu_s()
    done = subprocess.run(argv, cwd=checkout, capture_output=True, text=True, env=env)
    wall = time.monotonic() - started
    cpu = _children_cpu_s() - cpu_before
    if done.returncode != 0:
        return {"mode": mode, "error": done.stderr[-2000:]}
    with open(out / "summary.csv") as fh:
        rows = list(csv.DictReader(fh))
    sim = sum(float(r["sim_duration_s"] or 0) for r in rows)
    return {"mode": mode, "trials": len(rows), "wall_s": round(wall, 1),
            "trials_per_min": round(60 * len(rows) / wall, 1),
            # The command's and its workers' CPU time: on a loaded machine the wall time
            # measures the load as much as the code, the CPU time much less.
            "cpu_s": round(cpu, 1), "trials_per_cpu_min": round(60 * len(rows) / cpu, 1),
            "sim_s_per_wall_s": round(sim / wall, 1),
            "outcomes": {o: sum(r["outcome"] == o for r in rows)
                         for o in sorted({r["outcome"] for r in rows})}}


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def inprocess_rtf_12(repeats: int = 5) -> dict:
    experiment = load_experiment(None, ["populations=[12]", "algorithms=[cardinality]"])
    spec = trial_specs(experiment)[0]
    rtfs = []
    for _ in range(repeats):
        started = time.perf_counter()
        result = run_trial(spec.world, spec.controller, spec.roster, spec.seed)
        rtfs.append(result.sim_time_s / (time.perf_counter() - started))
    profile = cProfile.Profile()
    profile.enable()
    run_trial(spec.world, spec.controller, spec.roster, spec.seed)
    profile.disable()
    text = io.StringIO()
    pstats.Stats(profile, stream=text).sort_stats("tottime").print_stats(15)
    return {"rtf_median": round(statistics.median(rtfs), 1),
            "rtf_min": round(min(rtfs), 1), "rtf_max": round(max(rtfs), 1),
            "ticks": result.ticks, "outcome": result.outcome, "profile": text.getvalue()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=200)
    parser.add_argument("--modes", nargs="+", default=list(MODES), choices=list(MODES))
    parser.add_argument("--against", type=Path, help="another checkout to alternate with")
    parser.add_argument("--rounds", type=int, default=1, help="runs of each mode (and checkout)")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "sweep_results.json")
    args = parser.parse_args()
    checkouts = [REPO] if args.against is None else [REPO, args.against.resolve()]
    # Read --out before the sweep, not after it: an unreadable file then costs nothing measured.
    earlier = earlier_invocations(args.out)
    overrides = sweep_overrides(args.trials)
    load = os.getloadavg()[0]
    started_utc = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    print(f"sweep: {overrides}; load average at start {load:.1f} on {os.cpu_count()} cores")
    results = []
    against: list[dict] = []
    with tempfile.TemporaryDirectory(prefix="swarm_nav-throughput-") as tmp:
        for mode in args.modes:
            for k in range(args.rounds):
                order = checkouts if k % 2 == 0 else checkouts[::-1]
                for checkout in order:
                    work = Path(tmp) / f"{len(results) + len(against)}"
                    row = run_mode(mode, overrides, work, checkout)
                    row["checkout"], row["round"] = str(checkout), k
                    (results if checkout == REPO else against).append(row)
                    print(json.dumps(row), flush=True)
    rtf = inprocess_rtf_12()
    print(f"in-process RTF at 12 robots: {rtf['rtf_median']}x [{rtf['rtf_min']}, "
          f"{rtf['rtf_max']}] over {rtf['ticks']} ticks ({rtf['outcome']}); target 500x")
    print(rtf["profile"])
    print(f"{'mode':<16} {'trials':>6} {'wall s':>8} {'trials/min':>10} {'sim s / wall s':>14}")
    for row in results:
        if "error" in row:
            print(f"{row['mode']:<16} failed: {row['error'][-300:]}")
            continue
        print(f"{row['mode']:<16} {row['trials']:>6} {row['wall_s']:>8} "
              f"{row['trials_per_min']:>10} {row['sim_s_per_wall_s']:>14}")
    if against:
        print(f"against {args.against}: trials per minute, medians of {args.rounds} rounds")
        for mode in args.modes:
            ours = [r for r in results if r["mode"] == mode and "error" not in r]
            theirs = [r for r in against if r["mode"] == mode and "error" not in r]
            ratios = [a["trials_per_min"] / b["trials_per_min"] for a in ours for b in theirs
                      if a["round"] == b["round"]]
            cpu_ratios = [a["trials_per_cpu_min"] / b["trials_per_cpu_min"] for a in ours
                          for b in theirs if a["round"] == b["round"]]
            if ours and theirs and ratios:
                ratio = statistics.median(ratios)
                print(f"{mode:<16} this {statistics.median(r['trials_per_min'] for r in ours)}"
                      f" other {statistics.median(r['trials_per_min'] for r in theirs)}"
                      f" this / other {ratio:.2f}; per CPU minute this "
                      f"{statistics.median(r['trials_per_cpu_min'] for r in ours)} other "
                      f"{statistics.median(r['trials_per_cpu_min'] for r in theirs)} this / other "
                      f"{statistics.median(cpu_ratios):.2f}")
                if mode == "inprocess-2":
                    print(f"issue 26's target, in-process --jobs 2 >= {SWEEP_TARGET:g}x today's "
                          f"main: {ratio:.2f}x ({'met' if ratio >= SWEEP_TARGET else 'missed'})")
    record = {"measured_utc": started_utc, "overrides": overrides, "load_average_start": load,
              "modes": results, "inprocess_rtf_12": rtf}
    if against:
        record["against"] = {"checkout": str(args.against), "modes": against}
    args.out.write_text(json.dumps({"invocations": [*earlier, record]}, indent=2))
    return 0


def earlier_invocations(path: Path) -> list[dict]:
    """The invocations already in --out, so that each run adds to the record (a file of one
    bare invocation, the format before 2026-12-16, counts as one)."""
    if not path.exists():
        return []
    data = json.loads(path.read_text())
    return data.get("invocations", [data])


if __name__ == "__main__":
    sys.exit(main())
