"""CPU time of an in-process tick in a map with obstacles against the open arena (issue 29's
target: the cluttered map within 1.5x of the open arena at 12 robots).

    python bench/map_tick.py [--map cluttered] [--robots 12] [--ticks 1500] [--rounds 5]
                             [--algorithm can] [--repeats 3]

Runs experiment.inprocess.run_trial on the rosters of config/maps/run_<map>.yaml (arrangement 0,
repeats 0..R-1), once with the map (arena.map) and once with the same rosters in the open 2 m
arena (no map), alternating the two round by round so both see the same machine load, and
prints the median over --rounds of process_time per tick and the median of the per-round ratios
(map / open). The two runs have different trajectories (the obstacles change them): averaging
over --repeats seeds keeps that apart from the cost of the code. Nothing is asserted.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from swarm_nav.core.params import ArenaParams  # noqa: E402
from swarm_nav.experiment.config import load_experiment  # noqa: E402
from swarm_nav.experiment.inprocess import run_trial  # noqa: E402
from swarm_nav.experiment.sweep import trial_specs  # noqa: E402


def _cpu_per_tick(specs, world_of, ticks: int) -> float:
    cpu, total = 0.0, 0
    for spec in specs:
        start = time.process_time()
        result = run_trial(world_of(spec), spec.controller, spec.roster, spec.seed,
                           max_ticks=ticks)
        cpu += time.process_time() - start
        total += result.poses.shape[0] - 1
    return cpu / total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--map", default="cluttered")
    parser.add_argument("--robots", type=int, default=12)
    parser.add_argument("--ticks", type=int, default=1500)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--algorithm", default="can")
    args = parser.parse_args()
    experiment = load_experiment(
        ROOT / "config" / "maps" / f"run_{args.map}.yaml",
        [f"algorithms=[{args.algorithm}]", f"populations=[{args.robots}]",
         f"repeats={args.repeats}", "placement.arrangements=[0]"])
    specs = trial_specs(experiment)
    side = experiment.config.arena.side_m

    def with_map(spec):
        return spec.world

    def without(spec):
        return dataclasses.replace(spec.world, arena=ArenaParams(side_m=side))

    mapped, plain, ratios = [], [], []
    for _ in range(args.rounds):
        a = _cpu_per_tick(specs, with_map, args.ticks)
        b = _cpu_per_tick(specs, without, args.ticks)
        mapped.append(a)
        plain.append(b)
        ratios.append(a / b)
    print(f"{args.map}, {args.robots} robots, {args.algorithm}, {len(specs)} trials x "
          f"<= {args.ticks} ticks, {args.rounds} rounds")
    print(f"  map : {statistics.median(mapped) * 1e3:.3f} ms CPU per tick")
    print(f"  open: {statistics.median(plain) * 1e3:.3f} ms CPU per tick")
    print(f"  ratio map/open (median of rounds): {statistics.median(ratios):.2f}x")


if __name__ == "__main__":
    main()
