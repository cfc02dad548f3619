"""The report's Markdown: its pipe tables and the formats of its numbers (an estimate with its
interval, a percentage, a rate, a p-value, a duration, a config value). "-" stands for a number
there is none of."""

from __future__ import annotations

from collections.abc import Sequence

from swarm_nav.stats.survival import Estimate


def fmt_number(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def fmt_estimate(e: Estimate, digits: int = 1, scale: float = 1.0, unit: str = "") -> str:
    """`value [low, high]`, "> limit" for an upper end beyond the time limit."""
    if e.value is None:
        return "-"
    text = f"{scale * e.value:.{digits}f}{unit}"
    if e.low is not None or e.high is not None:
        low = "-" if e.low is None else f"{scale * e.low:.{digits}f}"
        high = "> limit" if e.high is None else f"{scale * e.high:.{digits}f}"
        text += f" [{low}, {high}]"
    return text


def fmt_percent(e: Estimate) -> str:
    """A fraction's estimate in %, one decimal."""
    return fmt_estimate(e, 1, 100.0, " %")


def fmt_rate(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.0f} %"


def fmt_p(value: float | None) -> str:
    if value is None:
        return "-"
    return f"{value:.2g}" if value >= 1e-4 else f"{value:.1e}"


def fmt_duration(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.2f} h"


def fmt_value(v) -> str:
    """A config value as the report shows it: a list as [a, b]."""
    if isinstance(v, list):
        return "[" + ", ".join(str(x) for x in v) + "]"
    return str(v)


def md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"
