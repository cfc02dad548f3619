"""swarm-nav: the project's own small ROS tools (ros2cli and rosbag2 are not in the wheels).

    swarm-nav topics [-t] [-c] [-v] [--domain N | --trial DIR]  like `ros2 topic list`
    swarm-nav echo TOPIC [TYPE] [--once] [--field a.b]      like `ros2 topic echo`
    swarm-nav bag info BAG                                  like `ros2 bag info`
    swarm-nav bag replay BAG [--rate R] [--topics T ...]    like `ros2 bag play`
    swarm-nav bag replay BAG --foxglove [PORT]              ... served to Foxglove instead
    swarm-nav bag recover BAG [-o OUT | --in-place]         repair a killed recorder's bag
    swarm-nav render BAG -o FILE.png|FILE.gif [--time S] [--by-mode]  trajectories, roles, links
    swarm-nav plot RUN_DIR                                  Fig. 4, success rate, Table I
    swarm-nav report RUN_DIR... -o REPORT.md                the reproduction report
    swarm-nav metrics BAG [--check]                         outcome, time to target, D path
    swarm-nav env --trial DIR | --domain N                  eval it: the real ros2 CLI joins

Exit codes: 0 done (also after Ctrl-C), 1 runtime failure (topics: a list that may be partial),
2 usage error.
The ROS verbs (topics, echo, bag replay) import rclpy when they run; the others (and bag
replay --foxglove) never do.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from swarm_nav.tools import PROG
from swarm_nav.tools.ros_env import ToolError
from swarm_nav.tools.verbs import bag, echo, env, metrics, plot, render, report, topics

# Each verb's module owns its arguments and its main (tools/verbs/); here they are registered,
# in the order `swarm-nav --help` lists them.
VERBS = {"topics": topics, "echo": echo, "bag": bag, "render": render, "plot": plot,
         "env": env, "report": report, "metrics": metrics}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=__doc__.split("\n\n", 1)[1])
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", required=True)
    for name, verb in VERBS.items():
        verb.add_arguments(verbs.add_parser(name, help=verb.HELP))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
    except SystemExit as exc:  # usage error (2) or --help (0): argparse has printed it
        return int(exc.code or 0)
    try:
        return VERBS[args.verb].main(args)
    except (ToolError, FileNotFoundError) as exc:
        print(f"{PROG} {args.verb}: error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, BrokenPipeError):
        return 0


if __name__ == "__main__":
    sys.exit(main())
