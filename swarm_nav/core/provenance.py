"""Which code computed a run's trials, for run.json's session records.

A run can span sessions, and each session may run another revision of the code (a study
resumed after an update). The resume's recheck refuses code whose trajectories differ, but
code that changes no trajectory passes it, so each session records what it ran:

- `version`: swarm_nav's version string;
- `sources`: SHA-256 over the package's Python sources (each file's path inside the package
  and its bytes, in sorted order): equal for equal code, whether or not git is there;
- `git`: the commit of the checkout the package lives in and whether its swarm_nav/ differs
  from that commit (`dirty`), when git and a repository are there (else None).
"""

from __future__ import annotations

import functools
import hashlib
import re
import subprocess
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]  # swarm_nav/


def package_version(package: Path = PACKAGE) -> str | None:
    """The package's __version__, read from its __init__.py (core imports no other layer)."""
    found = re.search(r'^__version__ = "([^"]+)"', (package / "__init__.py").read_text(),
                      re.MULTILINE)
    return found.group(1) if found else None


def sources_digest(package: Path = PACKAGE) -> str:
    """SHA-256 over the package's *.py files: relative path, a NUL, the bytes, a NUL."""
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        relative = path.relative_to(package).as_posix()
        if "__pycache__" in relative:
            continue
        digest.update(relative.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def _git(package: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(package.parent), *args], capture_output=True,
                              text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def git_state(package: Path = PACKAGE) -> dict[str, object] | None:
    """{"commit": ..., "dirty": ...} of the repository whose tracked files the package is, or
    None (no git, no repository, or a copy the repository does not track, such as an install
    in a virtualenv kept inside a checkout)."""
    commit = _git(package, "rev-parse", "HEAD")
    if not commit or not _git(package, "ls-files", "--", f"{package.name}/__init__.py"):
        return None
    status = _git(package, "status", "--porcelain", "--", package.name)
    return {"commit": commit, "dirty": None if status is None else bool(status)}


@functools.cache
def code_identity() -> dict[str, object]:
    """This process's code, as a session records it (computed once a process)."""
    return {"version": package_version(), "sources": sources_digest(),
            "git": git_state()}


def describe(code: dict | None) -> str:
    """One line for a person: the commit (with '+changes' when dirty) or the sources' digest."""
    if not isinstance(code, dict):
        return "code not recorded"
    git = code.get("git") if isinstance(code.get("git"), dict) else None
    sources = str(code.get("sources") or "")[:12]
    if git and git.get("commit"):
        return f"{str(git['commit'])[:7]}{'+changes' if git.get('dirty') else ''} ({sources})"
    return f"sources {sources}"
