"""`swarm-nav bag info | replay | recover`: like `ros2 bag info` and `ros2 bag play`, and the
repair of a killed recorder's bag (tools/bag.py, tools/replay.py)."""

from __future__ import annotations

import argparse
import sys

from swarm_nav.tools.ros_env import ToolError
from swarm_nav.tools.verbs.arguments import nonnegative_float, positive_float

HELP = "inspect, replay or recover a bag"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    bag_verbs = parser.add_subparsers(dest="bag_verb", metavar="BAG_VERB", required=True)
    info = bag_verbs.add_parser("info", help="topics, types, counts, duration, start and end")
    info.add_argument("bag", metavar="BAG", help="bag directory or .mcap file")
    replay = bag_verbs.add_parser("replay", help="publish the recorded messages again")
    replay.add_argument("bag", metavar="BAG", help="bag directory or .mcap file")
    replay.add_argument("--rate", type=positive_float, default=1.0, metavar="R",
                        help="playback speed factor (default 1: the recorded pace)")
    replay.add_argument("--topics", nargs="+", metavar="TOPIC",
                        help="replay only these topics (names or fnmatch patterns)")
    replay.add_argument("--domain", type=int, metavar="N",
                        help="ROS domain id to publish on (with LOCALHOST discovery)")
    replay.add_argument("--loop", action="store_true", help="start again at the end")
    replay.add_argument("--delay", type=nonnegative_float, default=0.5, metavar="S",
                        help="seconds to wait for subscribers before the first message "
                             "(default 0.5)")
    replay.add_argument("--clock-hz", type=positive_float, default=40.0, metavar="HZ",
                        help="rate of the /clock synthesized for a bag without /clock "
                             "(default 40)")
    replay.add_argument("--no-clock", action="store_true", help="publish no /clock")
    replay.add_argument("--foxglove", nargs="?", type=int, const=8765, default=None,
                        metavar="PORT", help="serve the bag to Foxglove on ws://localhost:PORT "
                        "(default 8765) instead of publishing on ROS; playback starts when a "
                        "client subscribes")
    replay.add_argument("--wait-for-subscriber", nargs="+", action="extend", default=[],
                        metavar="TOPIC",
                        help="before the first message, wait until each TOPIC has a matched "
                             "subscriber (at most 60 s), then --delay")
    recover = bag_verbs.add_parser("recover", help="repair the bag of a killed recorder")
    recover.add_argument("bag", metavar="BAG", help="bag directory or .mcap file")
    where = recover.add_mutually_exclusive_group()
    where.add_argument("-o", "--output", metavar="DIR",
                       help="write the repaired bag here (default: BAG_recovered beside it)")
    where.add_argument("--in-place", action="store_true",
                       help="repair the bag itself (drops its torn tail)")


def main(args: argparse.Namespace) -> int:
    from swarm_nav.tools import bag

    if args.bag_verb == "info":
        sys.stdout.write(bag.describe(args.bag))
        return 0
    if args.bag_verb == "recover":
        print(bag.recover_bag(args.bag, args.output, args.in_place))
        return 0
    return _replay(args)


def _replay(args: argparse.Namespace) -> int:
    from swarm_nav.tools.replay import replay
    from swarm_nav.tools.ros_env import check_domain_id

    domain = None if args.domain is None else check_domain_id(args.domain)
    if args.foxglove is not None:
        if args.domain is not None:
            raise ToolError("--foxglove serves the bag over WebSocket: --domain does not apply")
        if args.wait_for_subscriber:
            raise ToolError("--foxglove plays when a client subscribes: --wait-for-subscriber "
                            "does not apply")
        from swarm_nav.tools.replay import serve_foxglove

        return serve_foxglove(args.bag, args.foxglove, args.rate, args.topics, args.loop,
                              args.delay)
    return replay(args.bag, domain, args.rate, args.topics, args.loop, args.delay,
                  args.clock_hz, not args.no_clock, wait_for=args.wait_for_subscriber)
