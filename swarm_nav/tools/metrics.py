"""`swarm-nav metrics`: a trial's metrics recomputed from its bag (record/metrics.py), and
compared with the trial.json beside the bag when there is one."""

from __future__ import annotations

import json
import math
import os
from typing import Any

from swarm_nav.record.metrics import (
    metrics_from_bag,
    trial_dir_of,  # not render: no matplotlib here
)


def _same(a: Any, b: Any) -> bool:
    if a is None or b is None or isinstance(a, str) or isinstance(b, str):
        return a == b
    return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=1e-12)


def metrics_report(bag: str | os.PathLike[str], allow_incomplete: bool = False) -> dict:
    """{"bag", "from_bag": the metrics, "states_complete", "trial_json": the same keys of the
    trial.json beside the bag (None without one)} and, with a trial.json, "equal": per key
    whether the bag's value is the recorded one."""
    from_bag = metrics_from_bag(bag, allow_incomplete=allow_incomplete)
    computed = from_bag.as_dict()
    trial_dir = trial_dir_of(bag)
    recorded = None
    if trial_dir is not None and (trial_dir / "trial.json").is_file():
        trial = json.loads((trial_dir / "trial.json").read_text())
        recorded = {k: trial[k] for k in computed if k in trial}
    report = {"bag": str(bag), "from_bag": computed,
              # False: the recorder missed /world/state messages (the path has holes)
              "states_complete": from_bag.states_complete, "trial_json": recorded}
    if recorded is not None:
        report["equal"] = {k: _same(computed[k], v) for k, v in recorded.items()}
        if computed.get("outcome") == "error" and recorded.get("outcome") == "interrupted":
            # A bag recorded before TRIAL_ABORTED was published has no end event.
            report["equal"]["outcome"] = True
    return report
