"""arena.map in the experiment config: relative to the config file, checked before anything
starts (a bad map is a ConfigError naming arena.map and the problem), absent from the resolved
config when no map is given."""

from __future__ import annotations

import numpy as np
import pytest

from swarm_nav.core.rosmap import write_pgm
from swarm_nav.experiment.config import ConfigError, load_experiment


def _config(tmp_path, extra: str = "") -> object:
    path = tmp_path / "exp.yaml"
    path.write_text("name: m\nalgorithms: [can]\npopulations: [3]\n" + extra)
    return path


def _map(tmp_path, yaml_text: str) -> None:
    (tmp_path / "maps").mkdir(exist_ok=True)
    write_pgm(tmp_path / "maps" / "open.pgm", np.full((100, 100), 254, dtype=np.uint8))
    (tmp_path / "maps" / "open.yaml").write_text(yaml_text)


GOOD = "image: open.pgm\nresolution: 0.02\norigin: [-1.0, -1.0, 0.0]\n"


def test_no_map_leaves_the_resolved_config_as_it_was(tmp_path):
    experiment = load_experiment(_config(tmp_path))
    assert "map" not in experiment.resolved["arena"]
    assert experiment.world_params().arena.map == ""


def test_a_relative_map_is_relative_to_the_config_file(tmp_path, monkeypatch):
    _map(tmp_path, GOOD)
    monkeypatch.chdir("/")
    experiment = load_experiment(_config(tmp_path, "arena:\n  map: maps/open.yaml\n"))
    expected = str((tmp_path / "maps" / "open.yaml").resolve())
    assert experiment.world_params().arena.map == expected
    assert experiment.resolved["arena"]["map"] == expected


@pytest.mark.parametrize(("map_yaml", "named"), [
    (None, "cannot read the map file"),
    (GOOD.replace("open.pgm", "gone.pgm"), "does not exist"),
    (GOOD.replace("0.02", "-1"), "'resolution'"),
    (GOOD + "occupied_thresh: 2\n", "'occupied_thresh'"),
])
def test_a_bad_map_names_arena_map_and_the_problem(tmp_path, map_yaml, named):
    if map_yaml is not None:
        _map(tmp_path, map_yaml)
    with pytest.raises(ConfigError, match=f"arena.map: .*{named}"):
        load_experiment(_config(tmp_path, "arena:\n  map: maps/open.yaml\n"))
