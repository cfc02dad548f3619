"""The IR range-and-bearing medium: who hears whom in one tick, and what their boards measure.

A transmission reaches every other robot whose centre is within ir_range_m of the sender's,
unless (with occlusion on) a third robot's disc cuts the line between the two centres. Each
delivery's measured range and bearing carry Gaussian noise and the delivery may be lost.

Randomness: when any noise or loss is configured, each candidate delivery (in range, line of
sight) receiver <- sender at tick t gets its loss uniform and its three standard normals
(additive range, relative range, bearing) from the world's medium stream at counter
(t, receiver id, sender id, purpose) (swarm_nav.core.streams.WorldStreams.link_draws). A link's
draws are a function of the seed, the link and the tick alone: not of which other links exist,
of the order they are found in, or of the values of other parameters, so two settings that
differ in one noise level see the same random numbers everywhere else. The ideal setting draws
nothing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from swarm_nav.core import libm
from swarm_nav.core.params import MediumParams
from swarm_nav.core.streams import WorldStreams
from swarm_nav.core.types import Link, NavPayload, Reception
from swarm_nav.world import irrb
from swarm_nav.world.geometry import Geometry
from swarm_nav.world.obstacles import Obstacles

_TWO_PI = 2.0 * math.pi
# A NamedTuple's own __new__ is a Python function around this: the same object, built at less
# than half the cost (one Reception per delivery, one SensorFrame per robot and tick).
_new = tuple.__new__


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi]."""
    wrapped = math.pi - np.mod(math.pi - np.asarray(angle, dtype=np.float64), _TWO_PI)
    # np.mod may round a tiny negative remainder up to 2 pi, which would give -pi.
    return np.where(wrapped <= -math.pi, math.pi, wrapped)


class Delivery:
    """What the medium delivered in one tick: `receptions`, receiver id -> receptions by sender
    id, and `links`, sorted by (sender id, receiver id). The links are built when first asked
    for: only a snapshot needs them, and an in-process trial without a tap takes none."""

    __slots__ = ("_links", "_recv", "_robot_ids", "_send", "receptions")

    def __init__(
        self,
        receptions: dict[int, tuple[Reception, ...]],
        robot_ids: Sequence[int] = (),
        send: np.ndarray | None = None,
        recv: np.ndarray | None = None,
    ) -> None:
        """send[k] -> recv[k]: the rows (in robot_ids) of each delivery; none when omitted."""
        self.receptions = receptions
        self._robot_ids = robot_ids
        self._send = send
        self._recv = recv
        self._links: tuple[Link, ...] | None = None if send is not None else ()

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Delivery):
            return NotImplemented
        return self.receptions == other.receptions and self.links == other.links

    __hash__ = None  # type: ignore[assignment]  # holds a dict, as the dataclass it was

    def __repr__(self) -> str:
        return f"Delivery(receptions={self.receptions!r}, links={self.links!r})"

    @property
    def links(self) -> tuple[Link, ...]:
        if self._links is None:
            ids, send, recv = self._robot_ids, self._send, self._recv
            send_rows, recv_rows = send.tolist(), recv.tolist()
            self._links = tuple(
                Link(ids[send_rows[k]], ids[recv_rows[k]])
                for k in np.lexsort((recv, send)).tolist()
            )
        return self._links


EMPTY_DELIVERY = Delivery({})


