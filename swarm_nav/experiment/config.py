"""Experiment configuration: one YAML file, validated with pydantic before anything starts.

The physics, medium and controller sections are generated from the parameter dataclasses of
swarm_nav/core/params.py (field names, types, defaults and the `ge`/`gt`/`le`/`lt`/`choices`
bounds in their metadata), so a parameter added there is configurable here with no second list
to keep in step; the runtime keys the world node takes as its run parameters have the default,
choices and bounds of core/runparams.py WorldRunParams the same way. Every error becomes one
line naming the key path and what is allowed.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import hashlib
import json
import typing
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model, field_validator

from swarm_nav.controllers import registry
from swarm_nav.core import params as core_params
from swarm_nav.core.runparams import WorldRunParams
from swarm_nav.experiment.composition import AUTO, MAX_ROBOT_PROCESSES, process_count
from swarm_nav.experiment.freespace import FreeSpace, free_space
from swarm_nav.experiment.placement import PlacementError, PlacementSpec, count_arrangements, place
from swarm_nav.resources import config_file
from swarm_nav.world import irrb

# Robots per trial, by backend. processes: Fast DDS LOCALHOST discovery allows about 32
# participants per host and domain (docs/architecture.md §9), so past 28 robots several robot
# nodes share a process (experiment/composition.py); 200 robots in at most 28 processes is what
# the machine bears (bench/large_swarms.py). inprocess: no middleware; the world's spatial index
# keeps a tick linear in the robots.
MAX_POPULATION_BY_BACKEND = {"processes": 200, "inprocess": 2000}
MAX_POPULATION = max(MAX_POPULATION_BY_BACKEND.values())


def max_population(backend: str = "processes") -> int:
    """The largest population the backend accepts."""
    return MAX_POPULATION_BY_BACKEND[backend]


DEFAULT_CONFIG = config_file("default.yaml")


class ConfigError(Exception):
    """A configuration problem, already phrased as one line for the user.

    `keys`: the key paths it is about (where their values came from decides whom the line
    names: a --set or a command-line flag that gave one of them, else the config file);
    `detail`: the line without that origin."""

    def __init__(self, message: str, keys: tuple[str, ...] = (), detail: str | None = None):
        super().__init__(message)
        self.keys = tuple(keys)
        self.detail = detail


def _error(source: Path, keys: tuple[str, ...], detail: str) -> ConfigError:
    return ConfigError(f"{source}: {detail}", keys, detail)


STRICT = ConfigDict(extra="forbid", strict=True, frozen=True)


def _float_ok(value: Any) -> Any:
    # YAML writes 2 for 2.0: accept ints where floats are wanted, nothing else.
    return float(value) if isinstance(value, int) and not isinstance(value, bool) else value


def _choices(meta: Mapping[str, Any]) -> Any:
    """The Literal type of a dataclass field's `choices`."""
    return Literal[tuple(meta["choices"])]


def _bounds(meta: Mapping[str, Any]) -> dict[str, Any]:
    """pydantic's constraints from a dataclass field's metadata."""
    return {k: meta[k] for k in ("ge", "gt", "le", "lt", "min_length", "max_length")
            if k in meta}


@functools.cache
def model_for(cls: type) -> type[BaseModel]:
    """A strict pydantic model mirroring a params dataclass (nested dataclasses included)."""
    hints = typing.get_type_hints(cls)
    fields: dict[str, Any] = {}
    validators: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        default = f.default
        meta = dict(f.metadata or {})
        if meta.get("config") is False:  # filled from another section (plugin_params)
            continue
        if dataclasses.is_dataclass(hint):
            sub = model_for(hint)
            fields[f.name] = (sub, Field(default_factory=sub))
            continue
        if "choices" in meta:
            hint = _choices(meta)
        bounds = _bounds(meta)
        if typing.get_origin(hint) is tuple:
            hint = list[float]
            default = list(default)
        fields[f.name] = (hint, Field(default=default, description=meta.get("doc"), **bounds))
        if hint is float or hint == list[float]:
            validators[f.name] = f.name
    float_fields = [n for n in validators]

    def coerce(cls_, value):
        if isinstance(value, list):
            return [_float_ok(v) for v in value]
        return _float_ok(value)

    validator_defs = {}
    if float_fields:
        validator_defs["coerce_floats"] = field_validator(*float_fields, mode="before")(
            classmethod(coerce))
    return create_model(
        cls.__name__.replace("Params", "Config"), __config__=STRICT,
        __validators__=validator_defs, **fields)


