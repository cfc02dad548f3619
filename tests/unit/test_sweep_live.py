"""With --live, a sweep's progress line names the trial the Foxglove bridge serves."""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

from swarm_nav.experiment.config import load_experiment
from swarm_nav.experiment.processes import LIVE
from swarm_nav.experiment.sweep import Pool, run_sweep


def test_progress_line_names_the_live_trial(tmp_path, capsys) -> None:
    experiment = load_experiment(None, ["repeats=2", "runtime.live_port=8765"])
    claimed: list[tuple[str, bool]] = []

    def trial(spec, trial_dir):
        # What run_trial_processes does with the live slot, around a trial that takes a while.
        live = LIVE.claim(spec.trial_id)
        claimed.append((spec.trial_id, live))
        try:
            time.sleep(1.2 if live else 0.0)
        finally:
            if live:
                LIVE.release(spec.trial_id)
        return {"trial_id": spec.trial_id, "outcome": "timeout"}

    with ThreadPoolExecutor(max_workers=2) as executor:
        pool = Pool(submit=lambda spec, d: executor.submit(trial, spec, d), slots=2,
                    on_stop=lambda: None, close=lambda: None)
        results = run_sweep(experiment, tmp_path, jobs=2, progress=True, pool=pool)
    assert len(results) == 2
    # Two trials at once, one port: exactly one of them was served.
    assert sorted(live for _, live in claimed) == [False, True]
    served = next(trial_id for trial_id, live in claimed if live)
    assert f"live: {served}" in capsys.readouterr().err
    assert LIVE.trial_id is None
