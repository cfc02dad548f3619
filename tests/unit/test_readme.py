"""The README and docs/tools.md against the code: every command their code blocks show is one the
code accepts as written (its options parse, its config loads), the option table lists only real
options with the defaults --help gives, the local links lead somewhere, and the cheap commands
run. What a command prints is pasted from real runs when it changes; this keeps the commands
themselves from drifting."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import runexp

from swarm_nav.experiment.config import load_experiment
from swarm_nav.tools.cli import build_parser

REPO = Path(__file__).resolve().parents[2]
DOCS = [REPO / "README.md", REPO / "docs" / "tools.md"]
# Configs a reader is meant to write: named as examples, not shipped.
PLACEHOLDER_CONFIGS = {"my_study.yaml", "study.yaml"}


RUN_EXPERIMENT = runexp.load()


def code_blocks(path: Path) -> list[str]:
    return re.findall(r"^```[a-z]*\n(.*?)^```", path.read_text(), flags=re.S | re.M)


def commands(path: Path, program: str) -> list[list[str]]:
    """The argv (after `program`) of every command line of the code blocks that runs
    `program`: a console prompt `$ ` dropped, continuation lines joined, a trailing `&` and
    comments dropped, `eval "$(...)"` opened."""
    found = []
    for block in code_blocks(path):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.strip().removeprefix("$ ")
            inner = re.fullmatch(r'eval "\$\((.*?)\)".*', line)
            if inner:
                line = inner[1]
            try:
                words = shlex.split(line, comments=True)
            except ValueError:
                continue
            if words and words[-1] == "&":
                words.pop()
            for i, word in enumerate(words):
                if Path(word).name == program and (i == 0 or words[i - 1] == "python"):
                    found.append(words[i + 1:])
                    break
    return found


def _ids(argvs: list[list[str]]) -> list[str]:
    return [" ".join(a)[:60] for a in argvs]


SWARM_NAV = [(doc.name, argv) for doc in DOCS for argv in commands(doc, "swarm-nav")]
REPORTS = [REPO / "docs" / "REPRODUCTION.md", REPO / "docs" / "REPRODUCTION_v1.md"]
RUNS = [(doc.name, argv) for doc in [*DOCS, *REPORTS]
        for argv in commands(doc, "run_experiment.py")]


def test_the_docs_show_commands_at_all() -> None:
    # The extraction itself must find what is there (else every test below passes vacuously).
    assert len([a for d, a in SWARM_NAV if d == "README.md"]) >= 10
    assert len([a for d, a in RUNS if d == "README.md"]) >= 8


@pytest.mark.parametrize(("doc", "argv"), SWARM_NAV, ids=_ids([a for _, a in SWARM_NAV]))
def test_every_swarm_nav_command_shown_parses(doc: str, argv: list[str]) -> None:
    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:
        pytest.fail(f"{doc}: swarm-nav {' '.join(argv)}: refused (exit {exc.code})")


@pytest.mark.parametrize(("doc", "argv"), RUNS, ids=_ids([a for _, a in RUNS]))
def test_every_run_experiment_command_shown_parses_and_its_config_loads(doc: str,
                                                                        argv: list[str]) -> None:
    try:
        args = RUN_EXPERIMENT.parse_args(argv)
    except SystemExit as exc:
        pytest.fail(f"{doc}: run_experiment.py {' '.join(argv)}: refused (exit {exc.code})")
    if args.resume is not None:
        return  # continues a directory the reader made
    config = args.config
    if config is not None and config.name in PLACEHOLDER_CONFIGS:
        return
    if config is not None:
        config = REPO / config
        assert config.is_file(), f"{doc}: --config {args.config}: no such file"
    load_experiment(config, RUN_EXPERIMENT.cli_overrides(args),
                    RUN_EXPERIMENT.flag_overrides(args))


def test_the_docstring_examples_of_run_experiment_are_real() -> None:
    usage = RUN_EXPERIMENT.__doc__.split("\n\n")[1]
    lines = [shlex.split(line, comments=True) for line in usage.splitlines() if line.strip()]
    assert len(lines) >= 5
    for words in lines:
        args = RUN_EXPERIMENT.parse_args(words[2:])
        if args.config is not None and args.config.name not in PLACEHOLDER_CONFIGS:
            assert (REPO / args.config).is_file(), words


def test_the_option_table_is_the_help() -> None:
    text = (REPO / "README.md").read_text()
    table = [line for line in text.splitlines() if line.startswith("| `--")]
    listed = {re.match(r"\| `(--[a-z-]+)", line)[1] for line in table}
    helped = subprocess.run([sys.executable, str(REPO / "run_experiment.py"), "--help"],
                            capture_output=True, text=True, cwd=REPO, timeout=60).stdout
    offered = set(re.findall(r"^  (--[a-z-]+)", helped, flags=re.M))
    assert listed <= offered, listed - offered
    # The default output directory, as the table and --help say it.
    out_row = next(line for line in table if line.startswith("| `--out"))
    assert "runs/<timestamp>-<name>" in out_row
    assert "runs/<timestamp>-<config" in " ".join(helped.split())


def test_local_links_lead_somewhere() -> None:
    for doc in DOCS:
        for target in re.findall(r"\]\(([^)#]+?)(?:#[^)]*)?\)", doc.read_text()):
            if "://" in target:
                continue
            assert (doc.parent / target).exists(), f"{doc.name}: link to {target}"


def test_the_setup_check_runs_as_written() -> None:
    (line,) = [line for block in code_blocks(REPO / "README.md") for line in block.splitlines()
               if line.startswith("python -c ")]
    done = subprocess.run([sys.executable, *shlex.split(line)[1:]], capture_output=True,
                          text=True, cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stderr
