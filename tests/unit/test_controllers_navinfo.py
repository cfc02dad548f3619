"""Navigation information rules (paper §II): cardinality, freshness, distance relay, ranking.

Expected values are worked out by hand from the rules in docs/algorithms.md.
"""

from __future__ import annotations

import math

import pytest

from swarm_nav.controllers.navinfo import (
    RelayEstimate,
    RelayStatus,
    cardinality_from_heard,
    comparably_fresh,
    effective_distance,
    lowest_cardinality,
    rank_senders,
)
from swarm_nav.core.types import (
    CARDINALITY_MAX,
    CARDINALITY_UNKNOWN,
    NavPayload,
    Reception,
    Role,
)

U = CARDINALITY_UNKNOWN


def rx(
    sender: int,
    role: Role = Role.F,
    freshness: int = 100,
    distance_m: float = 0.0,
    cardinality: int = 1,
    range_m: float = 0.2,
    bearing_rad: float = 0.0,
) -> Reception:
    if role == Role.T:
        cardinality, distance_m = 0, 0.0
    payload = NavPayload(sender, role, 0, True, cardinality, freshness, distance_m)
    return Reception(payload, range_m, bearing_rad)


# ---------------------------------------------------------------- cardinality from the heard set
@pytest.mark.parametrize(
    ("heard", "expected"),
    [
        pytest.param([], U, id="nothing-heard"),
        pytest.param([rx(1, Role.T)], 1, id="hears-T"),
        pytest.param([rx(1, Role.T), rx(2, cardinality=3)], 1, id="T-beats-any-F"),
        pytest.param([rx(2, cardinality=2), rx(3, cardinality=5)], 3, id="1+least-F"),
        pytest.param([rx(2, cardinality=4)], 5, id="single-F"),
        pytest.param([rx(2, cardinality=U)], U, id="only-unknown"),
        pytest.param([rx(2, cardinality=U), rx(3, cardinality=7)], 8, id="unknown-ignored"),
        pytest.param([rx(2, cardinality=CARDINALITY_MAX)], CARDINALITY_MAX, id="clamped-at-max"),
        pytest.param([rx(2, Role.D, cardinality=4), rx(3, cardinality=6)], 5, id="D-as-relay"),
    ],
)
def test_cardinality_from_heard(heard: list[Reception], expected: int) -> None:
    assert cardinality_from_heard(heard) == expected


@pytest.mark.parametrize(
    ("heard", "expected_sender"),
    [
        pytest.param([], None, id="nothing"),
        pytest.param([rx(3, cardinality=2), rx(1, Role.T, range_m=0.39)], 1, id="T-is-0"),
        pytest.param([rx(3, cardinality=2), rx(4, cardinality=1)], 4, id="lowest"),
        # equal cardinality: the nearer sender (the more reliable link)
        pytest.param([rx(3, cardinality=2, range_m=0.3), rx(4, cardinality=2, range_m=0.1)], 4,
                     id="tie-nearest"),
        pytest.param([rx(5, cardinality=2), rx(4, cardinality=2)], 4, id="tie-lowest-id"),
        pytest.param([rx(5, cardinality=U)], None, id="unknown-only"),
    ],
)
def test_lowest_cardinality(heard: list[Reception], expected_sender: int | None) -> None:
    best = lowest_cardinality(heard)
    assert (best.payload.sender_id if best else None) == expected_sender


# ----------------------------------------------------------------------- freshness comparison
@pytest.mark.parametrize(
    ("freshness", "reference", "window", "kept"),
    [
        (100, 100, 10, True),
        (105, 100, 10, True),  # fresher than the reference is always comparable
        (90, 100, 10, True),  # exactly `window` older: still comparable
        (89, 100, 10, False),  # one more: "comparatively lower freshness", ignored
        (100, 100, 0, True),
        (99, 100, 0, False),  # window 0: only the very freshest
        (0, 5, 10, True),
    ],
)
def test_comparably_fresh(freshness: int, reference: int, window: int, kept: bool) -> None:
    heard = [rx(1, freshness=freshness)]
    assert (comparably_fresh(heard, reference, window) == heard) is kept


def test_effective_distance_is_reported_plus_range() -> None:
    assert effective_distance(rx(1, distance_m=0.5, range_m=0.25)) == pytest.approx(0.75)
    assert effective_distance(rx(1, Role.T, range_m=0.3)) == pytest.approx(0.3)


