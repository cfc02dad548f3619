"""The repository carries its own design: no file cites a document outside it
(docs/architecture.md; its §13 maps the citations the frozen study configs still carry)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
# The study configs that produced docs/REPRODUCTION_v1.md stay byte for byte as they ran, comments
# included (docs/architecture.md §13).
FROZEN = frozenset({
    "config/paper_fig4.yaml",
    "config/paper_table1.yaml",
    "config/smoke.yaml",
    *(f"config/sensitivity/{name}.yaml" for name in (
        "ir_0.30", "ir_0.50", "side_1.50", "side_2.00", "side_2.53", "side_3.00", "side_3.50")),
})
# The outside documents: the earlier design note, the notes of verified facts and the folder
# that held them and the paper. Spelt in pieces so that this file does not cite them itself.
OUTSIDE = re.compile("|".join((
    "DESIGN" + r"\.md",
    r"\.\./" + "shared",
    r"(?<![\w-])" + "fac" + "ts/",
    "shared/" + "seed",
)))
# Where a copy of the tree has no git (the mutation runs' scratch copies), these are the files.
PRODUCT = ("swarm_nav", "tests", "docs", "bench", "config", ".ci", "msg_defs", "resource")
SKIP_PARTS = {"__pycache__", ".venv", "build", "runs", ".git", ".pytest_cache", ".ruff_cache"}


def tracked_files() -> list[str]:
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True,
                             check=True, timeout=30).stdout.decode()
        files = [f for f in out.split("\0") if f]
    except (OSError, subprocess.SubprocessError):
        files = []
    if not files:
        files = [str(p.relative_to(REPO)) for p in REPO.iterdir() if p.is_file()]
        for top in PRODUCT:
            files += [str(p.relative_to(REPO)) for p in sorted((REPO / top).rglob("*"))
                      if p.is_file() and not SKIP_PARTS & set(p.relative_to(REPO).parts)]
    return sorted(files)


def citations(text: str) -> list[str]:
    return [f"line {text.count(chr(10), 0, m.start()) + 1}: {m.group(0)}"
            for m in OUTSIDE.finditer(text)]


def test_no_file_cites_a_document_outside_the_repository() -> None:
    files = tracked_files()
    assert "docs/architecture.md" in files and "swarm_nav/core/types.py" in files, files[:20]
    bad = {}
    for name in files:
        path = REPO / name
        if name in FROZEN or not path.is_file():
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:  # a picture, a compressed figure
            continue
        if found := citations(text):
            bad[name] = found
    assert not bad, f"cite docs/architecture.md or docs/*.md instead: {bad}"


def test_the_frozen_configs_exist() -> None:
    # An exemption for a file that is gone would hide nothing, but it would rot unnoticed.
    missing = sorted(name for name in FROZEN if not (REPO / name).is_file())
    assert not missing, missing


@pytest.mark.parametrize(("text", "cited"), [
    ("see " + "DESIGN" + ".md §7", True),
    ("(../" + "shared/" + "fac" + "ts/rosbag2_mcap.md)", True),
    ("numbers from " + "facts" + "/epuck_and_irrb.md", True),
    ("The paper: ../" + "shared/" + "seed (Sections III and IV)", True),
    ("docs/architecture.md §5.1", False),
    ("build artifacts/ and the shared trials", False),
    ("--out /shared/runs/study", False),
])
def test_the_detector_finds_what_it_must(text: str, cited: bool) -> None:
    assert bool(citations(text)) is cited