ControllerConfig = model_for(core_params.ControllerParams)


class PlacementConfig(BaseModel):
    model_config = STRICT
    mode: Literal["lattice", "random"] = Field(
        "lattice", description="F-robots on grid-cell sites (enumerated) or uniform random")
    corner_margin_m: float = Field(
        0.15, gt=0, description="D and T centres this far from both walls of their corner (m)")
    wall_margin_m: float = Field(0.06, gt=0, description="F centres this far from walls (m)")
    max_arrangements: int = Field(
        4, ge=1, le=1000, description="arrangements per population (evenly spaced through "
                                      "the enumeration; the number of random ones)")
    seed: int = Field(0, ge=0, description="seed of random placements and initial headings")
    arrangements: Literal["all"] | list[int] = Field(
        "all", description="which arrangement indices to run")
    t_pose: list[float] | None = Field(
        None, min_length=3, max_length=3,
        description="with arena.map: T's pose [x, y, heading] (m, m, rad) instead of the "
                    "farthest free corner")
    d_pose: list[float] | None = Field(
        None, min_length=2, max_length=2,
        description="with arena.map: D's position [x, y] (m; its heading stays random)")

    @field_validator("t_pose", "d_pose", mode="before")
    @classmethod
    def _pose_floats(cls, value: Any) -> Any:
        return [_float_ok(v) for v in value] if isinstance(value, list) else value

    coerce_floats = field_validator("corner_margin_m", "wall_margin_m", mode="before")(
        classmethod(lambda cls, v: _float_ok(v)))


# The runtime keys the orchestrator hands to the world node (experiment/processes.py
# write_params_file): their default, choices and bounds are its WorldRunParams' (the node checks
# them with the same rules, core/runparams.py check_run_params); the description is the config's.
_RUN_PARAMS = {f.name: f for f in dataclasses.fields(WorldRunParams)}


def _run_param(name: str, description: str) -> Any:
    """The Field of runtime.<name>: WorldRunParams.<name>'s default and bounds."""
    f = _RUN_PARAMS[name]
    return Field(f.default, description=description, **_bounds(f.metadata))


RunMode = _choices(_RUN_PARAMS["mode"].metadata)
RunEmulate = _choices(_RUN_PARAMS["emulate"].metadata)


