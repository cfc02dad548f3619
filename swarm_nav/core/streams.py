"""Counter-based random streams: every random number of a trial is a pure function of what it is
for and when, never of how many numbers were drawn before it.

The generator is Philox4x32-10 (Salmon, Moraes, Dror and Shaw, "Parallel random numbers: as
easy as 1, 2, 3", SC 2011; the Random123 library's known-answer vectors are in the tests): a
keyed bijection of a 128-bit counter. A stream is a key; its value at index i is the Philox
output of counter i. So a robot that makes an extra draw in one algorithm (a tie-break, a
beacon's wait) shifts nothing else, and two runs of the same robot that both end a walk run at
tick t draw the same turn there (docs/algorithms.md, "Random streams").

- Robot streams: key (trial seed, robot id, purpose), counter (index, 0, 0, 0), the index being
  the tick of the draw or the number of the event it serves (RobotStreams).
- World streams: key (trial seed, world purpose), counter (tick, and the ids the draw is for:
  a link's receiver and sender, a robot and ray), vectorised over a tick's draws
  (WorldStreams).

Keys come from numpy's SeedSequence (a hash of the entropy words), so keys of different
streams are unrelated. Scalar draws run the rounds in Python integers (a few microseconds);
arrays run them in numpy uint64, giving the same words.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from swarm_nav.core import libm

_MASK32 = 0xFFFFFFFF
_M0, _M1 = 0xD2511F53, 0xCD9E8D57  # Philox4x32 multipliers
_W0, _W1 = 0x9E3779B9, 0xBB67AE85  # Weyl key increments
ROUNDS = 10
# The key of each round, for a key (k0, k1): (k0 + r W0, k1 + r W1) mod 2^32.
_BUMPS = tuple(((r * _W0) & _MASK32, (r * _W1) & _MASK32) for r in range(ROUNDS))
_TWO_POW_M53 = 2.0**-53

# Entropy tags: which family a key belongs to.
_ROBOT_TAG = 11
_WORLD_TAG = 12
_PURPOSES = np.arange(3, dtype=np.uint64)[:, None]  # the medium's j: range, bearing, loss

Key = tuple[int, int]


def philox4x32(counter: tuple[int, int, int, int], key: Key) -> tuple[int, int, int, int]:
    """Philox4x32-10 of one 4-word counter under a 2-word key (32-bit words, as ints)."""
    c0, c1, c2, c3 = counter
    k0, k1 = key
    for b0, b1 in _BUMPS:
        p0 = _M0 * c0
        p1 = _M1 * c2
        c0, c1, c2, c3 = (
            (p1 >> 32) ^ c1 ^ ((k0 + b0) & _MASK32),
            p1 & _MASK32,
            (p0 >> 32) ^ c3 ^ ((k1 + b1) & _MASK32),
            p0 & _MASK32,
        )
    return c0, c1, c2, c3


_MULT = np.array([[_M0], [_M1]], dtype=np.uint64)
_LOW = np.uint64(_MASK32)
_HIGH = np.uint64(32)


@functools.lru_cache(maxsize=256)
def _round_keys(key: Key) -> tuple[np.ndarray, ...]:
    """The ten round keys of `key`, each a (2, 1) uint64 column (k0 + r W0, k1 + r W1)."""
    k0, k1 = key
    return tuple(np.array([[(k0 + b0) & _MASK32], [(k1 + b1) & _MASK32]], dtype=np.uint64)
                 for b0, b1 in _BUMPS)


def philox4x32_block(block: np.ndarray, key: Key) -> np.ndarray:
    """philox4x32 of every column of a (4, M) uint64 array of 32-bit words (row i: word i),
    in place; returns it. Words 0 and 2 are multiplied in one call, 1 and 3 mixed in another:
    the rounds cost a few numpy calls each, whatever M."""
    even, odd = block[0::2], block[1::2]
    for round_key in _round_keys(key):
        product = even * _MULT  # (c0 M0, c2 M1): a 32 x 32-bit product fits in 64 bits
        high = (product >> _HIGH)[::-1]  # (hi(c2 M1), hi(c0 M0))
        high ^= odd
        high ^= round_key
        product &= _LOW
        even[...] = high
        odd[...] = product[::-1]
    return block


def philox4x32_array(c0, c1, c2, c3, key: Key) -> tuple[np.ndarray, ...]:
    """philox4x32 of many counters at once: each word an array (or int) of 32-bit values,
    broadcast together; four uint64 arrays holding the 32-bit output words."""
    words = np.broadcast_arrays(*(np.asarray(c, dtype=np.uint64) for c in (c0, c1, c2, c3)))
    block = np.empty((4, words[0].size), dtype=np.uint64)
    for row, word in zip(block, words, strict=True):
        row[...] = word.ravel()
    philox4x32_block(block, key)
    shape = words[0].shape
    return tuple(row.reshape(shape) for row in block)


def _block_units(block: np.ndarray) -> np.ndarray:
    """(2, M) doubles in [0, 1) from a (4, M) block of output words: row 0 from words 0 and 1,
    row 1 from words 2 and 3 (_unit's rule)."""
    out = ((block[0::2] >> np.uint64(5)) * np.uint64(67108864)
           + (block[1::2] >> np.uint64(6))).astype(np.float64)
    out *= _TWO_POW_M53
    return out


def _unit(hi, lo):
    """A double in [0, 1) from two 32-bit words: 27 + 26 bits, numpy's and MT's 53-bit rule."""
    return ((hi >> 5) * 67108864 + (lo >> 6)) * _TWO_POW_M53


def uniform_pair(counter: tuple[int, int, int, int], key: Key) -> tuple[float, float]:
    """Two independent uniforms in [0, 1) from one counter."""
    w0, w1, w2, w3 = philox4x32(counter, key)
    return _unit(w0, w1), _unit(w2, w3)


def _units(hi: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """_unit of arrays of words: the same doubles, bit for bit (the sum is below 2^53, exact)."""
    out = ((hi >> np.uint64(5)) * np.uint64(67108864) + (lo >> np.uint64(6))).astype(np.float64)
    out *= _TWO_POW_M53
    return out


def uniform_pairs(c0, c1, c2, c3, key: Key) -> tuple[np.ndarray, np.ndarray]:
    """uniform_pair of many counters (arrays): the same doubles, bit for bit."""
    w0, w1, w2, w3 = philox4x32_array(c0, c1, c2, c3, key)
    return _units(w0, w1), _units(w2, w3)


def derive_key(*words: int) -> Key:
    """A Philox key from entropy words (SeedSequence: a hash, so nearby words give unrelated
    keys)."""
    state = np.random.SeedSequence([int(w) for w in words]).generate_state(2, np.uint32)
    return int(state[0]), int(state[1])


def purpose_code(purpose: str) -> int:
    """A purpose name as an entropy word (its UTF-8 bytes as an integer): stable across runs and
    versions, and a new purpose needs no table."""
    return int.from_bytes(purpose.encode(), "little")


class RobotStreams:
    """The random draws of one robot: one stream per purpose, keyed by (trial seed, robot id,
    purpose) and indexed by the tick of the draw or the number of the event it serves.

    The purposes in use: "walk_run" (the k-th end of a random-walk run, indexed by k),
    "walk_turn" (the turn that follows it, indexed by k), "avoid_tie" (the turn direction of an
    avoidance episode that starts on a perfect left-right tie, indexed by the tick) and
    "beacon_wait" (hoff_cardinality's wait before settling, index 0).
    """

    __slots__ = ("_keys", "robot_id", "trial_seed")

    def __init__(self, trial_seed: int, robot_id: int) -> None:
        self.trial_seed = int(trial_seed)
        self.robot_id = int(robot_id)
        self._keys: dict[str, Key] = {}

    def key(self, purpose: str) -> Key:
        key = self._keys.get(purpose)
        if key is None:
            key = derive_key(self.trial_seed, _ROBOT_TAG, self.robot_id, purpose_code(purpose))
            self._keys[purpose] = key
        return key

    def uniform(self, purpose: str, index: int) -> float:
        """The stream's value at `index` (>= 0): a uniform double in [0, 1)."""
        if not 0 <= index <= _MASK32:
            raise ValueError(f"stream index {index} is not in 0..2^32-1")
        return uniform_pair((index, 0, 0, 0), self.key(purpose))[0]


class WorldStreams:
    """The world's noise: one key per purpose (trial seed, "medium" or "proximity"), the tick and
    what the draw is for in the counter, so a link's or a ray's draws do not depend on which
    other links exist or which rays see something.

    medium: counter (tick, receiver id, sender id, j): j = 0 gives the two normals of the
    measured range (additive, relative), j = 1 the bearing's normal, j = 2 the loss uniform.
    proximity: counter (tick, robot id, ray index, 0), one normal per ray.
    """

    # Draws are made for this many ticks at once (their values do not depend on it: a counter
    # is a counter): a vectorised Philox call costs about a hundred numpy calls whatever its
    # size, and a small swarm's tick needs only a few hundred values.
    TICK_BLOCK = 16
    DENSE_LINKS_MAX = 32  # up to this many robots the medium's draws cover every pair

    __slots__ = ("_links", "_rays", "medium_key", "proximity_key", "trial_seed")

    def __init__(self, trial_seed: int) -> None:
        self.trial_seed = int(trial_seed)
        self.medium_key = derive_key(self.trial_seed, _WORLD_TAG, purpose_code("medium"))
        self.proximity_key = derive_key(self.trial_seed, _WORLD_TAG, purpose_code("proximity"))
        self._links: tuple | None = None  # (first tick, ids, (additive, relative, bearing, loss))
        self._rays: tuple | None = None  # (first tick, ids, rays, normals)

    @staticmethod
    def _link_values(block: np.ndarray, count: int) -> tuple[np.ndarray, ...]:
        """(additive, relative, bearing, loss) from the output words of `count` links' three
        counters j = 0, 1, 2 (in that order)."""
        a, b = _block_units(block)
        radius = np.sqrt(-2.0 * libm.log1p(-a[:2 * count]))
        angle = b[:2 * count] * (2.0 * math.pi)
        cos = radius * libm.cos(angle)
        return cos[:count], radius[:count] * libm.sin(angle[:count]), cos[count:], a[2 * count:]

    def link_draws(self, tick: int, receivers: np.ndarray, senders: np.ndarray,
                   robot_ids: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(additive range normal, relative range normal, bearing normal, loss uniform) of each
        delivery receivers[k] <- senders[k] (robot ids) at `tick`. With `robot_ids` (every id
        of the trial, ascending) and at most DENSE_LINKS_MAX of them, the draws of every pair
        for TICK_BLOCK ticks are made at once and kept; the values are the same either way."""
        if robot_ids is not None and len(robot_ids) <= self.DENSE_LINKS_MAX:
            first, ids, values = self._link_block(tick, robot_ids)
            rows_r = np.searchsorted(ids, receivers)
            rows_s = np.searchsorted(ids, senders)
            k = tick - first
            return tuple(v[k, rows_r, rows_s] for v in values)  # type: ignore[return-value]
        count = receivers.size
        block = np.empty((4, 3, count), dtype=np.uint64)
        block[0] = tick
        block[1] = receivers
        block[2] = senders
        block[3] = _PURPOSES
        return self._link_values(  # type: ignore[return-value]
            philox4x32_block(block.reshape(4, 3 * count), self.medium_key), count)

    def _link_block(self, tick: int, robot_ids: np.ndarray) -> tuple:
        cached = self._links
        if (cached is not None and cached[0] <= tick < cached[0] + self.TICK_BLOCK
                and np.array_equal(cached[1], robot_ids)):
            return cached
        first = tick - tick % self.TICK_BLOCK
        ids = np.array(robot_ids, dtype=np.int64)
        n, t = ids.size, self.TICK_BLOCK
        # Columns ordered (j, tick, receiver, sender), so that j's runs are contiguous.
        block = np.empty((4, 3, t, n, n), dtype=np.uint64)
        block[0] = np.arange(first, first + t, dtype=np.uint64)[None, :, None, None]
        block[1] = ids[None, None, :, None]
        block[2] = ids[None, None, None, :]
        block[3] = _PURPOSES[:, :, None, None]
        count = t * n * n
        values = self._link_values(
            philox4x32_block(block.reshape(4, 3 * count), self.medium_key), count)
        self._links = (first, ids, tuple(v.reshape(t, n, n) for v in values))
        return self._links

    def ray_normals(self, tick: int, robot_ids: np.ndarray, rays: int) -> np.ndarray:
        """(N, rays) standard normals: robot_ids[i]'s ray k at `tick` (made TICK_BLOCK ticks at
        a time and kept)."""
        cached = self._rays
        if not (cached is not None and cached[0] <= tick < cached[0] + self.TICK_BLOCK
                and cached[2] == rays and np.array_equal(cached[1], robot_ids)):
            first = tick - tick % self.TICK_BLOCK
            ids = np.array(robot_ids, dtype=np.int64)
            t = self.TICK_BLOCK
            block = np.empty((4, t, ids.size, rays), dtype=np.uint64)
            block[0] = np.arange(first, first + t, dtype=np.uint64)[:, None, None]
            block[1] = ids[None, :, None]
            block[2] = np.arange(rays)[None, None, :]
            block[3] = 0
            block = philox4x32_block(block.reshape(4, -1), self.proximity_key)
            a, b = _block_units(block)
            normal = np.sqrt(-2.0 * libm.log1p(-a)) * libm.cos(b * (2.0 * math.pi))
            cached = self._rays = (first, ids, rays, normal.reshape(t, ids.size, rays))
        return cached[3][tick - cached[0]]


def robot_streams(trial_seed: int, robot_id: int) -> RobotStreams:
    return RobotStreams(trial_seed, robot_id)


def world_streams(trial_seed: int) -> WorldStreams:
    return WorldStreams(trial_seed)
