"""Parameter sets with their defaults, one frozen dataclass per component.

The ROS nodes declare one ROS parameter per field (name = field name), the experiment config
validates against the same fields, and the pure code takes these objects as arguments. The
numbers come from docs/architecture.md §5.1 unless a comment says otherwise.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, TypeVar


def _p(default: Any, doc: str, **bounds: Any) -> Any:
    """A field with its ROS parameter description and the bounds the config accepts."""
    return field(default=default, metadata={"doc": doc, **bounds})


@dataclass(frozen=True, slots=True)
class RobotPhysicsParams:
    """An e-puck: a 74 mm disc on two wheels."""

    radius_m: float = _p(0.037, "body radius (m)", gt=0.0, le=0.5)
    mass_kg: float = _p(0.150, "body mass (kg)", gt=0.0)
    wheel_radius_m: float = _p(0.0205, "wheel radius (m)", gt=0.0)
    axle_length_m: float = _p(0.053, "distance between the wheels (m)", gt=0.0)
    max_wheel_speed_radps: float = _p(6.28, "wheel speed limit (rad/s; 1000 steps/s)", gt=0.0)
    friction: float = _p(0.6, "Coulomb friction between bodies and with walls", ge=0.0)
    # The drive tracks the commanded wheel speeds through a stiff velocity servo: pymunk applies
    # up to this force/torque to reach the commanded twist each substep, so a robot pushed by
    # another, or driving into a wall, is stopped by the contact instead of passing through.
    max_drive_force_n: float = _p(5.0, "largest force the drive servo applies (N)", gt=0.0)
    max_drive_torque_nm: float = _p(0.2, "largest torque the drive servo applies (N m)", gt=0.0)

    @property
    def max_linear_mps(self) -> float:
        return self.max_wheel_speed_radps * self.wheel_radius_m

    @property
    def max_angular_radps(self) -> float:
        return 2.0 * self.max_linear_mps / self.axle_length_m


@dataclass(frozen=True, slots=True)
class ArenaParams:
    side_m: float = _p(2.0, "side of the square arena (m); origin at its centre", gt=0.0, le=100.0)
    wall_thickness_m: float = _p(0.02, "wall thickness (m)", gt=0.0)
    map: str = _p("", "a map_server map YAML whose occupied cells are static obstacles inside "
                      "the walls (core/rosmap.py); empty: no obstacles")


@dataclass(frozen=True, slots=True)
class MediumParams:
    """The IR range-and-bearing link."""

    ir_range_m: float = _p(0.40, "IR range-and-bearing range, centre to centre (m)", gt=0.0)
    occlusion: bool = _p(True, "other robots' bodies block the line of sight")
    range_noise_std_m: float = _p(0.0, "additive Gaussian noise on the measured range (m)",
                                  ge=0.0)
    range_noise_rel: float = _p(0.0, "multiplicative Gaussian noise std, fraction of the range",
                                ge=0.0, le=1.0)
    bearing_noise_std_rad: float = _p(0.0, "Gaussian noise on the measured bearing (rad)",
                                      ge=0.0)
    packet_loss: float = _p(0.0, "probability that one delivery is lost", ge=0.0, le=1.0)
    max_receptions_per_tick: int = _p(
        0, "receptions a robot can take per tick, nearest first; 0 = unlimited "
           "(ARGoS' board handles about 5)", ge=0)
    preset: str = _p(
        "none", "a measured noise model of a real board: none (the fields above only) or "
                "epuck_irrb (the e-puck range-and-bearing board: range from a log-normal "
                "received intensity, at most 5 receptions per tick; swarm_nav/world/irrb.py); "
                "the range noise fields must then be 0, bearing noise and loss add as set",
        choices=("none", "epuck_irrb"))


@dataclass(frozen=True, slots=True)
class ProximityParams:
    range_m: float = _p(0.04, "useful range of the IR proximity sensors (m)", gt=0.0)
    noise_std_m: float = _p(0.0, "Gaussian noise on proximity readings (m)", ge=0.0)
    # Sensor directions from the robot's heading, counter-clockwise positive (e-puck layout).
    angles_deg: tuple[float, ...] = _p(
        (-17.0, -46.0, -90.0, -152.0, 152.0, 90.0, 46.0, 17.0),
        "sensor directions from the heading, counter-clockwise positive (deg)",
        min_length=8, max_length=8)


@dataclass(frozen=True, slots=True)
class TimingParams:
    control_period_s: float = _p(0.1, "one tick: one control step of every robot (s)",
                                 gt=0.0, le=10.0)
    physics_substeps: int = _p(10, "pymunk steps per tick", ge=1, le=1000)
    time_limit_s: float = _p(600.0, "referee: the trial fails at this sim time (s)", gt=0.0)
    touch_margin_m: float = _p(0.01, "referee: D touches T at centre distance <= 2 r + this (m)",
                               ge=0.0)


@dataclass(frozen=True, slots=True)
class WorldParams:
    arena: ArenaParams = ArenaParams()
    robot: RobotPhysicsParams = RobotPhysicsParams()
    medium: MediumParams = MediumParams()
    proximity: ProximityParams = ProximityParams()
    timing: TimingParams = TimingParams()


# Obstacle avoidance acts on the proximity rays within this angle of the heading (front and
# side rays); rays farther back are ignored, driving forward already moves away from them.
# One constant for the controllers (motion.ObstacleAvoidance) and the world's crowding measure.
AVOIDANCE_SIDE_DEG = 120.0


@dataclass(frozen=True, slots=True)
class ControllerParams:
    """Behaviour of every robot. See docs/algorithms.md for each choice and its reason.

    Field metadata: `doc` (ROS parameter description), `choices` / `gt` / `ge` / `le` (what the
    experiment config and swarm_nav.controllers.validate_params accept).
    """

    # Any algorithm registered in the entry-point group swarm_nav.algorithms
    # (controllers/registry.py): the built-ins below, or a plugin's (docs/plugins.md).
    algorithm: str = field(default="cardinality", metadata={
        "doc": "navigation algorithm: random_walk (D ignores messages), random_walk_homing (D "
               "steers to T only while it hears T itself), can, cardinality, adaptive (can or "
               "cardinality by locally sensed density), hoff_cardinality (Hoff et al.'s "
               "beacons), or a plugin's name"})
    # The algorithm's own parameters (a plugin's params_model), as canonical JSON; "" for
    # none. The experiment config's `plugins.<name>` section fills it (not a controller key).
    plugin_params: str = field(default="", metadata={
        "config": False,
        "doc": "the algorithm's own parameters as JSON (a plugin's; empty for the built-ins)"})
    # 78 % of the e-puck's top wheel speed (0.129 m/s): leaves headroom for steering while driving
    # so a gentle correction does not force the wheel limit to cut the forward speed.
    cruise_speed_mps: float = field(default=0.10, metadata={
        "gt": 0.0, "doc": "forward speed while walking or navigating (m/s)"})
    # Random walk: a straight run of exponentially distributed length, then a turn to a
    # uniformly random heading (Ducatelle's reimplementations). A mean run of 5 s is 0.5 m at
    # cruise speed: longer than the IR range, so a forager carries information across
    # neighbourhoods instead of dithering in one, yet it turns several times per arena crossing.
    walk_mean_run_s: float = field(default=5.0, metadata={
        "gt": 0.0, "doc": "random walk: mean duration of a straight run (s, exponential)"})
    # Half the top yaw rate (4.86 rad/s): the largest turn (pi) takes 1.3 s, in place.
    turn_speed_radps: float = field(default=2.5, metadata={
        "gt": 0.0, "doc": "turn rate of random-walk turns and obstacle avoidance (rad/s)"})
    # Obstacle avoidance: turn away when a front or side proximity ray sees something nearer than
    # this. Below the 4 cm useful range (where readings are noisiest), above contact.
    avoid_distance_m: float = field(default=0.03, metadata={
        "ge": 0.0, "doc": "a front or side proximity reading below this triggers avoidance (m)"})
    # "Comparable freshness": a message is comparably fresh when its freshness is at most this
    # many T broadcasts older than the freshest information the robot knows. T broadcasts once
    # per tick and each relay hop lags one tick, so 10 covers every live path across the arena
    # (a 2.8 m diagonal is at most 8 hops of 0.4 m) while rejecting anything over 1 s old.
    # 0 gives the strict reading: only the very freshest counts.
    freshness_window: int = field(default=10, metadata={
        "ge": 0, "doc": "T broadcasts a message may lag the freshest known and still count"})
    # Ducatelle et al. (2014): a robot carries its navigation table until newer information
    # replaces it; the network is delay tolerant, information travels on board. 0 = exactly that.
    # A positive value is the departure this project used before issue 17 (10 s): re-transmit a
    # message without fresher news for at most this long, then fall silent and forget it.
    relay_hold_s: float = field(default=0.0, metadata={
        "ge": 0.0, "doc": "0: keep held information until superseded (Ducatelle); > 0: "
                          "re-transmit it without fresher news for at most this long (s)"})
    # Ducatelle et al.: "as A moves around, it updates the information in its navigation table":
    # the distance driven since an entry was adopted (odometry) is added to its distance, so a
    # moving relay's estimate grows honest instead of staying optimistic. `auto` follows the text
    # of each algorithm: on for can (Ducatelle), off for cardinality, whose paper has a relay
    # with nothing fresh "simply re-transmit their previously transmitted message" unchanged.
    relay_odometry: str = field(default="auto", metadata={
        "choices": ("auto", "on", "off"),
        "doc": "relays add the distance they drive to their held distance: auto (on for can, off "
               "for cardinality), on, off"})
    # Cardinality corrective move: steer back toward the stored position of the lower-cardinality
    # neighbour for at most this long. Turning round takes about 1 s, then 3 s of driving covers
    # 0.3 m, enough to re-enter the IR range of a neighbour that was lost at its edge.
    corrective_max_s: float = field(default=4.0, metadata={
        "ge": 0.0, "doc": "longest cardinality corrective move (s); 0 disables it"})
    # ...or until the dead-reckoned stored position is this close: the neighbour is not there.
    # Either way the move ends without the neighbour, the forager gives it up (forgets the stored
    # cardinality and re-anchors to the best it hears) and forages on.
    corrective_arrive_m: float = field(default=0.05, metadata={
        "ge": 0.0, "doc": "a corrective move gives up this close to the stored position (m)"})
    # Steering toward a bearing (rad/s per rad of error). 3.0 x 0.1 s control period = 0.3: the
    # heading error shrinks 30 % a tick without discrete-time overshoot; errors above 1.6 rad
    # saturate the yaw-rate limit, so large turns run at full rate.
    heading_gain: float = field(default=3.0, metadata={
        "gt": 0.0, "doc": "steering gain toward a bearing (rad/s per rad)"})
    # Ducatelle et al.: the navigator moves towards the location of the sender whose information
    # was better (kept by dead reckoning) until it gets there or better information arrives.
    # 0 = exactly that. A positive value is the departure used before issue 17 (1 s): the goal is
    # dropped this long after it was last adopted, and D random-walks.
    nav_memory_s: float = field(default=0.0, metadata={
        "ge": 0.0, "doc": "0: D heads for its chosen sender's remembered position until it arrives "
                          "or better information comes (Ducatelle); > 0: it drops the goal this "
                          "long after adopting it (s)"})
    # Arrival: the remembered position is this close (a sender still there is at least two radii,
    # 0.074 m, away, so arriving means the sender has left). D then random-walks until better
    # information comes. The same 5 cm as corrective_arrive_m. 0 = never arrives (the earlier
    # reading, where only nav_memory_s ended a goal).
    nav_arrive_m: float = field(default=0.05, metadata={
        "ge": 0.0, "doc": "D has reached its remembered goal this close to it (m); 0 = never"})
    # Ducatelle et al.: the navigator switches only when new information is better than what it
    # holds (newer sequence number, or the same with a shorter distance). `every_tick` is the
    # departure used before issue 17: re-pick the best comparably fresh sender every tick.
    nav_switch: str = field(default="better", metadata={
        "choices": ("better", "every_tick"),
        "doc": "when D changes its goal: better (only on better information, Ducatelle) or "
               "every_tick (the best sender heard each tick)"})
    # D closing in on T: within this IR range of T, D's proximity rays within touch_cone_deg of
    # T's bearing are ignored, else obstacle avoidance would turn D away 3 cm short of the 1 cm
    # contact the referee needs. At 0.14 m centre distance the gap (0.066 m) is narrower than a
    # robot, so what those rays see is T itself.
    touch_range_m: float = field(default=0.14, metadata={
        "ge": 0.0, "doc": "within this range of T, D does not avoid T (m)"})
    # Covers the +-17 and +-46 deg sensors, not the +-90 side ones.
    touch_cone_deg: float = field(default=50.0, metadata={
        "ge": 0.0, "le": 180.0, "doc": "rays this close to T's bearing are ignored then (deg)"})
    # adaptive: each mobile robot estimates its local density as the mean number of distinct
    # senders it heard per tick over the last adaptive_window_s, and behaves as cardinality
    # while sparse, as can while dense. The thresholds are a prior from geometry, fixed before
    # any study (docs/algorithms.md, "adaptive"): a forager of an N-robot swarm placed uniformly
    # in the 2 m arena hears on average (N - 2) x 0.1051 emitting neighbours within 0.4 m (the
    # disc's mean share of the square, edges included; D is silent). The paper finds the two
    # comparable from 9 down to 6 robots, cardinality better below 6 and worse above 9:
    # N = 6 gives 0.42, N = 9 gives 0.74. Between them either behaviour is as good, so that band
    # is the hysteresis: switch to can above 0.74, back to cardinality below 0.42.
    adaptive_sparse_below: float = field(default=0.42, metadata={
        "ge": 0.0, "doc": "adaptive: back to cardinality when the density estimate (senders "
                          "heard per tick) falls below this"})
    adaptive_dense_above: float = field(default=0.74, metadata={
        "ge": 0.0, "doc": "adaptive: to can when the density estimate rises above this; "
                          "must exceed adaptive_sparse_below"})
    # A neighbour stays in range about 4 s (0.4 m at the 0.1 m/s cruise speed), so a 60 s window
    # holds about 15 independent looks: the estimate's noise (about 0.76 / sqrt(15) = 0.2 at
    # the band's centre) is then smaller than the band (0.32).
    adaptive_window_s: float = field(default=60.0, metadata={
        "gt": 0.0, "doc": "adaptive: sliding window of the density estimate (s); no switch "
                          "before it has filled"})
    # After a switch the mode is kept at least half a window, so at least half of the evidence
    # for the next switch was gathered in the new mode.
    adaptive_dwell_s: float = field(default=30.0, metadata={
        "ge": 0.0, "doc": "adaptive: shortest time in a mode after a switch (s)"})
    # hoff_cardinality: a walker (F) that has heard the frontier of the beacons (T or a beacon
    # of known cardinality m, and none of m + 1) for this long without a break stops for good
    # and becomes a beacon. Each walker draws its own wait uniformly in (0, beacon_wait_s] once,
    # so walkers reaching the frontier together (at the start, all those near T) do not all
    # settle on the same tick: the first to settle takes m + 1 and the others, hearing it, walk
    # on. 4 s is the time to cross the 0.4 m IR range at cruise speed.
    beacon_wait_s: float = field(default=4.0, metadata={
        "gt": 0.0, "doc": "hoff_cardinality: how long a walker must hear the frontier of the "
                          "beacons without a break before it becomes a beacon (s); each draws "
                          "its wait in (0, this]"})
    # hoff_cardinality: D has reached a beacon this close (centre to centre): inside it D hears
    # the beacon's cardinality as "where I am" and descends only to strictly lower ones. Avoidance
    # stops D about 0.104 m from a beacon (two radii + the 3 cm avoid distance); 0.15 m leaves room.
    beacon_arrive_m: float = field(default=0.15, metadata={
        "gt": 0.0, "doc": "hoff_cardinality: D has reached a beacon this close (m)"})
    # D transmits? Figure 2 of the paper gives the D-robot no transmit step (T and F have one),
    # and a navigator relaying its own moving estimate would feed the chain. When true, D sends
    # its estimate with role D and foragers treat it like any relay.
    d_transmits: bool = field(default=False, metadata={
        "doc": "whether D transmits its navigation estimate"})


P = TypeVar("P")


def replace_fields(params: P, values: dict[str, Any]) -> P:
    """A copy of a (possibly nested) params dataclass with some fields replaced.

    Nested dataclasses take nested dicts. Unknown keys raise KeyError naming the key.
    """
    if not values:
        return params
    known = {f.name: f for f in dataclasses.fields(params)}
    changes: dict[str, Any] = {}
    for key, value in values.items():
        if key not in known:
            raise KeyError(key)
        current = getattr(params, key)
        if dataclasses.is_dataclass(current) and isinstance(value, dict):
            changes[key] = replace_fields(current, value)
        elif isinstance(current, tuple):
            changes[key] = tuple(value)
        else:
            changes[key] = value
    return dataclasses.replace(params, **changes)


def as_dict(params: Any) -> dict[str, Any]:
    """Nested dict of a params dataclass (tuples become lists, infinities stay floats)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        if dataclasses.is_dataclass(value):
            out[f.name] = as_dict(value)
        elif isinstance(value, tuple):
            out[f.name] = list(value)
        else:
            out[f.name] = value
    return out


def is_finite_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