class RuntimeConfig(BaseModel):
    model_config = STRICT
    backend: Literal["processes", "inprocess"] = Field(
        "processes", description="processes: every robot its own ROS 2 process over DDS (the "
                                 "real thing); inprocess: the same world and controllers in one "
                                 "process without middleware (the oracle, and the fast path for "
                                 "studies); both give the same trajectories bit for bit")
    verify: int = Field(
        0, ge=0, le=10000, description="after the sweep, run this many of its trials (chosen "
                                       "from the seed) again on the other backend and check "
                                       "that outcome, ticks, time to target and every world "
                                       "state agree")
    mode: RunMode = _run_param(
        "mode", "deterministic tick barrier, or paced by the wall clock")
    unresponsive_timeout_s: float = _run_param(
        "unresponsive_timeout_s", "wall seconds a robot may miss the barrier before it is "
                                  "declared unresponsive")
    startup_timeout_s: float = _run_param(
        "startup_timeout_s", "wall seconds to wait for every node before tick 0")
    trial_wall_timeout_s: float = Field(900.0, gt=0, description="wall seconds after which a "
                                                                 "trial is aborted")
    shutdown_timeout_s: float = Field(10.0, gt=0, description="wall seconds a node gets to "
                                                              "exit before it is killed")
    record: bool = Field(True, description="record every topic to an MCAP bag per trial")
    robot_launch: Literal["fork", "exec"] = Field(
        "fork", description="fork: robot processes are forked by a launcher that imported "
                            "everything once (a faster start-up); exec: each robot is its own "
                            "`python -m swarm_nav.nodes.robot_node`")
    robots_per_process: Literal["auto"] | int = Field(
        AUTO, description="robot nodes per robot process (one rclpy node each, with its own "
                          "namespace, parameters and topics, served by one loop): an integer "
                          "1..200, or auto: 1 up to 28 robots, beyond that the fewest that keep "
                          f"a trial within {MAX_ROBOT_PROCESSES} robot processes "
                          "(ceil(N / 28); LOCALHOST discovery's limit)")
    sched_batch: bool = Field(
        True, description="run robots and the recorder as SCHED_BATCH, so that a robot woken by "
                          "its frame does not preempt the world, the lockstep's critical path "
                          "(a faster tick; no privilege needed)")
    realtime_rate: float = _run_param(
        "realtime_rate", "pace the trial at this many sim seconds per wall second "
                         "(run_experiment.py --rate); 0: lockstep runs as fast as the tick "
                         "barrier allows (a trial served live: at 1), realtime mode at 1. "
                         "Pacing only delays ticks: a paced lockstep trial gives the same "
                         "trajectory. runtime.backend processes only: an in-process trial "
                         "has no ROS graph to watch")
    live_port: int = Field(
        0, ge=0, le=65535, description="serve the running trial to Foxglove on "
                                       "ws://127.0.0.1:<port> (run_experiment.py --live); 0: "
                                       "no live view")
    world: Literal["sim", "none"] = Field(
        "sim", description="sim: the world node simulates the arena; none: no world node, for "
                           "real e-pucks (robots, their epuck_bridge and the recorder only; the "
                           "trial ends at trial_wall_timeout_s or Ctrl-C, unjudged; needs mode "
                           "realtime; docs/hardware.md)")
    emulate: RunEmulate = _run_param(
        "emulate", "epuck_ros2: the world plays every robot's e-puck2 driver and "
                   "range-and-bearing board, and each robot runs behind an "
                   "epuck_bridge, as on hardware (needs mode realtime)")
    discovery: Literal["localhost", "network"] = Field(
        "localhost", description="DDS discovery: this host only, or across hosts (UDP; a Fast "
                                 "DDS profile is written into the trial directory)")
    ros_domain_id: int = Field(
        0, ge=0, le=232, description="0: each trial takes a free ROS domain id (1..100); else "
                                     "this one, e.g. the one real robots' drivers were started "
                                     "on (one trial at a time)")
    initial_peers: list[str] = Field(
        default_factory=list, description="with discovery network: IPv4 addresses of the "
                                          "trial's hosts, reached by unicast (empty: "
                                          "multicast on the subnet)")

    @field_validator("initial_peers")
    @classmethod
    def _peers(cls, value: list[str]) -> list[str]:
        import ipaddress

        for peer in value:
            try:
                ipaddress.IPv4Address(peer)
            except ValueError:
                raise ValueError(f"{peer!r} is not an IPv4 address") from None
        return value

    coerce_floats = field_validator(
        "unresponsive_timeout_s", "startup_timeout_s", "trial_wall_timeout_s",
        "shutdown_timeout_s", "realtime_rate", mode="before")(
        classmethod(lambda cls, v: _float_ok(v)))


ArenaConfig = model_for(core_params.ArenaParams)
RobotConfig = model_for(core_params.RobotPhysicsParams)
MediumConfig = model_for(core_params.MediumParams)
ProximityConfig = model_for(core_params.ProximityParams)
TimingConfig = model_for(core_params.TimingParams)
WORLD_SECTIONS = ("arena", "robot", "medium", "proximity", "timing")


