"""The algorithm registry (swarm_nav/controllers/registry.py): the built-ins come through the
entry-point group like any plugin, and an unknown or broken algorithm is one clear error that
names the package behind it."""

from __future__ import annotations

import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest
import yaml

from swarm_nav.controllers import ALGORITHMS, make_controller, registry
from swarm_nav.controllers.builtin import BUILTINS
from swarm_nav.core.params import ControllerParams, RobotPhysicsParams
from swarm_nav.core.streams import robot_streams
from swarm_nav.core.types import Role
from swarm_nav.experiment.config import ConfigError, load_experiment

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def fresh_registry():
    registry.clear_cache()
    yield
    registry.clear_cache()


def test_builtins_are_registered_through_the_entry_point_group() -> None:
    # The installed swarm_nav's metadata (setup.py) declares every built-in, as a plugin would.
    declared = {ep.name: ep for ep in metadata.entry_points(group=registry.GROUP)
                if ep.dist is not None and ep.dist.name == "swarm_nav"}
    assert sorted(declared) == sorted(ALGORITHMS), "reinstall swarm_nav (make setup)"
    assert sorted(f"{ep.name} = {ep.value}" for ep in declared.values()) == sorted(
        registry.BUILTIN_ENTRY_POINTS)
    for algorithm in BUILTINS:
        assert registry.get(algorithm.name) is algorithm
        assert registry.package_of(algorithm.name) == "swarm_nav"


def _plugin_dist(root: Path, dist: str, lines: list[str], modules: dict[str, str]) -> None:
    """An installed distribution as pip leaves one: a dist-info with entry_points.txt."""
    info = root / f"{dist}-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[{registry.GROUP}]\n" + "\n".join(lines) + "\n")
    for name, text in modules.items():
        (root / f"{name}.py").write_text(text)


def test_unknown_algorithm_names_what_is_installed() -> None:
    with pytest.raises(registry.AlgorithmError) as info:
        registry.get("no_such_algorithm")
    message = str(info.value)
    assert "'no_such_algorithm'" in message and "can" in message and registry.GROUP in message


def test_broken_plugin_names_its_package(tmp_path: Path, monkeypatch) -> None:
    _plugin_dist(tmp_path, "broken_swarm_plugin", ["broken_alg = broken_swarm_mod:ALG"],
                 {"broken_swarm_mod": "import does_not_exist_anywhere\n"})
    monkeypatch.syspath_prepend(str(tmp_path))
    assert "broken_alg" in registry.names()  # listed without importing it
    with pytest.raises(registry.AlgorithmError) as info:
        registry.get("broken_alg")
    message = str(info.value)
    assert "broken_swarm_plugin" in message and "does_not_exist_anywhere" in message
    with pytest.raises(ConfigError) as config_info:
        load_experiment(None, ["algorithms=[can, broken_alg]"])
    assert "algorithms.1: " in str(config_info.value)
    assert "broken_swarm_plugin" in str(config_info.value)


def test_plugin_object_of_the_wrong_kind_names_its_package(tmp_path: Path, monkeypatch) -> None:
    _plugin_dist(tmp_path, "odd_swarm_plugin",
                 ["odd_alg = odd_swarm_mod:ALG", "misnamed = odd_swarm_mod:MISNAMED"],
                 {"odd_swarm_mod": "from swarm_nav.controllers.builtin import CAN as MISNAMED\n"
                                   "ALG = object()\n"})
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(registry.AlgorithmError, match=r"odd_swarm_plugin.*not a swarm_nav"):
        registry.get("odd_alg")
    with pytest.raises(registry.AlgorithmError, match=r"odd_swarm_plugin.*whose name is 'can'"):
        registry.get("misnamed")


def test_a_plugin_is_built_through_the_same_path(tmp_path: Path, monkeypatch) -> None:
    # A minimal plugin: the built-in T and F, and a D that records what it was built with.
    _plugin_dist(tmp_path, "tiny_swarm_plugin", ["tiny = tiny_swarm_mod:TINY"], {
        "tiny_swarm_mod": (
            "from pydantic import BaseModel, ConfigDict\n"
            "from swarm_nav.controllers import builtin\n"
            "from swarm_nav.controllers.registry import Algorithm\n"
            "class P(BaseModel):\n"
            "    model_config = ConfigDict(extra='forbid')\n"
            "    k: int = 1\n"
            "class D:\n"
            "    def __init__(self, b):\n"
            "        self.build = b\n"
            "TINY = Algorithm('tiny', builtin._target, D, builtin._forager, params_model=P)\n")})
    monkeypatch.syspath_prepend(str(tmp_path))
    params = ControllerParams(algorithm="tiny", plugin_params='{"k": 7}')
    d = make_controller(3, Role.D, params, robot_streams(1, 3), RobotPhysicsParams())
    assert d.build.robot_id == 3 and d.build.options.k == 7 and d.build.role == Role.D
    f = make_controller(4, Role.F, params, robot_streams(1, 4), RobotPhysicsParams())
    assert f.role == Role.F
    with pytest.raises(registry.AlgorithmError, match="tiny_swarm_plugin"):
        make_controller(3, Role.D, ControllerParams(algorithm="tiny", plugin_params='{"j": 1}'),
                        robot_streams(1, 3), RobotPhysicsParams())
    # The config validates its section before anything starts.
    experiment = load_experiment(None, ["algorithms=[can, tiny]", "plugins.tiny.k=5"])
    assert experiment.controller_params("tiny").plugin_params == '{"k":5}'
    assert experiment.resolved["plugins"] == {"tiny": {"k": 5}}
    assert experiment.controller_params("can").plugin_params == ""
    # What DIR/config.yaml holds loads back to the same resolved config (what --resume checks).
    saved = tmp_path / "config.yaml"
    saved.write_text(yaml.safe_dump(experiment.resolved))
    assert load_experiment(saved).resolved == experiment.resolved
    with pytest.raises(ConfigError, match=r"plugins\.tiny\.j: unknown key; allowed: k.*"
                                          r"tiny_swarm_plugin"):
        load_experiment(None, ["algorithms=[can, tiny]", "plugins.tiny.j=5"])
    with pytest.raises(ConfigError, match=r"plugins\.tiny\.k: .*integer"):
        load_experiment(None, ["algorithms=[can, tiny]", "plugins.tiny.k=many"])


def test_a_config_without_plugin_parameters_resolves_as_before() -> None:
    # `plugins` is absent from what a study without parameterised algorithms resolves to, so
    # the DIR/config.yaml of studies run before plugins still --resume.
    experiment = load_experiment(None, ["algorithms=[can, cardinality]"])
    assert "plugins" not in experiment.resolved


def test_plugins_section_for_an_algorithm_not_listed_exits_2(tmp_path: Path) -> None:
    def check(text: str) -> subprocess.CompletedProcess:
        config = tmp_path / "exp.yaml"
        config.write_text(text)
        return subprocess.run([sys.executable, str(REPO / "run_experiment.py"), "--config",
                               str(config), "--check"], cwd=tmp_path, capture_output=True,
                              text=True, timeout=120)

    done = check("algorithms: [can]\nplugins: {cardinality: {gain: 1}}\n")
    assert done.returncode == 2, done.stderr
    assert "plugins.cardinality" in done.stderr
    done = check("algorithms: [can, no_such_algorithm]\n")
    assert done.returncode == 2, done.stderr
    assert "unknown algorithm 'no_such_algorithm'" in done.stderr
