"""Counter-based random streams (swarm_nav.core.streams): Philox4x32-10 against the published
known answers, scalar and array paths bit for bit, and draws that depend only on their key and
counter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm_nav.core import libm
from swarm_nav.core.streams import (
    RobotStreams,
    philox4x32,
    philox4x32_array,
    uniform_pair,
    uniform_pairs,
    world_streams,
)

M = 0xFFFFFFFF
# Random123's known-answer vectors for Philox4x32-10 (its tests/kat_vectors): counter, key,
# output.
KATS = [
    ((0, 0, 0, 0), (0, 0), (0x6627E8D5, 0xE169C58D, 0xBC57AC4C, 0x9B00DBD8)),
    ((M, M, M, M), (M, M), (0x408F276D, 0x41C83B0E, 0xA20BC7C6, 0x6D5451FD)),
    ((0x243F6A88, 0x85A308D3, 0x13198A2E, 0x03707344), (0xA4093822, 0x299F31D0),
     (0xD16CFE09, 0x94FDCCEB, 0x5001E420, 0x24126EA1)),
]


@pytest.mark.parametrize(("counter", "key", "expected"), KATS)
def test_philox_matches_the_known_answers(counter, key, expected) -> None:
    assert philox4x32(counter, key) == expected
    words = philox4x32_array(*(np.array([c]) for c in counter), key)
    assert tuple(int(w[0]) for w in words) == expected


def test_array_and_scalar_paths_give_the_same_doubles() -> None:
    rng = np.random.default_rng(1)
    counters = rng.integers(0, 2**32, size=(4, 300), dtype=np.uint64)
    key = (123456789, 987654321)
    a, b = uniform_pairs(*counters, key)
    for k in range(300):
        assert uniform_pair(tuple(int(c[k]) for c in counters), key) == (a[k], b[k])
    assert ((a >= 0) & (a < 1) & (b >= 0) & (b < 1)).all()


def test_robot_uniforms_are_uniform_and_independent_across_purposes() -> None:
    streams = RobotStreams(7, 3)
    n = 20000
    u = np.array([streams.uniform("walk_run", i) for i in range(n)])
    v = np.array([streams.uniform("walk_turn", i) for i in range(n)])
    sem = math.sqrt(1 / 12 / n)
    assert abs(u.mean() - 0.5) < 4 * sem and abs(v.mean() - 0.5) < 4 * sem
    assert u.var() == pytest.approx(1 / 12, rel=0.03)
    # counts in ten bins: chi-square with 9 dof stays below 27.9 with probability 0.999
    counts = np.bincount((u * 10).astype(int), minlength=10)
    assert ((counts - n / 10) ** 2 / (n / 10)).sum() < 27.9
    assert abs(np.corrcoef(u, v)[0, 1]) < 4 / math.sqrt(n)
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 4 / math.sqrt(n)


def test_a_draw_depends_on_its_key_and_index_only() -> None:
    a, b = RobotStreams(1, 5), RobotStreams(1, 5)
    for i in range(50):  # b draws a lot from other streams first; a does not
        b.uniform("avoid_tie", i)
        b.uniform("walk_run", 1000 + i)
    assert [a.uniform("walk_turn", i) for i in (0, 3, 99)] == [
        b.uniform("walk_turn", i) for i in (99, 3, 0)][::-1]
    values = {
        (seed, robot, purpose): RobotStreams(seed, robot).uniform(purpose, 4)
        for seed in (1, 2) for robot in (5, 6) for purpose in ("walk_run", "walk_turn")
    }
    assert len(set(values.values())) == len(values)  # every key its own stream


def test_world_normals_have_unit_spread_and_are_per_link_and_tick() -> None:
    streams = world_streams(4)
    recv = np.arange(1, 101, dtype=np.int64)
    send = np.zeros(100, dtype=np.int64)
    draws = [streams.link_draws(t, recv, send) for t in range(200)]
    additive, relative, bearing, loss = (np.concatenate([d[k] for d in draws]) for k in range(4))
    n = additive.size
    for normal in (additive, relative, bearing):
        assert abs(normal.mean()) < 4 / math.sqrt(n)
        assert normal.std() == pytest.approx(1.0, rel=0.03)
    assert abs(np.corrcoef(additive, relative)[0, 1]) < 4 / math.sqrt(n)
    assert abs(np.corrcoef(additive, bearing)[0, 1]) < 4 / math.sqrt(n)
    assert abs(loss.mean() - 0.5) < 4 * math.sqrt(1 / 12 / n)
    # link 7 <- 0 at tick 9 is the same drawn alone, among others, or in another order
    alone = streams.link_draws(9, np.array([7]), np.array([0]))
    among = draws[9]
    assert all(x[0] == y[6] for x, y in zip(alone, among, strict=True))
    order = np.arange(100)[::-1]
    shuffled = streams.link_draws(9, recv[order], send[order])
    assert all(np.array_equal(x[order], y) for x, y in zip(among, shuffled, strict=True))
    normals = streams.ray_normals(9, np.array([3, 8]), 8)
    assert normals.shape == (2, 8)
    assert np.array_equal(streams.ray_normals(9, np.array([8]), 8)[0], normals[1])


def test_draws_made_ahead_for_a_block_of_ticks_are_the_ones_of_each_tick() -> None:
    """The world makes its draws TICK_BLOCK ticks at a time (every pair of a small swarm, every
    ray): the values are those of the counters alone, whatever block they were made in."""
    rng = np.random.default_rng(8)
    ids = np.sort(rng.choice(500, 10, replace=False))
    blocked, direct = world_streams(11), world_streams(11)
    for tick in [*range(0, 40), 7, 1000, 3]:
        k = int(rng.integers(1, 40))
        receivers, senders = rng.choice(ids, k), rng.choice(ids, k)
        got = blocked.link_draws(tick, receivers, senders, ids)
        want = direct.link_draws(tick, receivers, senders)  # no ids: this tick's links only
        assert all(np.array_equal(g, w) for g, w in zip(got, want, strict=True)), tick
        a, b = uniform_pairs(tick, ids[:, None], np.arange(8)[None, :], 0,
                             blocked.proximity_key)
        expected = np.sqrt(-2.0 * libm.log1p(-a)) * libm.cos(b * (2.0 * math.pi))
        assert np.array_equal(blocked.ray_normals(tick, ids, 8), expected), tick
