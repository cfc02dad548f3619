"""Planning figures of the decisive study's sequential design, from synthetic studies only.

    python bench/decisive_planning.py [--studies 4000] [--max-pairs 300] [--looks 5]
                                      [--sd 0.5 0.7 0.9]

No trial runs here. For each claim of docs/RULES_V2.md and a few assumed true gains, it draws
--studies synthetic studies whose paired log ratios are normal (the true theta, SD --sd, no
timeouts, every trial reaching T), runs them through the very decision path the runner uses
(claims_v2.look_arrays, pooled_arrays, claim_z, decide: Holm across the claim's populations,
O'Brien-Fleming boundaries at the looks of the design, 4 arrangements a batch) and prints, per
(SD, true gain): how often the claim is decided by --max-pairs (every population of it, for (c)
the pool 10-12), how often it holds and does not hold, and the mean pairs a population spent.
What it tells: which claims the study can expect to decide, and what it may cost. It is a
planning figure: the real spread differs by population and the real log ratios are not
normal (ties at 3 robots, timeouts).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from swarm_nav.analysis import claims_v2  # noqa: E402
from swarm_nav.analysis.sequential import Design  # noqa: E402

ARRANGEMENTS = 4  # a batch: one repeat of the four arrangements (the study's lattice)
# claim -> its populations at the paper's setting, and the true gains to try (the same at each)
SCENARIOS = {
    "b": ([3, 4, 5], (0.0, claims_v2.PAPER_GAIN, 0.10, 0.15, 0.20)),
    "a": ([6, 7, 8, 9], (0.0, 0.05, 0.10, 0.20)),
    "c": ([10, 11, 12], (0.0, -0.05, -0.10, -0.20)),
}


def simulate(claim: str, populations: list[int], gain: float, sd: float, design: Design,
             studies: int, rng: np.random.Generator) -> dict:
    sizes = design.sizes
    theta = claims_v2.theta_of_gain(gain)
    arrays = {}
    for n in populations:
        d = rng.normal(theta, sd, size=(studies, design.max_pairs))
        reached = np.ones_like(d, dtype=bool)
        arrays[n] = claims_v2.look_arrays(d, reached, reached, sizes)
    pooled = claim == "c" and all(n in claims_v2.POOL_C for n in populations)
    if pooled:
        arrays[claims_v2.POOL] = claims_v2.pooled_arrays([arrays[n] for n in populations])
    z, hyps = claims_v2.claim_z(claim, arrays)
    fractions = np.tile(np.array(sizes) / design.max_pairs, (len(hyps), 1))
    rejected_at = claims_v2.decide(z, hyps, fractions)
    decisions = {u: claims_v2.unit_decisions(rejected_at, hyps, u) for u in arrays}
    looks = np.array(sizes)
    if pooled:  # the claim is the pool's; its populations run while the pool is open
        decided, holds = decisions[claims_v2.POOL]
        pool_pairs = np.where(decided >= 0, looks[np.maximum(decided, 0)], design.max_pairs)
        spent = []
        for n in populations:
            own, _ = decisions[n]
            mine = np.where(own >= 0, looks[np.maximum(own, 0)], design.max_pairs)
            spent.append(np.maximum(mine, pool_pairs))
        claim_decided, claim_holds = decided >= 0, (decided >= 0) & holds
        claim_not = (decided >= 0) & ~holds
    else:
        every = np.ones(studies, dtype=bool)
        any_not = np.zeros(studies, dtype=bool)
        spent = []
        for n in populations:
            decided, holds = decisions[n]
            every &= decided >= 0
            any_not |= (decided >= 0) & ~holds
            spent.append(np.where(decided >= 0, looks[np.maximum(decided, 0)],
                                  design.max_pairs))
        all_hold = np.ones(studies, dtype=bool)
        for n in populations:
            decided, holds = decisions[n]
            all_hold &= (decided >= 0) & holds
        claim_decided = every | any_not  # one "does not hold" decides the claim
        claim_holds, claim_not = all_hold, any_not
    return {"decided": float(claim_decided.mean()), "holds": float(claim_holds.mean()),
            "not_holds": float(claim_not.mean()),
            "pairs": float(np.mean(np.stack(spent)))}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--studies", type=int, default=4000)
    parser.add_argument("--max-pairs", type=int, default=300)
    parser.add_argument("--looks", type=int, default=5)
    parser.add_argument("--sd", type=float, nargs="+", default=[0.5, 0.7, 0.9])
    parser.add_argument("--seed", type=int, default=25)
    args = parser.parse_args(argv)
    design = Design(args.max_pairs, args.looks, ARRANGEMENTS)
    rng = np.random.default_rng(args.seed)
    print(f"design: --max-pairs {design.max_pairs} --looks {design.looks}, looks at "
          f"{', '.join(map(str, design.sizes))} pairs; {args.studies} synthetic studies a row")
    print(f"{'claim':5} {'SD':>4} {'true gain':>9} {'decided':>8} {'holds':>6} "
          f"{'not holds':>9} {'pairs/pop':>9}")
    for claim, (populations, gains) in SCENARIOS.items():
        for sd in args.sd:
            for gain in gains:
                r = simulate(claim, populations, gain, sd, design, args.studies, rng)
                print(f"({claim})  {sd:4.1f} {100 * gain:+8.1f}% {100 * r['decided']:7.1f}% "
                      f"{100 * r['holds']:5.1f}% {100 * r['not_holds']:8.1f}% "
                      f"{r['pairs']:9.0f}")
    se = [sd / math.sqrt(design.max_pairs) for sd in args.sd]
    print("standard error of theta at max pairs: "
          + ", ".join(f"SD {sd:g}: {s:.4f}" for sd, s in zip(args.sd, se, strict=True)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
