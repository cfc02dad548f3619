"""With --live, a sweep's progress line names the trial the Foxglove bridge serves."""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

from tqdm import tqdm

from swarm_nav.experiment import sweep
from swarm_nav.experiment.config import load_experiment
from swarm_nav.experiment.processes import LIVE
from swarm_nav.experiment.sweep import Pool, run_sweep


def test_progress_line_names_the_live_trial(tmp_path, capsys, monkeypatch) -> None:
    experiment = load_experiment(None, ["repeats=2", "runtime.live_port=8765"])
    claimed: list[tuple[str, bool]] = []
    waited: list[bool] = []
    both_claimed, named = threading.Event(), threading.Event()

    class Bar(tqdm):  # the sweep's progress bar, telling the test when it names a live trial
        def set_postfix_str(self, s="", refresh=True):
            super().set_postfix_str(s, refresh)
            if "live: " in s:
                named.set()

    monkeypatch.setattr(sweep, "tqdm", Bar)

    def trial(spec, trial_dir):
        # What run_trial_processes does with the live slot, around a trial that is still
        # running when the other one claims the slot too and when the progress line names it
        # (the waits' deadlines only bound a hang).
        live = LIVE.claim(spec.trial_id)
        claimed.append((spec.trial_id, live))
        if len(claimed) == 2:
            both_claimed.set()
        try:
            if live:
                waited.append(both_claimed.wait(60) and named.wait(60))
        finally:
            if live:
                LIVE.release(spec.trial_id)
        return {"trial_id": spec.trial_id, "outcome": "timeout"}

    with ThreadPoolExecutor(max_workers=2) as executor:
        pool = Pool(submit=lambda spec, d: executor.submit(trial, spec, d), slots=2,
                    on_stop=lambda: None, close=lambda: None)
        results = run_sweep(experiment, tmp_path, jobs=2, progress=True, pool=pool)
    assert len(results) == 2 and waited == [True]
    # Two trials at once, one port: exactly one of them was served.
    assert sorted(live for _, live in claimed) == [False, True]
    served = next(trial_id for trial_id, live in claimed if live)
    assert f"live: {served}" in capsys.readouterr().err
    assert LIVE.trial_id is None
