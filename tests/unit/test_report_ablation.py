"""The report's ablation section is bench/can_ablation.py's table, shown as the bench wrote it."""

from __future__ import annotations

from pathlib import Path

import pytest

from swarm_nav.analysis.sections.ablation import ablation_section

REPO = Path(__file__).resolve().parents[2]


def test_the_committed_ablation_table_is_shown_whole() -> None:
    source = REPO / "docs" / "ablation_can.md"
    text = source.read_text()
    section = ablation_section(source)
    table = [line for line in text.splitlines() if line.startswith("|")]
    assert len(table) > 3 and [line for line in section.splitlines()
                               if line.startswith("|")] == table
    status = next(line for line in text.splitlines() if " trials done" in line)
    assert status in section
    assert "# Ablation" not in section  # the bench's own heading and regeneration note stay out


def test_a_file_without_a_table_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "notes.md"
    bad.write_text("# Notes\n\nNothing measured yet.\n")
    with pytest.raises(ValueError, match="no ablation table"):
        ablation_section(bad)
