"""Rigid-body model of the arena: e-puck discs with a differential drive inside four walls.

This is the only module of swarm_nav that imports pymunk. The rest of the world sees numpy
arrays indexed like the roster it was built from.

The drive follows pymunk's "tank" pattern. Each robot is a dynamic disc tied to a kinematic,
shapeless control body by a PivotJoint (linear velocity) and a GearJoint (angular velocity)
whose max_bias is 0: the joints only ever servo velocity, never pull toward a position, and
their max_force caps the force the motors can exert. Contacts are solved with the joints, so
a robot driven into a wall or another robot stalls against it instead of passing through, and
a robot pushed harder than its motors resist gets shoved, as wheels on a floor would.

The commanded twist is constant over a control period, so the ideal path of the robot's
centre is an arc about its instantaneous centre of rotation (ICR). Rather than updating the
control bodies at every substep from Python, each tick the control body spins at the commanded
rate and the pivot's anchor on it sits at the robot's offset from the ICR: the anchor then
moves along the arc by itself and pymunk tracks it with no per-substep Python. The anchor's
phase and length (sinc-scaled) make each substep move the robot along the chord of its arc, so
the substep endpoints lie on the arc exactly. pymunk integrates positions before it solves
velocities, so a new command acts one substep (10 ms by default) late, like a motor latency.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np
import pymunk

try:  # pymunk >= 7.4: read all bodies in one C call instead of four Python accesses each
    from pymunk import batch as _batch

    _HAVE_BATCH = hasattr(_batch, "get_body_layout")
except ImportError:  # pragma: no cover - older pymunk
    _HAVE_BATCH = False

from swarm_nav.core import libm
from swarm_nav.core.params import ArenaParams, RobotPhysicsParams, TimingParams

# Below this rate (rad/s) the ICR is effectively at infinity; drive straight instead so the
# anchor offset v/w cannot blow up.
_STRAIGHT_BELOW_RADPS = 1e-9

# Past this many moving robots drive() works out every robot's twist in a few numpy calls and
# sets the control bodies' angles and velocities through one pymunk.batch call instead of
# three Chipmunk calls each (the pivots' anchors, constraints, are still set one by one): the
# same operations on the same numbers. Below it the per-robot loop costs less than the numpy
# calls (measured: no gain at 12 and 48 robots, 1.6 -> 0.7 ms a tick at 1,000).
BATCH_DRIVE_ABOVE = 64

# Contact tuning. pymunk's default slop (0.1) assumes pixels; in metres that would let discs
# sink 10 cm into each other. Half a millimetre keeps contacts stable and overlaps invisible.
_COLLISION_SLOP_M = 0.0005
# Fraction of an overlap left uncorrected after one second (pymunk's default is about 0.002);
# a faster correction keeps robots that shove each other within the 2 mm tolerance.
_COLLISION_BIAS = 1e-4
# Solver passes per substep. A row of nine robots pushing one another into a wall at full
# force overlaps by 1.7 mm with pymunk's default 10 passes and 1.2 mm with 15; each extra pass
# costs about 0.15 us per substep at 12 robots.
_SOLVER_ITERATIONS = 15

# The property setters themselves: pymunk objects route attribute writes through a Python
# __setattr__ hook that doubles their cost, and the drive writes four per robot per tick.
_set_angle = pymunk.Body.angle.fset
_set_angular_velocity = pymunk.Body.angular_velocity.fset
_set_velocity = pymunk.Body.velocity.fset
_set_anchor_a = pymunk.PivotJoint.anchor_a.fset

# The one place that reaches past pymunk's public API. Those setters and Space.step are thin
# Python wrappers around Chipmunk functions that pymunk calls through cffi; Space.step also
# does bookkeeping this module never needs (deferred adds and removes, post-step callbacks:
# nothing is added or removed after construction, and the bodies' masses are checked in
# __init__). Calling the same Chipmunk functions on pymunk's own handles does the same work:
# at 12 robots it saves about 3 us of setters and 5 us of stepping per tick, 3 % of an
# in-process tick. When a pymunk release moves these internals the public API is used.
try:
    from pymunk._chipmunk import lib as _chipmunk

    _DIRECT = (
        _chipmunk.cpSpaceStep,
        _chipmunk.cpBodySetAngle,
        _chipmunk.cpBodySetAngularVelocity,
        _chipmunk.cpBodySetVelocity,
        _chipmunk.cpPivotJointSetAnchorA,
    )
    _HAVE_DIRECT = True
except (ImportError, AttributeError):  # pragma: no cover - a pymunk without these internals
    _HAVE_DIRECT = False


class ArenaPhysics:
    """pymunk space with the walls and one disc per robot, advanced one control tick at a time.

    `fixed[i]` makes robot i a static body (the T-robot): it never moves, whatever pushes it.
    """

    if _HAVE_BATCH:
        _BATCH_FIELDS = (
            _batch.BodyFields.POSITION
            | _batch.BodyFields.ANGLE
            | _batch.BodyFields.VELOCITY
            | _batch.BodyFields.ANGULAR_VELOCITY
        )
        # What the batch drive sets (on every body: see use_batch_reads).
        _SET_FIELDS = (
            _batch.BodyFields.ANGLE | _batch.BodyFields.VELOCITY
            | _batch.BodyFields.ANGULAR_VELOCITY
        )

    def __init__(
        self,
        arena: ArenaParams,
        robot: RobotPhysicsParams,
        timing: TimingParams,
        poses: np.ndarray,
        fixed: Sequence[bool],
        obstacles: np.ndarray | None = None,
    ) -> None:
        """obstacles: (B, 4) x0, y0, x1, y1 of static boxes inside the walls (a map's occupied
        cells, core/rosmap.py); none by default."""
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        if len(fixed) != len(poses):
            raise ValueError("fixed must have one flag per pose")
        self._count = len(poses)
        self._substeps = int(timing.physics_substeps)
        if self._substeps < 1:
            raise ValueError("physics_substeps must be >= 1")
        self._dt = timing.control_period_s / self._substeps
        self._space = pymunk.Space()
        self._space.gravity = (0.0, 0.0)
        self._space.collision_slop = _COLLISION_SLOP_M
        self._space.collision_bias = _COLLISION_BIAS
        self._space.iterations = _SOLVER_ITERATIONS
        self._add_walls(arena, robot.friction)
        if obstacles is not None:
            self._add_boxes(np.asarray(obstacles, dtype=np.float64).reshape(-1, 4),
                            robot.friction)

        moment = pymunk.moment_for_circle(robot.mass_kg, 0.0, robot.radius_m)
        # What Space.step would assert on its first call, which the direct calls bypass.
        if not (0.0 < robot.mass_kg < math.inf and 0.0 < moment < math.inf):
            raise ValueError(f"robot mass {robot.mass_kg} kg must be positive and finite")
        self._bodies: list[pymunk.Body] = []
        self._moving: list[int] = []
        self._controls: list[pymunk.Body] = []
        self._pivots: list[pymunk.PivotJoint] = []
        for i, (x, y, theta) in enumerate(poses.tolist()):
            if fixed[i]:
                body = pymunk.Body(body_type=pymunk.Body.STATIC)
            else:
                body = pymunk.Body(robot.mass_kg, moment)
            body.position = (x, y)
            body.angle = theta
            disc = pymunk.Circle(body, robot.radius_m)
            disc.friction = robot.friction
            disc.elasticity = 0.0
            self._space.add(body, disc)
            self._bodies.append(body)
            if fixed[i]:
                continue
            control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            control.position = (x, y)
            pivot = pymunk.PivotJoint(control, body, (0.0, 0.0), (0.0, 0.0))
            pivot.max_bias = 0.0
            pivot.max_force = robot.max_drive_force_n
            gear = pymunk.GearJoint(control, body, 0.0, 1.0)
            gear.max_bias = 0.0
            gear.max_force = robot.max_drive_torque_nm
            self._space.add(control, pivot, gear)
            self._moving.append(i)
            self._controls.append(control)
            self._pivots.append(pivot)
        self._moving_index = np.asarray(self._moving, dtype=np.intp)
        self._pose = poses.copy()
        self._velocity = np.zeros((self._count, 3))
        self._batch_columns: np.ndarray | None = None
        self._batch_drive: bool | None = None  # None: by swarm size
        # The pivots' anchors as the batch drive last set them ((2, moving) float64; None:
        # not known, so the next batch drive sets every one).
        self._anchors: np.ndarray | None = None
        self.use_batch_reads(_HAVE_BATCH)
        self.use_direct_calls(_HAVE_DIRECT)
        self._read_state()

    def use_direct_calls(self, enabled: bool) -> None:
        """Drive and step through Chipmunk directly (when available, see the note at the top)
        or through pymunk's public API: the same Chipmunk calls either way, the same numbers.
        """
        space = getattr(self._space, "_space", None)
        handles = [
            (getattr(control, "_body", None), getattr(pivot, "_constraint", None))
            for control, pivot in zip(self._controls, self._pivots, strict=True)
        ]
        if enabled and _HAVE_DIRECT and space is not None and all(
            None not in pair for pair in handles
        ):
            step, set_angle, set_rate, set_velocity, set_anchor = _DIRECT
            self._substep = functools.partial(step, space)
            self._drive_handles = handles
            self._setters = (set_angle, set_rate, set_velocity, set_anchor)
        else:
            self._substep = self._space.step
            self._drive_handles = list(zip(self._controls, self._pivots, strict=True))
            self._setters = (_set_angle, _set_angular_velocity, _set_velocity, _set_anchor_a)

    def use_batch_reads(self, enabled: bool) -> None:
        """Read body state through pymunk.batch (when available) or body by body; both give
        the same numbers, the batch path is about four times faster."""
        if not (enabled and _HAVE_BATCH) or not self._moving:
            self._batch_columns = None
            return
        self._batch_buffer = _batch.Buffer()
        _batch.get_space_bodies(self._space, _batch.BodyFields.BODY_ID, self._batch_buffer)
        order = memoryview(self._batch_buffer.int_buf()).cast("P").tolist()
        record = {body_id: k for k, body_id in enumerate(order)}
        fields = self._BATCH_FIELDS
        layout = _batch.get_body_layout(fields)
        stride = layout.float_stride
        pos = layout[_batch.BodyFields.POSITION][0]
        vel = layout[_batch.BodyFields.VELOCITY][0]
        angle = layout[_batch.BodyFields.ANGLE][0]
        rate = layout[_batch.BodyFields.ANGULAR_VELOCITY][0]
        offsets = np.array([pos, pos + 1, angle, vel, vel + 1, rate], dtype=np.intp)
        rows = np.array([record[self._bodies[i].id] for i in self._moving], dtype=np.intp)
        # Flat indices into the float buffer: one row of six values per moving robot.
        self._batch_columns = rows[:, None] * stride + offsets[None, :]
        # The batch drive: set_space_bodies sets every body of the space, record by record in
        # the order above. Each record holds what the last read gave, so every other body is
        # set to the angle and velocities it has (nothing changes for it), but the control
        # bodies get the new ones.
        set_layout = _batch.get_body_layout(self._SET_FIELDS)
        columns = {field: set_layout[field][0] for field in (
            _batch.BodyFields.ANGLE, _batch.BodyFields.VELOCITY,
            _batch.BodyFields.ANGULAR_VELOCITY)}
        self._set_columns = (columns[_batch.BodyFields.ANGLE],
                             columns[_batch.BodyFields.ANGULAR_VELOCITY],
                             columns[_batch.BodyFields.VELOCITY],
                             columns[_batch.BodyFields.VELOCITY] + 1)
        self._set_sources = np.empty((len(order), set_layout.float_stride), dtype=np.intp)
        self._set_sources[:, list(self._set_columns)] = (
            np.arange(len(order), dtype=np.intp)[:, None] * stride
            + np.array([angle, rate, vel, vel + 1], dtype=np.intp))
        self._set_records = np.array([record[c.id] for c in self._controls], dtype=np.intp)
        self._set_values = np.empty(self._set_sources.shape)
        self._set_buffer = _batch.Buffer()
        self._set_buffer.set_float_buf(self._set_values)

    def use_batch_drive(self, enabled: bool | None) -> None:
        """Set the twists through pymunk.batch (True; needs batch reads), robot by robot
        (False) or by swarm size (None: past BATCH_DRIVE_ABOVE moving robots). Both give the
        same Chipmunk state, bit for bit."""
        self._batch_drive = enabled

    def _add_walls(self, arena: ArenaParams, friction: float) -> None:
        # Thick segments whose inner faces lie exactly on the arena border; the rounded caps
        # overlap at the corners, so the enclosure has no gap.
        half = 0.5 * arena.side_m
        radius = 0.5 * arena.wall_thickness_m
        c = half + radius
        corners = [(-c, -c), (c, -c), (c, c), (-c, c)]
        static = self._space.static_body
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            wall = pymunk.Segment(static, a, b, radius)
            wall.friction = friction
            wall.elasticity = 0.0
            self._space.add(wall)

    def _add_boxes(self, boxes: np.ndarray, friction: float) -> None:
        static = self._space.static_body
        for x0, y0, x1, y1 in boxes.tolist():
            box = pymunk.Poly(static, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
            box.friction = friction
            box.elasticity = 0.0
            self._space.add(box)

    @property
    def count(self) -> int:
        return self._count

    def drive(self, linear_mps: np.ndarray, angular_radps: np.ndarray) -> None:
        """Set every robot's twist (body frame) for the next tick; entries of fixed robots are
        ignored. The values must already respect the wheel limits (see kinematics.clamp_twist).
        """
        if not self._moving:
            return
        batch = self._batch_drive
        if batch is None:
            batch = len(self._moving) > BATCH_DRIVE_ABOVE
        if batch and self._batch_columns is not None:
            self._drive_batch(linear_mps, angular_radps)
            return
        self._anchors = None  # set below, one by one
        dt = self._dt
        half_dt = 0.5 * dt
        angular = np.asarray(angular_radps, dtype=np.float64)
        # pymunk integrates positions before it solves velocities, so the first substep of a
        # tick still moves the robot with the velocity solved last; the new twist takes over
        # from the heading that substep leaves. The sines and cosines for the whole swarm in
        # numpy, the rest per robot in plain floats (the same IEEE operations, in the same
        # order, as whole-array numpy would do them, without a dozen numpy calls per tick).
        heading = self._pose[:, 2] + self._velocity[:, 2] * dt
        cos_heading = libm.cos(heading).tolist()
        sin_heading = libm.sin(heading).tolist()
        sin_half_turn = libm.sin(half_dt * angular).tolist()
        linear_list = np.asarray(linear_mps, dtype=np.float64).tolist()
        angular_list = angular.tolist()
        set_angle, set_rate, set_velocity, set_anchor = self._setters
        straight_below, inf = _STRAIGHT_BELOW_RADPS, math.inf
        for i, (control, pivot) in zip(self._moving, self._drive_handles, strict=True):
            v, w = linear_list[i], angular_list[i]
            cos_h, sin_h = cos_heading[i], sin_heading[i]
            # ICR offset v/w shortened by the chord factor sin(h)/h of a substep's half-angle
            # h, so a substep's straight move spans exactly its arc; a straight driver divides
            # by w^2 = inf and gets no offset.
            turning = abs(w) > straight_below
            radius = (2.0 * v * sin_half_turn[i]) / ((w * w if turning else inf) * dt)
            straight = 0.0 if turning else v
            # The control body turns by w*dt before each solve; starting it half a substep
            # behind makes the solved velocity point along the chord of the substep it is
            # applied over.
            set_angle(control, -(half_dt * w))
            set_rate(control, w)
            set_velocity(control, (straight * cos_h, straight * sin_h))
            set_anchor(pivot, (radius * sin_h, -radius * cos_h))

    def _drive_batch(self, linear_mps: np.ndarray, angular_radps: np.ndarray) -> None:
        """drive() in numpy for the whole swarm: the per-robot loop's operations, element-wise
        in the same order, and one pymunk.batch call for the control bodies."""
        dt = self._dt
        half_dt = 0.5 * dt
        moving = self._moving_index
        v = np.asarray(linear_mps, dtype=np.float64)[moving]
        w = np.asarray(angular_radps, dtype=np.float64)[moving]
        heading = self._pose[moving, 2] + self._velocity[moving, 2] * dt
        cos_h = libm.cos(heading)
        sin_h = libm.sin(heading)
        turning = np.abs(w) > _STRAIGHT_BELOW_RADPS
        radius = (2.0 * v * libm.sin(half_dt * w)) / (np.where(turning, w * w, math.inf) * dt)
        straight = np.where(turning, 0.0, v)
        values = self._set_values
        np.take(self._read_flat, self._set_sources, out=values)
        records = self._set_records
        angle, rate, vx, vy = self._set_columns
        values[records, angle] = -(half_dt * w)
        values[records, rate] = w
        values[records, vx] = straight * cos_h
        values[records, vy] = straight * sin_h
        _batch.set_space_bodies(self._space, self._SET_FIELDS, self._set_buffer)
        # The pivots' anchors, set one by one: only those whose value changed, to the bit (a
        # robot driving straight keeps (+-0, -+0) for its whole run). Setting an anchor to the
        # value it holds changes nothing: the setter also wakes the bodies, which never sleep
        # here (the space's sleep threshold is left at infinity).
        anchors = np.empty((2, moving.size))
        np.multiply(radius, sin_h, out=anchors[0])
        np.multiply(-radius, cos_h, out=anchors[1])
        last = self._anchors
        if last is None:
            changed = np.arange(moving.size)
        else:
            bits, last_bits = anchors.view(np.int64), last.view(np.int64)
            changed = np.flatnonzero((bits[0] != last_bits[0]) | (bits[1] != last_bits[1]))
        self._anchors = anchors
        set_anchor = self._setters[3]
        handles = self._drive_handles
        x, y = anchors[:, changed].tolist()  # only the anchors to set become Python floats
        for k, ax, ay in zip(changed.tolist(), x, y, strict=True):
            set_anchor(handles[k][1], (ax, ay))

    def advance(self) -> None:
        """One control period in fixed substeps."""
        substep = self._substep
        dt = self._dt
        for _ in range(self._substeps):
            substep(dt)
        self._read_state()

    def _read_state(self) -> None:
        if self._batch_columns is not None:
            buffer = self._batch_buffer
            buffer.clear()
            _batch.get_space_bodies(self._space, self._BATCH_FIELDS, buffer)
            # Every body's record as read, for the batch drive (valid until the next read).
            self._read_flat = np.frombuffer(buffer.float_buf(), dtype=np.float64)
            values = self._read_flat.take(self._batch_columns)
            self._pose[self._moving_index] = values[:, :3]
            self._velocity[self._moving_index] = values[:, 3:]
            return
        pose = self._pose
        vel = self._velocity
        bodies = self._bodies
        for i in self._moving:
            body = bodies[i]
            p = body.position
            v = body.velocity
            pose[i, 0] = p.x
            pose[i, 1] = p.y
            pose[i, 2] = body.angle
            vel[i, 0] = v.x
            vel[i, 1] = v.y
            vel[i, 2] = body.angular_velocity

    @property
    def poses(self) -> np.ndarray:
        """(N, 3) x, y, unwrapped heading; a view that the next advance() overwrites."""
        return self._pose

    @property
    def velocities(self) -> np.ndarray:
        """(N, 3) world-frame vx, vy and angular rate; a view that advance() overwrites."""
        return self._velocity
