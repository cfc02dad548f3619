"""core/provenance.py: what run.json's sessions record of the code that ran them."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

import swarm_nav
from swarm_nav.core import provenance


def _package(root: Path) -> Path:
    package = root / "pkg"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("X = 1\n")
    (package / "sub" / "mod.py").write_text("Y = 2\n")
    return package


def test_the_sources_digest_follows_every_file_and_its_path(tmp_path) -> None:
    package = _package(tmp_path)
    first = provenance.sources_digest(package)
    assert first == provenance.sources_digest(package)
    (package / "sub" / "__pycache__").mkdir()
    (package / "sub" / "__pycache__" / "stale.py").write_text("junk\n")
    (package / "notes.txt").write_text("not code\n")
    assert provenance.sources_digest(package) == first  # caches and non-sources: not code
    (package / "sub" / "mod.py").write_text("Y = 3\n")
    changed = provenance.sources_digest(package)
    assert changed != first
    (package / "sub" / "mod.py").rename(package / "sub" / "other.py")
    assert provenance.sources_digest(package) not in (first, changed)  # a move is a change


def test_the_installed_package_is_recorded_with_its_version() -> None:
    code = provenance.code_identity()
    assert code["version"] == swarm_nav.__version__
    assert code["sources"] == provenance.sources_digest()
    assert len(code["sources"]) == 64


@pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed here")
def test_git_state_names_the_commit_and_whether_the_package_differs(tmp_path) -> None:
    package = _package(tmp_path)
    assert provenance.git_state(package) is None  # not in a repository

    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(tmp_path), *args], check=True,
                              capture_output=True, text=True).stdout.strip()

    git("init", "-q")
    git("-c", "user.name=t", "-c", "user.email=t@t", "add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "one")
    head = git("rev-parse", "HEAD")
    assert provenance.git_state(package) == {"commit": head, "dirty": False}
    (tmp_path / "elsewhere.txt").write_text("outside the package\n")
    assert provenance.git_state(package) == {"commit": head, "dirty": False}
    (package / "__init__.py").write_text("X = 2\n")
    assert provenance.git_state(package) == {"commit": head, "dirty": True}
    # A copy inside the checkout that git does not track (an install in a virtualenv there).
    copy = tmp_path / "venv" / "site-packages" / "pkg"
    shutil.copytree(package, copy)
    assert provenance.git_state(copy) is None


def test_describe() -> None:
    sources = "ab" * 32
    assert provenance.describe(None) == "code not recorded"
    assert provenance.describe({"sources": sources, "git": None}) == "sources abababababab"
    assert provenance.describe({"sources": sources, "git": {"commit": "0123456789", "dirty": False}}
                               ) == "0123456 (abababababab)"
    assert provenance.describe({"sources": sources, "git": {"commit": "0123456789", "dirty": True}}
                               ) == "0123456+changes (abababababab)"