class ExperimentConfig(BaseModel):
    model_config = STRICT
    name: str = Field("experiment", min_length=1, max_length=80, pattern=r"^[A-Za-z0-9_.-]+$",
                      description="experiment name (letters, digits, _ . -)")
    seed: int = Field(1, ge=0, le=2**31 - 1, description="base seed; each trial's seed "
                                                         "derives from it")
    repeats: int = Field(1, ge=1, le=1000, description="runs of every arrangement")
    algorithms: list[str] = Field(
        default_factory=lambda: ["cardinality"], min_length=1,
        description="algorithms to compare: random_walk, random_walk_homing, can, cardinality, "
                    "adaptive, hoff_cardinality, or an installed plugin's name "
                    "(docs/plugins.md)")
    plugins: dict[str, dict[str, Any]] = Field(
        default_factory=dict,
        description="a plugin algorithm's own parameters, under its name (plugins: "
                    "{my_algorithm: {gain: 2.0}}), validated by the plugin's pydantic model; "
                    "one not given takes the model's defaults")
    populations: list[int] = Field(
        default_factory=lambda: [6], min_length=1,
        description="robot counts (T and D included), each 2..200 with the processes backend, "
                    "2..2000 in-process")
    arena: ArenaConfig = Field(default_factory=ArenaConfig)
    robot: RobotConfig = Field(default_factory=RobotConfig)
    medium: MediumConfig = Field(default_factory=MediumConfig)
    proximity: ProximityConfig = Field(default_factory=ProximityConfig)
    timing: TimingConfig = Field(default_factory=TimingConfig)
    controller: ControllerConfig = Field(default_factory=ControllerConfig)
    placement: PlacementConfig = Field(default_factory=PlacementConfig)
    runtime: RuntimeConfig = Field(default_factory=RuntimeConfig)

    @field_validator("algorithms")
    @classmethod
    def _algorithms(cls, value: list[str]) -> list[str]:
        if len(set(value)) != len(value):
            raise ValueError("algorithms repeat")
        return value

    @field_validator("populations")
    @classmethod
    def _populations(cls, value: list[int]) -> list[int]:
        for n in value:
            if not 2 <= n <= MAX_POPULATION:
                raise ValueError(f"population {n} not in 2..{MAX_POPULATION} (2..200 with "
                                 "the processes backend)")
        if len(set(value)) != len(value):
            raise ValueError("populations repeat")
        return value


# --- loading ---------------------------------------------------------------------------------

def _loc(loc: tuple) -> str:
    return ".".join(str(p) for p in loc) or "(top level)"


def _allowed_keys(loc: tuple) -> list[str]:
    model: Any = ExperimentConfig
    for part in loc[:-1]:
        field = model.model_fields.get(str(part)) if isinstance(model, type) else None
        if field is None or not (isinstance(field.annotation, type)
                                 and issubclass(field.annotation, BaseModel)):
            return []
        model = field.annotation
    return sorted(model.model_fields)


def _describe(error: dict) -> str:
    loc = error["loc"]
    if error["type"] == "extra_forbidden":
        allowed = _allowed_keys(loc)
        return f"{_loc(loc)}: unknown key" + (f"; allowed: {', '.join(allowed)}" if allowed else "")
    got = error.get("input")
    shown = "" if isinstance(got, dict) else f" (got {got!r})"
    return f"{_loc(loc)}: {error['msg']}{shown}"


def set_override(data: dict, assignment: str) -> None:
    """Apply one `key.path=value` override; the value is parsed as YAML."""
    if "=" not in assignment:
        raise ConfigError(f"--set {assignment!r}: expected key.path=value")
    key, raw = assignment.split("=", 1)
    parts = [p for p in key.strip().split(".") if p]
    if not parts:
        raise ConfigError(f"--set {assignment!r}: empty key")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError:
        value = raw
    node = data
    for part in parts[:-1]:
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        if not isinstance(child, dict):
            raise ConfigError(f"--set {key}: {part} is not a section")
        node = child
    node[parts[-1]] = value


