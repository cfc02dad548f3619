"""`swarm-nav plot RUN_DIR`: Fig. 4, the success rates and Table I of a run directory
(analysis/plots.py)."""

from __future__ import annotations

import argparse

HELP = "plots and Table I of a run directory"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run_dir", metavar="RUN_DIR", help="what run_experiment.py wrote")
    parser.add_argument("-o", "--output", metavar="DIR", help="default: RUN_DIR/plots")


def main(args: argparse.Namespace) -> int:
    from swarm_nav.analysis.plots import make_plots

    for path in make_plots(args.run_dir, args.output).values():
        print(path)
    return 0
