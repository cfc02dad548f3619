"""run_experiment.py as a module, for tests that call its main() or its parsers in-process
(it is a script at the repository's top level, not part of the package)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def load():
    spec = importlib.util.spec_from_file_location("run_experiment", REPO / "run_experiment.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
