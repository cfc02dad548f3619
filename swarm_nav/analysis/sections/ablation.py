"""The CAN baseline's ablation: bench/can_ablation.py's table, shown, not recomputed."""

from __future__ import annotations

import os
from pathlib import Path


def ablation_section(path: str | os.PathLike[str]) -> str:
    """bench/can_ablation.py's table and the paragraph that says how far it got and what it
    measures (the bench writes both; the report shows them, it does not recompute them)."""
    text = Path(path).read_text()
    kept = [block for block in text.split("\n\n")
            if block.lstrip().startswith("|") or " trials done" in block]
    if not kept:
        raise ValueError(f"{path}: no ablation table in it (bench/can_ablation.py writes one)")
    return ("The four departures of the earlier `can` from Ducatelle et al.'s rules, each on "
            "its own and all together (docs/algorithms.md), measured by "
            f"`bench/can_ablation.py`; from `{path}`:\n\n" + "\n\n".join(kept) + "\n")

