"""Argument types and options that several verbs share."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any


def checked(convert: Callable[[str], Any], kind: str, ok: Callable[[Any], bool],
            rule: str) -> Callable[[str], Any]:
    """An argparse type: `convert`, then `ok`, each failure a one-line usage error."""
    def parse(text: str) -> Any:
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {kind}") from None
        if not ok(value):
            raise argparse.ArgumentTypeError(f"{text} must be {rule}")
        return value
    return parse


positive_float = checked(float, "a number", lambda v: v > 0, "> 0")
nonnegative_float = checked(float, "a number", lambda v: not v < 0, ">= 0")
positive_int = checked(int, "an integer", lambda v: v >= 1, ">= 1")


def add_graph_options(parser: argparse.ArgumentParser) -> None:
    """--domain N or --trial DIR: which ROS graph a verb joins (ros_env.select_domain)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--domain", type=int, metavar="N",
                       help="ROS domain id to join (with LOCALHOST discovery, as trials use)")
    group.add_argument("--trial", metavar="DIR",
                       help="join the running trial in DIR (a trial directory, or a run "
                            "directory with one running trial)")
