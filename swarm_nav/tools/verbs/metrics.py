"""`swarm-nav metrics BAG [--check]`: the trial's metrics from its bag, against its trial.json
(tools/metrics.py)."""

from __future__ import annotations

import argparse
import json
import sys

from swarm_nav.tools import PROG

HELP = "trial metrics recomputed from a bag"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", metavar="BAG", help="bag directory or .mcap file")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 unless they equal the trial.json beside the bag")


def main(args: argparse.Namespace) -> int:
    from swarm_nav.tools.bag import say_if_torn
    from swarm_nav.tools.metrics import metrics_report

    report = metrics_report(args.bag, allow_incomplete=say_if_torn(args.bag))
    print(json.dumps(report, indent=2))
    if args.check:
        if report["trial_json"] is None:
            print(f"{PROG} metrics: no trial.json beside {args.bag}", file=sys.stderr)
            return 1
        return 0 if all(report["equal"].values()) else 1
    return 0
