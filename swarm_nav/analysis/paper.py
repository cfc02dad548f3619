"""The paper this study reproduces, and its numbers: one place for what the claims, the
report and the setup take from it (docs/REPRODUCTION_SETUP.md says where each comes from).

*Cooperative Navigation in Sparsely Populated Swarms* (Thyagaraj T, Venkat Chinta, Karun S and
Sumukh U, BMS Institute of Technology and Management): Section III is the setup, Section IV
the results."""

from __future__ import annotations

import math

TITLE = "Cooperative Navigation in Sparsely Populated Swarms"
MAX_POPULATION = 12  # Section 3.1: "twelve robots as the maximum population"
IR_RANGE_M = 0.40  # Section 3.1: IR emitters of 40 cm range
# (b), Section IV: cardinality "better with a gain in performance of over 4.8 per cent"
PAPER_GAIN = 0.048
# Table I: six robots, the time to completion (s) of configurations A to D, runs A and B
TABLE_I_POPULATION = 6
TABLE_I_S = ((198.27, 198.46), (197.84, 198.05), (198.13, 198.57), (198.28, 198.61))


def derived_arena_side_m(max_population: int = MAX_POPULATION, ir_range_m: float = IR_RANGE_M,
                         radius_m: float = 0.037) -> float:
    """The arena side from the robot radius, the IR range and the maximum population (the
    paper, Section 3.1, gives the recipe but not the number): at the maximum population the
    robots' IR discs (radius = the range) have together the area of the square that robot
    centres can reach, the arena less a radius along each wall:
    N pi R^2 = (L - 2 r)^2, so L = sqrt(N pi) R + 2 r. See docs/REPRODUCTION_SETUP.md."""
    return math.sqrt(max_population * math.pi) * ir_range_m + 2 * radius_m


def disc_coverage(population: int, side_m: float, ir_range_m: float, radius_m: float) -> float:
    """The robots' IR disc area over the area robot centres can reach (overlaps not removed)."""
    return population * math.pi * ir_range_m ** 2 / (side_m - 2 * radius_m) ** 2