class IrMedium:
    """Range-and-bearing broadcast between equal discs of `radius_m` (the occluders)."""

    def __init__(self, params: MediumParams, radius_m: float,
                 obstacles: Obstacles | None = None) -> None:
        """obstacles: a map's boxes (world/obstacles.py); a box cutting the line between two
        centres blocks the link whatever `occlusion` says (that is about robots' bodies)."""
        self._obstacles = obstacles if obstacles else None
        if not 0.0 <= params.packet_loss <= 1.0:
            raise ValueError(f"packet_loss must be in [0, 1], got {params.packet_loss}")
        if params.max_receptions_per_tick < 0:
            raise ValueError("max_receptions_per_tick must be >= 0 (0 = unlimited)")
        params = irrb.resolve(params)
        self._params = params
        self._radius = float(radius_m)
        self._irrb = params.preset == "epuck_irrb"
        self._noisy = (
            self._irrb
            or params.range_noise_std_m > 0.0
            or params.range_noise_rel > 0.0
            or params.bearing_noise_std_rad > 0.0
            or params.packet_loss > 0.0
        )

    @property
    def reach_m(self) -> float:
        """The largest centre distance deliver() looks at: the IR range plus one radius (a
        body that can cut a line of sight within range)."""
        return self._params.ir_range_m + self._radius

    def deliver(
        self,
        geometry: Geometry,
        robot_ids: Sequence[int],
        payloads: Sequence[NavPayload | None],
        can_receive: np.ndarray,
        streams: WorldStreams | None = None,
        tick: int = 0,
        id_array: np.ndarray | None = None,
    ) -> Delivery:
        """Deliver the transmissions of one tick, whose frames are of tick `tick`.

        geometry: every body in the arena (every body occludes), rows matching robot_ids,
        which ascend. payloads: per row, what it sends, or None when silent; a payload whose
        `emitting` is False is not sent. can_receive: (N,) bool. streams is required when the
        params configure noise or loss; id_array: robot_ids as an int array (made when
        omitted).
        """
        n = len(robot_ids)
        sending = np.array([p is not None and p.emitting for p in payloads], dtype=bool)
        if n < 2 or not sending.any():
            return EMPTY_DELIVERY
        params = self._params
        can_receive = np.asarray(can_receive, dtype=bool)
        if geometry.dense:
            # Row = receiver, column = sender.
            candidate = geometry.dist2 <= params.ir_range_m * params.ir_range_m
            candidate &= sending[None, :]
            candidate &= can_receive[:, None]
            recv, send = candidate.nonzero()  # row-major: by receiver, then by sender
            seg = geometry.offsets[recv, send]  # receiver -> sender
            seg2 = geometry.dist2[recv, send]
        else:
            # The same pairs in the same order (geometry.py): sorted by (receiver, sender).
            pairs = geometry.pairs(params.ir_range_m)
            keep = sending[pairs.j] & can_receive[pairs.i]
            recv, send = pairs.i[keep], pairs.j[keep]
            seg, seg2 = pairs.offsets[keep], pairs.dist2[keep]
        if recv.size == 0:
            return EMPTY_DELIVERY
        if self._obstacles is not None:
            keep = ~self._obstacles.blocks(geometry.positions[recv], geometry.positions[send])
            recv, send, seg, seg2 = recv[keep], send[keep], seg[keep], seg2[keep]
            if recv.size == 0:
                return EMPTY_DELIVERY
        if params.occlusion and n > 2:
            keep = ~self._occluded(geometry, recv, send, seg, seg2)
            recv, send, seg, seg2 = recv[keep], send[keep], seg[keep], seg2[keep]
            if recv.size == 0:
                return EMPTY_DELIVERY
        true_range = np.sqrt(seg2)
        # The sender's direction in the receiver's frame: rotate by the receiver's -heading.
        # (The arctangent of the parts is what np.angle computes; libm's product and
        # arctangent have the same bits on every CPU.)
        ahead, left = libm.mul_conj(seg, geometry.headings[recv])
        bearing = libm.arctan2(left, ahead)
        measured_range = true_range
        if self._noisy:
            if streams is None:
                raise ValueError(
                    "the medium has noise or loss configured but no streams were given")
            ids = np.asarray(robot_ids, dtype=np.int64) if id_array is None else id_array
            additive, relative, angular, lost_draw = streams.link_draws(
                tick, ids[recv], ids[send], ids)
            if self._irrb:
                measured_range = irrb.epuck_irrb_range(true_range, additive)
            else:
                measured_range = (
                    true_range
                    + params.range_noise_std_m * additive
                    + params.range_noise_rel * true_range * relative
                )
                np.maximum(measured_range, 0.0, out=measured_range)
            bearing = bearing + params.bearing_noise_std_rad * angular
            keep = lost_draw >= params.packet_loss
            recv, send = recv[keep], send[keep]
            true_range, measured_range, bearing = (
                true_range[keep],
                measured_range[keep],
                bearing[keep],
            )
        if params.max_receptions_per_tick > 0 and recv.size > params.max_receptions_per_tick:
            keep = self._nearest_per_receiver(recv, send, true_range)
            recv, send = recv[keep], send[keep]
            measured_range, bearing = measured_range[keep], bearing[keep]
        return self._package(robot_ids, payloads, recv, send, measured_range, wrap_angle(bearing))

    def _occluded(
        self,
        geometry: Geometry,
        recv: np.ndarray,
        send: np.ndarray,
        seg: np.ndarray,
        seg2: np.ndarray,
    ) -> np.ndarray:
        # A third disc blocks the line of sight when its centre lies closer than one radius to
        # the segment between the two centres (closest point of the segment, so a disc beside
        # an endpoint but not between the two robots does not count). Only bodies within
        # range + radius of the receiver can touch the segment: test those (pair, body)
        # triplets only, which keeps large swarms from paying pairs x bodies.
        reach = self.reach_m
        if geometry.dense:
            # (P, N); the receiver itself is already out (dist2 is +inf on the diagonal).
            nearby = geometry.dist2[recv] < reach * reach
            nearby[np.arange(recv.size), send] = False
            pair_idx, body_idx = nearby.nonzero()
            rel = geometry.offsets[recv[pair_idx], body_idx]  # the body seen from the receiver
        else:
            pair_idx, rel = self._nearby_bodies(geometry, recv, send, reach)
        blocked = np.zeros(recv.size, dtype=bool)
        if pair_idx.size == 0:
            return blocked
        line = seg[pair_idx]
        u = libm.dot(rel, line) / seg2[pair_idx]
        # Clamped to the segment (np.clip's Python wrapper costs more than these two calls).
        np.minimum(np.maximum(u, 0.0, out=u), 1.0, out=u)
        gap = rel - u * line
        hit = gap.real * gap.real + gap.imag * gap.imag < self._radius * self._radius
        blocked[pair_idx[hit]] = True
        return blocked

    @staticmethod
    def _nearby_bodies(
        geometry: Geometry, recv: np.ndarray, send: np.ndarray, reach: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The dense form's (pair index, offset receiver -> body) of every body closer than
        `reach` to a pair's receiver other than its sender, from the sparse pairs: each
        receiver's run of neighbours (sorted by body) repeated once per pair it receives."""
        near = geometry.pairs(reach, strict=True)
        starts = near.row_starts(geometry.count)
        first = starts[recv]
        count = starts[recv + 1] - first
        total = int(count.sum())
        pair_idx = np.repeat(np.arange(recv.size), count)
        flat = np.repeat(first - (np.cumsum(count) - count), count) + np.arange(total)
        keep = near.j[flat] != send[pair_idx]
        return pair_idx[keep], near.offsets[flat[keep]]

    def _nearest_per_receiver(
        self, recv: np.ndarray, send: np.ndarray, true_range: np.ndarray
    ) -> np.ndarray:
        # The board decodes the strongest signals, i.e. the nearest senders; ties go to the
        # lower sender id so the choice never depends on float noise in the sort.
        limit = self._params.max_receptions_per_tick
        order = np.lexsort((send, true_range, recv))
        grouped = recv[order]
        group_start = np.r_[0, np.flatnonzero(grouped[1:] != grouped[:-1]) + 1]
        sizes = np.diff(np.r_[group_start, grouped.size])
        rank = np.arange(grouped.size) - np.repeat(group_start, sizes)
        keep = np.zeros(recv.size, dtype=bool)
        keep[order[rank < limit]] = True
        return keep

    @staticmethod
    def _package(
        robot_ids: Sequence[int],
        payloads: Sequence[NavPayload | None],
        recv: np.ndarray,
        send: np.ndarray,
        measured_range: np.ndarray,
        bearing: np.ndarray,
    ) -> Delivery:
        # The deliveries come by receiver (dense: nonzero() is row-major; sparse: the pairs are
        # sorted by (i, j); every filter keeps the order), so each receiver's run is one tuple.
        receptions: dict[int, tuple[Reception, ...]] = {}
        recv_rows = recv.tolist()
        run: list[Reception] = []
        for k, (s, range_m, bearing_rad) in enumerate(
                zip(send.tolist(), measured_range.tolist(), bearing.tolist(), strict=True)):
            run.append(_new(Reception, (payloads[s], range_m, bearing_rad)))
            r = recv_rows[k]
            if k + 1 == len(recv_rows) or recv_rows[k + 1] != r:
                receptions[robot_ids[r]] = tuple(run)
                run = []
        return Delivery(receptions, robot_ids, send, recv)
