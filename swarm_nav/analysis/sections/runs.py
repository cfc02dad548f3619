"""The runs of a report: how to make each again (its run_experiment.py command) and the table
of what each is (config, backend, trials, outcomes, sessions, the code they ran, wall times,
--verify) and how it differs from the primary run."""

from __future__ import annotations

from collections.abc import Sequence

from swarm_nav.analysis.markdown import fmt_duration, fmt_value, md_table
from swarm_nav.analysis.run import Run, config_difference
from swarm_nav.core.provenance import describe


def code_text(run: Run) -> str:
    """The code the run's sessions ran (run.json records each session's), each once, in order:
    a run resumed by other code shows both."""
    seen: list[str] = []
    for session in run.sessions or [{}]:
        text = describe(session.get("code"))
        if text not in seen:
            seen.append(text)
    return ", ".join(seen)


def command_of(run: Run) -> str:
    """The run_experiment.py command that makes this run directory again. The options that
    are config values (--backend, --verify, --no-record) are in run.json's overrides as the
    --set assignments they stand for; a sequential study's design (run.json's `sequential`)
    is its --until-decided --max-pairs --looks."""
    rj = run.run_json
    parts = ["python run_experiment.py", f"--config {rj.get('config_source', '?')}",
             f"--out {run.path}"]
    parts += [f"--set {o}" for o in rj.get("overrides", [])]
    design = rj.get("sequential")
    if isinstance(design, dict) and design.get("max_pairs") and design.get("looks"):
        parts.append(f"--until-decided --max-pairs {design['max_pairs']} "
                     f"--looks {design['looks']}")
    last = run.sessions[-1] if run.sessions else rj
    if last.get("cluster"):
        parts.append(f"--cluster {last['cluster']}")
    elif last.get("jobs", 1) != 1:
        parts.append(f"--jobs {last['jobs']}")
    return " ".join(parts)


def runs_table(runs: Sequence[Run], primary: Run | None) -> str:
    rows = []
    for run in runs:
        counts = run.outcome_counts()
        elapsed, total = run.wall_times()
        differs = ""
        if primary is not None and run is not primary:
            mine = run.flat
            keys = config_difference(mine, primary.flat,
                                     ignore=("name", "seed", "controller.algorithm"))
            differs = ", ".join(f"`{k}`={fmt_value(mine.get(k, '-'))}" for k in keys)
        backend = run.config.get("runtime", {}).get("backend", "processes")
        rows.append([f"`{run.path}`", run.name, backend, len(run.rows),
                     ", ".join(f"{k} {v}" for k, v in sorted(counts.items())),
                     run.started, len(run.sessions) or 1, code_text(run), fmt_duration(elapsed),
                     fmt_duration(total), run.verify_text(),
                     differs or ("(primary)" if run is primary else "")])
    return md_table(["run directory", "config", "backend", "trials", "outcomes", "started",
                   "sessions", "code", "wall time", "trials' wall time, summed",
                   "--verify (both backends)", "differs from the primary in"], rows)

