"""`swarm-nav echo`: a topic's messages as YAML, like `ros2 topic echo` (tools/topics.py)."""

from __future__ import annotations

import argparse

from swarm_nav.tools.ros_env import ToolError
from swarm_nav.tools.verbs.arguments import add_graph_options, positive_float

HELP = "print the messages of a topic as YAML"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("topic", metavar="TOPIC")
    parser.add_argument("type", nargs="?", metavar="TYPE",
                        help="message type pkg/msg/Type (default: from the graph)")
    parser.add_argument("--once", action="store_true", help="print one message and exit")
    parser.add_argument("--field", metavar="a.b",
                        help="print only this field ('.' for sub-fields, a number indexes a "
                             "sequence: robots.0.pose)")
    parser.add_argument("--timeout", type=positive_float, metavar="S",
                        help="stop after S seconds; exit 1 if nothing was printed")
    length = parser.add_mutually_exclusive_group()
    length.add_argument("-l", "--truncate-length", type=int, default=128, metavar="N",
                        help="truncate arrays, bytes and strings to N elements (default 128)")
    length.add_argument("-f", "--full-length", action="store_true",
                        help="never truncate")
    parser.add_argument("--no-arr", action="store_true", help="do not print array fields")
    parser.add_argument("--no-str", action="store_true", help="do not print string fields")
    parser.add_argument("--flow-style", action="store_true", help="YAML flow style")
    add_graph_options(parser)


def main(args: argparse.Namespace) -> int:
    from swarm_nav.tools.ros_env import select_domain
    from swarm_nav.tools.topics import echo

    if args.truncate_length is not None and args.truncate_length < 0:
        raise ToolError("--truncate-length must be >= 0")
    return echo(select_domain(args.domain, args.trial), args.topic, args.type, args.once,
                args.field, args.timeout, None if args.full_length else args.truncate_length,
                args.no_arr, args.no_str, args.flow_style)
