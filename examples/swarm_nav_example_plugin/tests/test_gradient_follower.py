"""The example plugin: registered in swarm_nav's entry-point group, its D's rule, its
parameters validated by the experiment config, and trials beside can in-process."""

from __future__ import annotations

import math

import pytest
from swarm_nav_example_plugin.gradient import GRADIENT_FOLLOWER, GradientSeeker

from swarm_nav.controllers import make_controller, registry
from swarm_nav.core.params import ControllerParams, RobotPhysicsParams
from swarm_nav.core.streams import robot_streams
from swarm_nav.core.types import NavPayload, Reception, Role, SensorFrame
from swarm_nav.experiment.config import ConfigError, load_experiment
from swarm_nav.experiment.inprocess import run_trial
from swarm_nav.experiment.sweep import trial_specs

CLEAR = (0.1,) * 8  # every proximity ray clear (range max 0.1 m)


def seeker(**options) -> GradientSeeker:
    params = ControllerParams(algorithm="gradient_follower",
                              plugin_params=GRADIENT_FOLLOWER.options_json(options))
    return make_controller(5, Role.D, params, robot_streams(1, 5), RobotPhysicsParams())


def heard(sender: int, distance_m: float, range_m: float, bearing_rad: float) -> Reception:
    payload = NavPayload(sender, Role.F, 0, True, 2, 1, distance_m)
    return Reception(payload, range_m, bearing_rad)


def frame(*receptions: Reception, tick: int = 0) -> SensorFrame:
    return SensorFrame(5, tick, CLEAR, 0.1, tuple(sorted(receptions,
                                                         key=lambda r: r.payload.sender_id)))


def test_registered_under_its_own_package() -> None:
    assert registry.get("gradient_follower") is GRADIENT_FOLLOWER
    assert registry.package_of("gradient_follower") == "swarm_nav_example_plugin"


@pytest.mark.parametrize("left_m, right_m, turns", [(0.2, 0.6, 1.0), (0.6, 0.2, -1.0)])
def test_d_turns_toward_the_least_effective_distance(left_m, right_m, turns) -> None:
    d = seeker()
    out = d.step(frame(heard(1, left_m, 0.3, 1.0), heard(2, right_m, 0.3, -1.0)), 0.1)
    assert math.copysign(1.0, out.command.angular_radps) == turns
    assert d.state()["target_id"] == (1 if turns > 0 else 2)
    assert d.state()["mode"] == "follow"
    assert not out.message.emitting


def test_d_walks_when_it_hears_nobody_with_a_distance() -> None:
    d = seeker()
    silent = NavPayload(1, Role.F, 0, True)  # distance unknown (inf): nothing to follow
    d.step(frame(Reception(silent, 0.3, 0.5)), 0.1)
    assert d.state()["mode"] in ("walk_run", "walk_turn") and d.state()["target_id"] is None


def test_its_parameters_reach_d() -> None:
    slow, fast = seeker(speed_mps=0.05), seeker(speed_mps=0.12)
    ahead = frame(heard(1, 0.2, 0.3, 0.0))
    assert slow.step(ahead, 0.1).command.linear_mps < fast.step(ahead, 0.1).command.linear_mps


def test_config_validates_its_section() -> None:
    experiment = load_experiment(None, ["algorithms=[can, gradient_follower]",
                                        "plugins.gradient_follower.speed_mps=0.05"])
    assert experiment.resolved["plugins"] == {
        "gradient_follower": {"speed_mps": 0.05, "heading_gain": 3.0}}
    with pytest.raises(ConfigError, match=r"plugins\.gradient_follower\.speed: unknown key"):
        load_experiment(None, ["algorithms=[gradient_follower]",
                               "plugins.gradient_follower.speed=0.05"])
    with pytest.raises(ConfigError, match=r"plugins\.gradient_follower\.speed_mps: .*0\.129"):
        load_experiment(None, ["algorithms=[gradient_follower]",
                               "plugins.gradient_follower.speed_mps=1.0"])


def test_in_process_trials_beside_can() -> None:
    experiment = load_experiment(None, [
        "algorithms=[can, gradient_follower]", "populations=[6]", "timing.time_limit_s=400"])
    specs = trial_specs(experiment)
    assert sorted(s.algorithm for s in specs) == ["can", "gradient_follower"]
    results = {s.algorithm: run_trial(s.world, s.controller, s.roster, s.seed) for s in specs}
    for algorithm, result in results.items():
        assert result.outcome in ("reached", "timeout"), (algorithm, result.outcome)
    # The same arrangement and seed, a different D: the trajectories part.
    can, mine = results["can"], results["gradient_follower"]
    ticks = min(can.ticks, mine.ticks)
    assert (can.poses[:ticks + 1] != mine.poses[:ticks + 1]).any()
    # Deterministic: the plugin's trial again gives the same bits.
    spec = next(s for s in specs if s.algorithm == "gradient_follower")
    again = run_trial(spec.world, spec.controller, spec.roster, spec.seed)
    assert again.outcome == mine.outcome and again.ticks == mine.ticks
    assert again.poses.tobytes() == mine.poses.tobytes()
