"""`swarm-nav render BAG -o FILE.png|FILE.gif`: a trial drawn from its bag
(analysis/render.py)."""

from __future__ import annotations

import argparse

from swarm_nav.tools.ros_env import ToolError
from swarm_nav.tools.verbs.arguments import nonnegative_float, positive_float, positive_int

HELP = "draw a trial from its bag (PNG or animated GIF)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", metavar="BAG", help="bag directory or .mcap file")
    parser.add_argument("-o", "--output", required=True, metavar="FILE",
                        help="FILE.png (a picture) or FILE.gif (an animation)")
    parser.add_argument("--time", type=nonnegative_float, metavar="S",
                        help="PNG: sim time to show, links included (default: the end)")
    parser.add_argument("--fps", type=positive_int, default=10, help="GIF frames per second")
    parser.add_argument("--every", type=positive_int, default=10, metavar="N",
                        help="GIF: one frame every N ticks (default 10)")
    parser.add_argument("--arena-side", type=positive_float, metavar="M",
                        help="arena side in m (default: from the trial's params.yaml)")
    parser.add_argument("--map", metavar="MAP.yaml",
                        help="the arena's map_server map, its obstacles drawn (default: "
                             "arena.map of the trial's params.yaml)")
    parser.add_argument("--by-mode", action="store_true",
                        help="colour each robot by its transmitted behaviour (adaptive's "
                             "cardinality/can, hoff_cardinality's beacons)")


def main(args: argparse.Namespace) -> int:
    from swarm_nav.analysis.render import render_bag
    from swarm_nav.tools.bag import say_if_torn

    try:
        drawn = render_bag(args.bag, args.output, args.time, args.fps, args.every,
                           args.arena_side, allow_incomplete=say_if_torn(args.bag),
                           by_mode=args.by_mode, map_path=args.map)
    except ValueError as exc:
        raise ToolError(str(exc)) from None
    if "frames" in drawn:
        print(f"{drawn['file']}: {drawn['frames']} frames of {drawn['robots']} robots, "
              f"0 .. {drawn['last_time_s']:.1f} s")
    else:
        print(f"{drawn['file']}: {drawn['robots']} robots at t = {drawn['time_s']:.1f} s "
              f"(tick {drawn['tick']}), {drawn['links']} IR links")
    return 0