# ------------------------------------------------------------------------------ distance relay
def estimate(window: int = 10, hold_s: float = 10.0) -> RelayEstimate:
    return RelayEstimate(window, hold_s)


def informed(
    freshness: int, distance_m: float, cardinality: int, window: int = 10
) -> RelayEstimate:
    est = estimate(window)
    # adopt a single message whose effective distance is exactly distance_m
    est.update([rx(9, freshness=freshness, distance_m=distance_m, cardinality=cardinality - 1,
                   range_m=0.0)], 0.1)
    assert (est.freshness, est.distance_m, est.cardinality) == (freshness, distance_m, cardinality)
    return est


@pytest.mark.parametrize(
    ("start", "heard", "expected"),
    [
        pytest.param(None, [rx(1, Role.T, freshness=5, range_m=0.3)], (5, 0.3, 1),
                     id="first-from-T"),
        pytest.param(
            None,
            [rx(2, freshness=7, distance_m=0.5, cardinality=2),
             rx(3, freshness=6, distance_m=0.1, cardinality=1)],
            # adopt freshness 7; both comparably fresh: d = min(0.5+0.2, 0.1+0.2); c = 1 + 1
            (7, 0.3, 2),
            id="least-distance-among-comparably-fresh",
        ),
        pytest.param(
            None,
            [rx(2, freshness=20, distance_m=0.5, cardinality=3),
             rx(3, freshness=9, distance_m=0.0, cardinality=1)],
            # 9 < 20 - 10: ignored for distance and cardinality
            (20, 0.7, 4),
            id="older-ignored-in-adoption",
        ),
        pytest.param(
            (50, 0.3, 2), [rx(2, freshness=51, distance_m=0.8, range_m=0.1, cardinality=3)],
            (51, 0.9, 4),
            id="fresher-replaces-even-if-longer",
        ),
        pytest.param(
            (50, 0.9, 4), [rx(2, freshness=45, distance_m=0.2, range_m=0.1, cardinality=1)],
            (50, 0.3, 2),
            id="holding-keeps-least-comparably-fresh",
        ),
        pytest.param(
            (50, 0.3, 2), [rx(2, freshness=45, distance_m=0.5, range_m=0.1, cardinality=3)],
            (50, 0.3, 2),
            id="holding-ignores-longer",
        ),
        pytest.param(
            (50, 0.9, 4), [rx(2, freshness=39, distance_m=0.0, range_m=0.1, cardinality=1)],
            (50, 0.9, 4),
            id="holding-ignores-stale",
        ),
        pytest.param((50, 0.9, 4), [], (50, 0.9, 4), id="nothing-new-retransmit"),
    ],
)
def test_relay_update(
    start: tuple[int, float, int] | None,
    heard: list[Reception],
    expected: tuple[int, float, int],
) -> None:
    est = estimate() if start is None else informed(*start)
    est.update(heard, 0.1)
    assert est.freshness == expected[0]
    assert est.distance_m == pytest.approx(expected[1])
    assert est.cardinality == expected[2]
    assert est.emitting


def test_relay_silent_until_heard() -> None:
    est = estimate()
    for _ in range(5):
        est.update([], 0.1)
        assert est.status == RelayStatus.UNINFORMED and not est.emitting
    assert est.cardinality == U and est.distance_m == math.inf


def test_relay_hold_expiry_then_only_fresher_is_adopted() -> None:
    # hold 0.3 s at dt 0.1: adopted at age 0, re-sent at ages 0.1 and 0.2, silent at age 0.3.
    est = estimate(hold_s=0.3)
    est.update([rx(1, Role.T, freshness=8)], 0.1)
    statuses = [est.status]
    for _ in range(4):
        est.update([], 0.1)
        statuses.append(est.status)
    assert statuses == [
        RelayStatus.FRESH, RelayStatus.HOLDING, RelayStatus.HOLDING,
        RelayStatus.EXPIRED, RelayStatus.EXPIRED,
    ]
    assert not est.emitting
    assert (est.freshness, est.distance_m, est.cardinality) == (8, math.inf, U)
    # The same (stale) freshness does not bring it back: freshness 8 is kept as a floor.
    est.update([rx(2, freshness=8, distance_m=0.1, cardinality=1)], 0.1)
    assert est.status == RelayStatus.EXPIRED
    est.update([rx(2, freshness=9, distance_m=0.1, cardinality=1, range_m=0.2)], 0.1)
    assert est.status == RelayStatus.FRESH
    assert (est.freshness, est.distance_m, est.cardinality) == (9, pytest.approx(0.3), 2)


