"""`swarm-nav topics`: the topics of a running graph, like `ros2 topic list` (tools/topics.py)."""

from __future__ import annotations

import argparse

from swarm_nav.tools.verbs.arguments import add_graph_options, positive_float

HELP = "list the topics of a running graph"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-t", "--show-types", action="store_true",
                        help="additionally show each topic's type")
    parser.add_argument("-c", "--count-topics", action="store_true",
                        help="only print the number of topics")
    parser.add_argument("-v", "--verbose", action="store_true",
                        help="publishers and subscribers per topic")
    parser.add_argument("--include-hidden-topics", action="store_true",
                        help="also list hidden topics")
    parser.add_argument("--spin-time", type=positive_float, default=1.0, metavar="S",
                        help="seconds of discovery at least (default 1.0); then until the "
                             "graph has not changed for 1 s and, with --trial, every node of "
                             "the trial is in it")
    parser.add_argument("--max-wait", type=positive_float, default=10.0, metavar="S",
                        help="give discovery at most S seconds to settle (default 10); past "
                             "that the list is printed with a warning that it may be partial, "
                             "exit 1")
    add_graph_options(parser)


def main(args: argparse.Namespace) -> int:
    from swarm_nav.tools.ros_env import find_running_trial, select_domain
    from swarm_nav.tools.topics import list_topics

    # A trial's running.json names its nodes: the list waits for all of them.
    nodes = (find_running_trial(args.trial).nodes
             if args.domain is None and args.trial is not None else ())
    return list_topics(select_domain(args.domain, args.trial), args.show_types,
                       args.count_topics, args.verbose, args.include_hidden_topics,
                       args.spin_time, expected_nodes=nodes, max_wait_s=args.max_wait)
