"""The primary run's setup: every setting the study fixes, its value in the run and where it
comes from (the paper, docs/REPRODUCTION_SETUP.md, or ours), the arena side against the one the
paper's recipe derives, and the robots' IR disc coverage."""

from __future__ import annotations

import os
from pathlib import Path

from swarm_nav.analysis.markdown import fmt_value, md_table
from swarm_nav.analysis.paper import (
    IR_RANGE_M,
    MAX_POPULATION,
    derived_arena_side_m,
    disc_coverage,
)
from swarm_nav.analysis.run import Run

SETUP_DOC = "docs/REPRODUCTION_SETUP.md"
REPO = Path(__file__).resolve().parents[3]

SETTINGS = (
    # (key, what, source)
    ("arena.side_m", "arena side (m)",
     f"derived: sqrt({MAX_POPULATION} pi) x IR range + 2 x robot radius (Section 3.1 gives the "
     "recipe, not the number; see " + SETUP_DOC + ")"),
    ("medium.ir_range_m", "IR range, centre to centre (m)",
     f"the paper, Section 3.1: {100 * IR_RANGE_M:g} cm"),
    ("robot.radius_m", "robot radius (m)", "docs/architecture.md §5.1: e-puck, 74 mm disc"),
    ("populations", "populations", "the paper, Section 4: from 9 down until navigation fails, "
     f"and above 9 for congestion; {MAX_POPULATION} its maximum"),
    ("algorithms", "algorithms",
     "the paper's two, and the random-walk floor (docs/architecture.md §6)"),
    ("placement.mode", "F-robot placement",
     "the paper, Section 3.1: F-robots spread uniformly, every arrangement (Fig. 3)"),
    ("placement.max_arrangements", "arrangements per population",
     "the paper's Fig. 3: four (A to D) for six robots"),
    ("placement.corner_margin_m", "D and T from both walls of their corner (m)",
     "the paper: the worst-case origin and target, opposite corners; the margin is ours"),
    ("repeats", "runs of each arrangement", "ours: enough trials per cell for intervals (the "
     "paper ran two per arrangement, Table I)"),
    ("timing.time_limit_s", "time limit (s)", "ours (the paper gives none): 600 s in the study "
     "configs, three times the paper's ~198 s; a timeout is censored there"),
    ("timing.control_period_s", "control period (s)",
     "docs/architecture.md §5.1: 10 control steps per second"),
    ("controller.cruise_speed_mps", "cruise speed (m/s)",
     "ours (docs/algorithms.md): 78 % of the e-puck's 0.128 m/s"),
    ("medium.occlusion", "robots block IR", "docs/architecture.md §5.1: IR is line of sight"),
    ("medium.packet_loss", "IR packet loss", "ours: ideal medium, the paper gives no noise"),
    ("medium.range_noise_rel", "IR range noise (relative)",
     "ours: ideal medium, the paper gives no noise"),
    ("seed", "base seed", "ours"),
)


def setup_section(run: Run, setup_link: str) -> str:
    flat = run.flat
    rows = [[f"`{key}`", what, fmt_value(flat.get(key, "-")), source]
            for key, what, source in SETTINGS]
    side = float(flat["arena.side_m"])
    ir = float(flat["medium.ir_range_m"])
    radius = float(flat["robot.radius_m"])
    derived = derived_arena_side_m(MAX_POPULATION, ir, radius)
    coverage = ", ".join(f"{n}: {100 * disc_coverage(n, side, ir, radius):.0f} %"
                         for n in run.populations)
    return (
        f"Settings of the primary run `{run.path}` (config "
        f"`{run.run_json.get('config_source', '?')}`; every key is in its config.yaml). The "
        f"derivation of the arena side and the reason for each choice: "
        f"[{SETUP_DOC}]({setup_link}).\n\n"
        + md_table(["key", "setting", "value", "source"], rows)
        + f"\nArena side: sqrt({MAX_POPULATION} pi) x {ir} m + 2 x {radius} m = "
          f"{derived:.3f} m derived; {side} m configured. The robots' IR discs cover, over "
          f"the area robot centres reach (overlaps counted twice): {coverage}.\n")


def setup_link(out: Path) -> str:
    """The link from the report to docs/REPRODUCTION_SETUP.md of this checkout."""
    return os.path.relpath(REPO / SETUP_DOC, Path(out).parent.resolve())