def test_hold_clock_restarts_only_on_fresher_information() -> None:
    est = estimate(hold_s=0.3)
    est.update([rx(1, Role.T, freshness=8)], 0.1)
    # Comparably fresh, shorter, but not fresher: improves the distance, does not extend the hold.
    for _ in range(3):
        est.update([rx(2, freshness=8, distance_m=0.0, range_m=0.05)], 0.1)
    assert est.status == RelayStatus.EXPIRED


def _as_reception(est: RelayEstimate, sender: int) -> list[Reception]:
    if not est.emitting:
        return []
    return [rx(sender, freshness=est.freshness, distance_m=est.distance_m,
               cardinality=est.cardinality, range_m=0.1)]


def test_two_relays_cannot_keep_a_stale_message_alive() -> None:
    # A hears T once; then A and B hear only each other. With no expiry the message would
    # bounce between them forever; with the freshness floor both fall silent for good.
    a, b = estimate(hold_s=1.0), estimate(hold_s=1.0)
    a.update([rx(1, Role.T, freshness=3)], 0.1)
    for _ in range(200):
        from_a, from_b = _as_reception(a, 10), _as_reception(b, 11)
        a.update(from_b, 0.1)
        b.update(from_a, 0.1)
    assert not a.emitting and not b.emitting


# ------------------------------------------------------------------------------ D's ranking
A = rx(1, freshness=100, distance_m=0.5, cardinality=3, range_m=0.3)  # eff 0.8
B = rx(2, freshness=98, distance_m=0.2, cardinality=5, range_m=0.3)  # eff 0.5
C = rx(3, freshness=80, distance_m=0.0, cardinality=1, range_m=0.1)  # eff 0.1, but stale
T_FAR = rx(4, Role.T, freshness=101, range_m=0.39)  # eff 0.39, cardinality 0
F_NEAR = rx(5, freshness=101, distance_m=0.05, cardinality=1, range_m=0.3)  # eff 0.35
E1 = rx(7, freshness=100, distance_m=0.1, cardinality=2, range_m=0.2)
E2 = rx(6, freshness=100, distance_m=0.1, cardinality=2, range_m=0.2)


@pytest.mark.parametrize(
    ("heard", "window", "algorithm", "expected_order"),
    [
        # can: highest freshness (within the window) then least effective distance
        pytest.param([A, B, C], 10, "can", [2, 1], id="can-distance-within-window"),
        pytest.param([A, B, C], 0, "can", [1], id="can-strict-freshness"),
        pytest.param([A, B, C], 30, "can", [3, 2, 1], id="can-wide-window"),
        # cardinality: freshness, then least cardinality, then least distance
        pytest.param([A, B, C], 10, "cardinality", [1, 2], id="card-before-distance"),
        pytest.param([A, B, C], 30, "cardinality", [3, 1, 2], id="card-wide-window"),
        pytest.param([T_FAR, F_NEAR], 10, "cardinality", [4, 5], id="card-T-first"),
        pytest.param([T_FAR, F_NEAR], 10, "can", [5, 4], id="can-nearer-first"),
        pytest.param(
            [rx(1, freshness=100, distance_m=0.4, cardinality=2),
             rx(2, freshness=100, distance_m=0.2, cardinality=2)],
            10, "cardinality", [2, 1], id="card-tie-distance",
        ),
        pytest.param([E1, E2], 10, "can", [6, 7], id="exact-tie-lowest-id"),
        pytest.param([], 10, "can", [], id="nothing"),
    ],
)
def test_rank_senders(
    heard: list[Reception], window: int, algorithm: str, expected_order: list[int]
) -> None:
    freshest = max((r.payload.freshness for r in heard), default=0)
    fresh = comparably_fresh(heard, freshest, window)
    assert [r.payload.sender_id for r in rank_senders(fresh, algorithm)] == expected_order
