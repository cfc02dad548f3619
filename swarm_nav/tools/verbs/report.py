"""`swarm-nav report RUN_DIR... -o REPORT.md`: the reproduction report (analysis/report.py)."""

from __future__ import annotations

import argparse
from pathlib import Path

from swarm_nav.tools.ros_env import ToolError

HELP = "the reproduction report (Markdown and PNG figures) of run directories"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR",
                        help="what run_experiment.py wrote; the first that compares can and "
                             "cardinality at several populations is the primary run")
    parser.add_argument("-o", "--output", required=True, metavar="FILE.md",
                        help="the report; its figures go to <FILE>_figures/ beside it")
    parser.add_argument("--ablation", metavar="ABLATION.md",
                        help="bench/can_ablation.py's table (docs/ablation_can.md), included "
                             "as the report's section on the CAN baseline")


def main(args: argparse.Namespace) -> int:
    from swarm_nav.analysis.report import write_report

    if not args.output.endswith(".md"):
        raise ToolError(f"-o {args.output}: the report is Markdown, name it FILE.md")
    if args.ablation and not Path(args.ablation).is_file():
        raise ToolError(f"--ablation {args.ablation}: no such file")
    try:
        written = write_report(args.run_dirs, args.output, ablation=args.ablation)
    except ValueError as exc:
        raise ToolError(str(exc)) from exc
    for path in written.values():
        print(path)
    return 0
