"""The crowding measures of a run (docs/algorithms.md, "Crowding measured"): per algorithm and
population, the crowding counts per minute of sim time and the shares of D's ticks in each mode
group. Claim (c)'s congestion is made of them; v2.py shows them beside it."""

from __future__ import annotations

import math
from collections.abc import Sequence

from swarm_nav.analysis.markdown import md_table
from swarm_nav.analysis.run import Run
from swarm_nav.analysis.tables import algorithms_of

CROWDING_COUNTS = (("robot_contacts", "robot contacts"),
                   ("robot_avoidances", "avoidance starts, robots"),
                   ("wall_avoidances", "avoidance starts, walls"),
                   ("corrective_moves", "corrective moves"))
CROWDING_SHARES = (("d_walk_share", "walking"), ("d_avoid_share", "avoiding"),
                   ("d_steer_share", "steering to a goal"))


def crowding_table(rows: Sequence[dict]) -> str:
    """Per algorithm and population, over the trials that measured it: each crowding count
    per minute of sim time (the trials' counts over their summed durations) and the mean share
    of D's ticks in each mode group. Empty when no trial measured it."""
    cells: dict[tuple[str, int], list[dict]] = {}
    for r in rows:
        if r.get("robot_contacts") is not None and r.get("sim_duration_s"):
            cells.setdefault((r["algorithm"], r["population"]), []).append(r)
    if not cells:
        return ""
    order = {a: i for i, a in enumerate(algorithms_of(rows))}
    header = ["algorithm", "robots", "n", *[f"{name} / min" for _, name in CROWDING_COUNTS],
              *[f"D {name}" for _, name in CROWDING_SHARES]]
    lines = []
    for (algorithm, population), trials in sorted(
            cells.items(), key=lambda kv: (kv[0][1], order.get(kv[0][0], 99))):
        minutes = math.fsum(r["sim_duration_s"] for r in trials) / 60.0
        line: list = [algorithm, population, len(trials)]
        for key, _ in CROWDING_COUNTS:
            counts = [r[key] for r in trials if r.get(key) is not None]
            line.append(f"{math.fsum(counts) / minutes:.2f}"
                        if len(counts) == len(trials) else "-")
        for key, _ in CROWDING_SHARES:
            shares = [r[key] for r in trials if r.get(key) is not None]
            line.append(f"{100 * math.fsum(shares) / len(shares):.0f} %" if shares else "-")
        lines.append(line)
    return md_table(header, lines)


def crowding_section(run: Run) -> str:
    table = crowding_table(run.rows)
    if not table:
        return ""
    return ("Measured per trial by the world and the robots (docs/algorithms.md, \"Crowding "
            "measured\"): starts of a contact between two robot bodies; starts of obstacle "
            "avoidance, by what the nearest triggering ray saw (another robot or a wall); "
            "corrective moves started by F-robots; and the share of D's ticks walking "
            "(run or turn), avoiding, and steering to a goal (a sender, a remembered position, "
            "a beacon, or T heard directly). Counts per minute of sim time over the cell's "
            "trials, shares their mean.\n\n" + table)

