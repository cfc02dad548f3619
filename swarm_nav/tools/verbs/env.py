"""`swarm-nav env --trial DIR | --domain N`: the shell exports that let the real ros2 CLI join a
running trial's graph (tools/ros_env.py)."""

from __future__ import annotations

import argparse

HELP = ("shell exports that join a running trial's ROS graph (or a bag replay's domain): "
        "ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE, AMENT_PREFIX_PATH")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--trial", metavar="DIR",
                       help="a trial directory, or a run directory with one running trial")
    where.add_argument("--domain", type=int, metavar="N",
                       help="a domain id, as given to `swarm-nav bag replay --domain N`")


def main(args: argparse.Namespace) -> int:
    from swarm_nav.tools.ros_env import check_domain_id, find_running_trial, graph_exports

    domain = (check_domain_id(args.domain) if args.domain is not None
              else find_running_trial(args.trial).domain_id)
    print(graph_exports(domain))
    return 0
