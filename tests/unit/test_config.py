"""Experiment configs: good ones load, every bad one is one line naming the key."""

from __future__ import annotations

from pathlib import Path

import pytest

from swarm_nav.experiment.config import ConfigError, load_experiment, set_override

GOOD = """
name: t
algorithms: [can, cardinality]
populations: [4, 6]
repeats: 2
medium: {ir_range_m: 0.5, packet_loss: 0.1}
timing: {time_limit_s: 100}
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "exp.yaml"
    path.write_text(text)
    return path


def test_default_config_loads() -> None:
    experiment = load_experiment()
    assert experiment.config.populations == [6]
    assert experiment.config.algorithms == ["cardinality"]
    assert experiment.arrangements(6) == [0]


def test_good_config_resolves(tmp_path: Path) -> None:
    experiment = load_experiment(write(tmp_path, GOOD))
    world = experiment.world_params()
    assert world.medium.ir_range_m == 0.5
    assert world.timing.time_limit_s == 100.0 and isinstance(world.timing.time_limit_s, float)
    assert experiment.controller_params("can").algorithm == "can"
    # Unset keys keep the dataclass defaults.
    assert world.arena.side_m == 2.0


def test_digest_changes_with_content(tmp_path: Path) -> None:
    a = load_experiment(write(tmp_path, GOOD))
    b = load_experiment(write(tmp_path, GOOD), ["medium.ir_range_m=0.45"])
    assert a.digest == load_experiment(write(tmp_path, GOOD)).digest
    assert a.digest != b.digest


def test_override_sets_nested_values(tmp_path: Path) -> None:
    experiment = load_experiment(write(tmp_path, GOOD),
                                 ["populations=[3]", "runtime.record=false", "name=x"])
    assert experiment.config.populations == [3]
    assert experiment.config.runtime.record is False
    data: dict = {}
    set_override(data, "a.b.c=1.5")
    assert data == {"a": {"b": {"c": 1.5}}}


BAD = [
    # (overrides, the key path the message must name, a word of what is allowed)
    (["medium.ir_range_m=-0.1"], "medium.ir_range_m", "greater than"),
    (["medium.packet_loss=1.5"], "medium.packet_loss", "less than"),
    (["medium.foo=1"], "medium.foo", "allowed: bearing_noise_std_rad"),
    (["bogus=1"], "bogus", "allowed:"),
    (["algorithms=[teleport]"], "algorithms.0", "cardinality"),
    (["algorithms=[]"], "algorithms", "at least 1"),
    (["populations=[1]"], "populations", "2..200"),
    (["populations=[201]", "arena.side_m=10"], "populations", "2..200 with runtime.backend"),
    (["populations=[2001]"], "populations", "2..2000"),
    (["populations=[300]", "arena.side_m=10", "runtime.backend=inprocess", "runtime.verify=1"],
     "runtime.verify", "cannot be re-run as processes"),
    (["runtime.robots_per_process=0"], "runtime.robots_per_process", "1..200 or auto"),
    (["runtime.robots_per_process=many"], "runtime.robots_per_process", "auto"),
    (["populations=[60]", "runtime.robots_per_process=2"], "runtime.robots_per_process",
     "at least 3 or auto"),
    (["populations=[200]", "arena.side_m=1.5", "placement.mode=random"], "populations",
     "cannot fit"),
    (["populations=[200]", "arena.side_m=1"], "populations", "does not fit inside the arena"),
    (["repeats=0"], "repeats", "greater than or equal"),
    (["repeats=two"], "repeats", "integer"),
    (["timing.time_limit_s=abc"], "timing.time_limit_s", "number"),
    (["medium.occlusion=1"], "medium.occlusion", "boolean"),
    (["timing.physics_substeps=0"], "timing.physics_substeps", "greater than"),
    (["controller.cruise_speed_mps=-1"], "controller.cruise_speed_mps", "greater than"),
    (["controller.algorithm=can"], "controller.algorithm", "algorithms"),
    (["placement.mode=spiral"], "placement.mode", "lattice"),
    (["placement.arrangements=[99]"], "placement.arrangements", "not in"),
    (["arena.side_m=0.3"], "populations", "arena too small"),
    (["runtime.mode=warp"], "runtime.mode", "lockstep"),
    (["name=has space"], "name", "pattern"),
]


@pytest.mark.parametrize(("overrides", "key", "allowed"), BAD, ids=[b[1] for b in BAD])
def test_bad_config_names_the_key(overrides: list[str], key: str, allowed: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_experiment(None, overrides)
    message = str(info.value)
    assert "\n" not in message
    assert f": {key}" in message, message
    assert allowed in message, message


def test_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"nope\.yaml: config file not found"):
        load_experiment(tmp_path / "nope.yaml")


def test_not_yaml_is_named(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"exp.yaml: line \d+ not valid YAML"):
        load_experiment(write(tmp_path, "a: [1, 2\nb: {"))


def test_top_level_must_be_mapping(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="mapping"):
        load_experiment(write(tmp_path, "- 1\n- 2\n"))


# --- who the error names: the override or flag that gave the value, else the config file ------

def test_an_error_names_the_override_that_gave_the_value_not_the_file() -> None:
    with pytest.raises(ConfigError) as info:
        load_experiment(None, ["medium.ir_range_m=-0.1"])
    assert str(info.value).startswith("--set medium.ir_range_m=-0.1: medium.ir_range_m: ")
    assert "default.yaml" not in str(info.value)
    # Both values of a conflict came from the command line, through flags.
    flags = {"runtime.backend=inprocess": "--backend inprocess", "runtime.live_port=8765": "--live"}
    with pytest.raises(ConfigError) as info:
        load_experiment(None, list(flags), flags)
    assert str(info.value).startswith("--live with --backend inprocess: runtime.live_port: ")
    # A section given whole, or a key inside the one the message is about.
    with pytest.raises(ConfigError) as info:
        load_experiment(None, ["medium={ir_range_m: -1}"])
    assert str(info.value).startswith("--set medium={ir_range_m: -1}: medium.ir_range_m")
    with pytest.raises(ConfigError) as info:
        load_experiment(None, ["arena.side_m=0.2"])  # reported as a placement failure
    assert str(info.value).startswith("--set arena.side_m=0.2: populations: ")


def test_an_error_in_the_file_names_the_file(tmp_path: Path) -> None:
    path = write(tmp_path, "runtime: {backend: inprocess, live_port: 8765}\n")
    with pytest.raises(ConfigError) as info:
        load_experiment(path, ["medium.ir_range_m=0.3"])  # an override it is not about
    assert str(info.value).startswith(f"{path}: runtime.live_port: ")
    # One of the two from the command line: that one is named.
    file_backend = write(tmp_path, "runtime: {backend: inprocess}\n")
    with pytest.raises(ConfigError) as info:
        load_experiment(file_backend, ["runtime.live_port=9000"], {
            "runtime.live_port=9000": "--live 9000"})
    assert str(info.value).startswith("--live 9000: runtime.live_port: ")


def test_a_rate_in_process_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"runtime\.realtime_rate: pacing is for a trial whose "
                                          r"ROS graph is watched"):
        load_experiment(None, ["runtime.backend=inprocess", "runtime.realtime_rate=5"])
    assert load_experiment(None, ["runtime.realtime_rate=5"]).config.runtime.realtime_rate == 5


def test_runtime_options_are_the_runtime_section_field_for_field() -> None:
    """experiment/trial.py's RuntimeOptions (what a backend is handed: a trial can be run
    without a config) states the config's runtime section again; the two must not drift: the
    same fields, and the same defaults, so a trial run from code behaves as one from a config
    that leaves the section out."""
    import dataclasses

    from swarm_nav.experiment.config import RuntimeConfig
    from swarm_nav.experiment.trial import RuntimeOptions

    options = {f.name: f.default for f in dataclasses.fields(RuntimeOptions)}
    config = RuntimeConfig().model_dump()
    assert sorted(options) == sorted(config)
    differ = {k: (options[k], config[k]) for k in options
              if options[k] != config[k] and not (options[k] == () and config[k] == [])}
    assert differ == {}
