"""Independent, reproducible random streams: one for the world, one per robot.

Every stream derives from the trial seed and a fixed tag, so a robot's randomness does not
depend on how many robots there are, on process start order or on machine load.
"""

from __future__ import annotations

import numpy as np

_WORLD_TAG = 0
_ROBOT_TAG = 1
_PLACEMENT_TAG = 2


def world_rng(trial_seed: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(trial_seed), _WORLD_TAG]))


def robot_rng(trial_seed: int, robot_id: int) -> np.random.Generator:
    return np.random.default_rng(
        np.random.SeedSequence([int(trial_seed), _ROBOT_TAG, int(robot_id)])
    )


def placement_rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), _PLACEMENT_TAG]))