def read_yaml(path: Path) -> dict:
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        raise ConfigError(f"{path}: config file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read config file ({exc})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark else ""
        raise ConfigError(f"{path}:{where} not valid YAML") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of keys")
    return data


@dataclasses.dataclass(frozen=True)
class Experiment:
    """A validated experiment, with what the trials need derived from it."""

    config: ExperimentConfig
    source: str

    @property
    def resolved(self) -> dict:
        """Every key with its value: what DIR/config.yaml holds, and what --resume reads back.
        controller.algorithm is left out: `algorithms` decides it per trial. `plugins` holds
        every listed plugin's parameters with its model's defaults filled in, and is left out
        when no listed algorithm has parameters (what configs before plugins resolved to)."""
        data = self.config.model_dump(mode="json")
        data["controller"].pop("algorithm", None)
        if not data["arena"]["map"]:  # no map: the resolved config of before maps existed
            del data["arena"]["map"]
        for key in ("t_pose", "d_pose"):
            if data["placement"][key] is None:
                del data["placement"][key]
        plugins = {}
        for name in self.config.algorithms:
            algorithm = registry.get(name)
            if algorithm.params_model is not None:
                plugins[name] = json.loads(
                    algorithm.options_json(self.config.plugins.get(name, {})))
        if plugins:
            data["plugins"] = plugins
        else:
            data.pop("plugins")
        return data

    @property
    def digest(self) -> str:
        canonical = json.dumps(self.resolved, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canonical.encode()).hexdigest()

    def world_params(self) -> core_params.WorldParams:
        data = self.resolved
        return core_params.replace_fields(
            core_params.WorldParams(), {k: data[k] for k in WORLD_SECTIONS})

    def controller_params(self, algorithm: str) -> core_params.ControllerParams:
        resolved = self.resolved
        plugin = resolved.get("plugins", {}).get(algorithm)
        plugin_params = "" if plugin is None else json.dumps(
            plugin, sort_keys=True, separators=(",", ":"))
        values = dict(resolved["controller"], algorithm=algorithm, plugin_params=plugin_params)
        return core_params.replace_fields(core_params.ControllerParams(), values)

    def placement_spec(self) -> PlacementSpec:
        p = self.config.placement
        return PlacementSpec(p.mode, p.corner_margin_m, p.wall_margin_m, p.max_arrangements,
                             p.seed, None if p.t_pose is None else tuple(p.t_pose),
                             None if p.d_pose is None else tuple(p.d_pose))

    def free_space(self) -> FreeSpace | None:
        """Where robots may be placed: the free space of arena.map, None without a map."""
        return free_space(self.config.arena.map) if self.config.arena.map else None

    def arrangements(self, population: int) -> list[int]:
        total = count_arrangements(self.placement_spec(), self.config.arena.side_m, population,
                                   self.free_space())
        chosen = self.config.placement.arrangements
        return list(range(total)) if chosen == "all" else [a for a in chosen if a < total]


def first_difference(a: Any, b: Any, path: str = "") -> str | None:
    """The first key path (a.b.c) where two resolved configs differ, None if equal."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            where = f"{path}.{key}" if path else str(key)
            if key not in a or key not in b:
                return where
            found = first_difference(a[key], b[key], where)
            if found:
                return found
        return None
    return None if a == b else (path or "(top level)")


def _override_key(assignment: str) -> str:
    return ".".join(p for p in assignment.split("=", 1)[0].strip().split(".") if p)


def blame(keys: tuple[str, ...], overrides: Sequence[str],
          origins: Mapping[str, str] | None = None) -> list[str]:
    """Which overrides gave one of `keys` (or a section holding one, or a key inside one), as
    the user wrote them: origins[assignment] for a command-line flag that stands for one
    (run_experiment.py --live is runtime.live_port=8765), else `--set assignment`. In the
    order of `keys`; the last override of a key is the one that counts."""
    origins = origins or {}
    named: list[str] = []
    for key in keys:
        for assignment in reversed(overrides):
            given = _override_key(assignment)
            if given == key or key.startswith(given + ".") or given.startswith(key + "."):
                name = origins.get(assignment, f"--set {assignment}")
                if name not in named:
                    named.append(name)
                break
    return named


def load_experiment(path: Path | None = None, overrides: Sequence[str] = (),
                    origins: Mapping[str, str] | None = None) -> Experiment:
    """Read, override, validate and check feasibility. Raises ConfigError with one line,
    which names the override (or the command-line flag, through `origins`) that gave a value
    it is about, and the config file only when none did."""
    source = Path(path) if path else DEFAULT_CONFIG
    data = copy.deepcopy(read_yaml(source))
    for assignment in overrides:
        set_override(data, assignment)
    try:
        try:
            config = ExperimentConfig.model_validate(data)
        except ValidationError as exc:
            errors = exc.errors()
            more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
            raise _error(source, (_loc(errors[0]["loc"]),),
                         f"{_describe(errors[0])}{more}") from None
        config = _resolve_map(config, source)
        experiment = Experiment(config, str(source))
        _check_feasible(experiment, source)
    except ConfigError as exc:
        named = blame(exc.keys, overrides, origins)
        if not named or exc.detail is None:
            raise
        raise ConfigError(f"{' with '.join(named)}: {exc.detail}", exc.keys,
                          exc.detail) from None
    return experiment


def _resolve_map(config: ExperimentConfig, source: Path) -> ExperimentConfig:
    """arena.map made absolute (a relative path is relative to the config file) and checked
    to load: a bad map is a ConfigError naming arena.map and the problem."""
    if not config.arena.map:
        return config
    path = Path(config.arena.map).expanduser()
    if not path.is_absolute():
        path = source.resolve().parent / path
    from swarm_nav.core.rosmap import MapError, load_map
    try:
        occupancy = load_map(path)
    except MapError as exc:
        raise _error(source, ("arena.map",), f"arena.map: {exc}") from None
    half = 0.5 * config.arena.side_m + 1e-9
    x0, y0, x1, y1 = occupancy.extent
    if min(x0, y0) < -half or max(x1, y1) > half:
        raise _error(source, ("arena.map", "arena.side_m"),
                     f"arena.map: the map spans x {x0:g}..{x1:g}, y {y0:g}..{y1:g} m, beyond "
                     f"the arena's walls at +-{half:g} m (arena.side_m {config.arena.side_m})")
    arena = config.arena.model_copy(update={"map": str(path.resolve())})
    return config.model_copy(update={"arena": arena})


def _check_composition(cfg: ExperimentConfig, source: Path) -> None:
    backend = cfg.runtime.backend
    limit = max_population(backend)
    too_many = [n for n in cfg.populations if n > limit]
    if too_many:
        raise _error(source, ("populations", "runtime.backend"),
                     f"populations: {too_many[0]} not in 2..{limit} with runtime.backend "
                     f"{backend} (in-process: up to {max_population('inprocess')})")
    beyond_processes = [n for n in cfg.populations if n > max_population("processes")]
    if cfg.runtime.verify and beyond_processes:
        raise _error(source, ("runtime.verify", "populations"),
                     f"runtime.verify: trials of population {beyond_processes[0]} cannot be "
                     f"re-run as processes (up to {max_population('processes')}); verify a "
                     f"study of at most that")
    k = cfg.runtime.robots_per_process
    if k == AUTO:
        return
    if not 1 <= k <= max_population("processes"):
        raise _error(source, ("runtime.robots_per_process",),
                     f"runtime.robots_per_process: {k} not in 1..200 or auto")
    if backend == "processes":
        for n in cfg.populations:
            if process_count(n, k) > MAX_ROBOT_PROCESSES:
                raise _error(
                    source, ("runtime.robots_per_process", "populations"),
                    f"runtime.robots_per_process: {k} gives {process_count(n, k)} "
                    f"robot processes for population {n}, more than LOCALHOST discovery "
                    f"allows ({MAX_ROBOT_PROCESSES}); use at least "
                    f"{-(-n // MAX_ROBOT_PROCESSES)} or auto")


def _check_algorithms(cfg: ExperimentConfig, source: Path) -> None:
    """Every listed algorithm is registered and loads; every `plugins` section belongs to a
    listed algorithm with parameters and passes its model."""
    for i, name in enumerate(cfg.algorithms):
        try:
            registry.get(name)
        except registry.AlgorithmError as exc:
            raise _error(source, (f"algorithms.{i}",), f"algorithms.{i}: {exc}") from None
    for name, given in cfg.plugins.items():
        key = f"plugins.{name}"
        if name not in cfg.algorithms:
            raise _error(source, (key, "algorithms"),
                         f"{key}: {name!r} is not in algorithms ({', '.join(cfg.algorithms)})")
        algorithm = registry.get(name)
        model = algorithm.params_model
        if model is None:
            raise _error(source, (key,), f"{key}: algorithm {name!r} takes no parameters")
        try:
            model.model_validate(given)
        except ValidationError as exc:
            errors = exc.errors()
            first = errors[0]
            where = ".".join([key, *(str(p) for p in first["loc"])])
            more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
            if first["type"] == "extra_forbidden":
                detail = f"{where}: unknown key; allowed: {', '.join(sorted(model.model_fields))}"
            else:
                got = first.get("input")
                shown = "" if isinstance(got, dict) else f" (got {got!r})"
                detail = f"{where}: {first['msg']}{shown}"
            raise _error(source, (where,), f"{detail}{more} (package "
                                           f"{registry.package_of(name)})") from None


def _check_feasible(experiment: Experiment, source: Path) -> None:
    cfg = experiment.config
    runtime = cfg.runtime
    if runtime.live_port and runtime.backend != "processes":
        raise _error(source, ("runtime.live_port", "runtime.backend"),
                     "runtime.live_port: the live view serves a ROS graph; it needs "
                     "runtime.backend=processes")
    if runtime.realtime_rate and runtime.backend != "processes":
        # Pacing delays the world node's ticks for whoever watches the ROS graph (a live
        # view, tools, hardware); an in-process trial has none, so a rate would only slow it.
        raise _error(source, ("runtime.realtime_rate", "runtime.backend"),
                     "runtime.realtime_rate: pacing is for a trial whose ROS graph is "
                     "watched; an in-process trial has none (use runtime.backend=processes, "
                     "or no rate)")
    for key, value, off in (("emulate", runtime.emulate, "none"), ("world", runtime.world, "sim")):
        if value != off and runtime.mode != "realtime":
            raise _error(source, (f"runtime.{key}", "runtime.mode"),
                         f"runtime.{key}: {value} needs runtime.mode realtime (drivers and "
                         f"bridges run on the wall clock)")
    for key, value, off in (("emulate", runtime.emulate, "none"), ("world", runtime.world, "sim"),
                            ("discovery", runtime.discovery, "localhost")):
        if value != off and runtime.backend != "processes":
            raise _error(source, (f"runtime.{key}", "runtime.backend"),
                         f"runtime.{key}: {value} needs runtime.backend processes")
    if runtime.world == "none" and runtime.emulate != "none":
        raise _error(source, ("runtime.emulate", "runtime.world"),
                     "runtime.emulate: nothing to emulate with runtime.world none")
    if runtime.initial_peers and runtime.discovery != "network":
        raise _error(source, ("runtime.initial_peers", "runtime.discovery"),
                     "runtime.initial_peers: needs runtime.discovery network")
    if "algorithm" in cfg.controller.model_fields_set:
        raise _error(source, ("controller.algorithm",),
                     "controller.algorithm: set the list `algorithms` instead")
    _check_algorithms(cfg, source)
    _check_composition(cfg, source)
    try:
        irrb.resolve(experiment.world_params().medium)
    except ValueError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    radius = cfg.robot.radius_m
    if cfg.arena.side_m <= 4 * radius:
        raise _error(source, ("arena.side_m", "robot.radius_m"),
                     f"arena.side_m: {cfg.arena.side_m} is too small for e-pucks")
    chosen = cfg.placement.arrangements
    free = experiment.free_space()
    if free is None and (cfg.placement.t_pose is not None or cfg.placement.d_pose is not None):
        raise _error(source, ("placement.t_pose", "placement.d_pose", "arena.map"),
                     "placement.t_pose, placement.d_pose: named poses need an arena.map")
    for population in cfg.populations:
        try:
            available = count_arrangements(experiment.placement_spec(), cfg.arena.side_m,
                                           population, free)
        except PlacementError as exc:
            raise _error(source, ("arena.map", "placement", "populations"),
                         f"arena.map: population {population}: {exc}") from None
        if chosen != "all":
            bad = [a for a in chosen if not 0 <= a < available]
            if bad:
                raise _error(source, ("placement.arrangements", "populations", "arena"),
                             f"placement.arrangements: {bad} not in 0..{available - 1} for "
                             f"population {population}")
        for arrangement in experiment.arrangements(population):
            try:
                place(experiment.placement_spec(), cfg.arena.side_m, radius, population,
                      arrangement, free)
            except PlacementError as exc:
                raise _error(source, ("populations", "arena", "placement", "robot"),
                             f"populations: {population}: {exc}") from None
    try:
        from swarm_nav.controllers import validate_params
        for algorithm in cfg.algorithms:
            validate_params(experiment.controller_params(algorithm))
    except ValueError as exc:
        raise _error(source, ("controller", "algorithms"), str(exc)) from None
