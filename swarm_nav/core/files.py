"""Writing result files so that a reader never sees half of one (stdlib only)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any


def write_text_atomic(path: Path, text: str) -> None:
    """`text` to a temporary name beside `path`, then renamed over it: whole or absent."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def write_json_atomic(path: Path, data: Any, default: Any = None) -> None:
    """`data` as indented JSON, atomically (write_text_atomic); `default` as for json.dumps."""
    write_text_atomic(path, json.dumps(data, indent=2, default=default))
