"""core/libm.py: the world's transcendental functions have the C library's bits on every CPU
numpy dispatches to, and so does the trajectory computed with them."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from swarm_nav.core import libm

ROOT = Path(__file__).resolve().parents[2]

# What the C library returns where the math module raises instead.
EDGES = [0.0, -0.0, 1e-300, -1e-300, 1.0, -1.0, 709.0, 710.0, 1e308, -1e308, -745.2, -746.0,
         math.inf, -math.inf, math.nan, -2.0, -0.9999999999999999]


def _math_c(fn, x: float) -> float:
    """The math module's function with C's answer where math raises (exp overflow; log1p at
    and below -1; cos and sin of an infinity)."""
    try:
        return fn(x)
    except OverflowError:
        return math.inf
    except ValueError:
        if fn is math.log1p:
            return -math.inf if x == -1.0 else math.nan
        return math.nan


def _bits(values) -> bytes:
    """The values' bytes, every NaN as one NaN (its sign and payload are no result)."""
    a = np.asarray(values, dtype=np.float64).copy()
    a[np.isnan(a)] = math.nan
    return a.tobytes()


def _arguments() -> np.ndarray:
    rng = np.random.default_rng(7)
    return np.concatenate([rng.uniform(-40.0, 40.0, 3000), rng.uniform(-1.0, 1.0, 3000),
                           -rng.uniform(0.0, 1.0, 3000), np.array(EDGES)])


@pytest.mark.parametrize("name", ["exp", "log1p", "cos", "sin"])
def test_both_paths_give_the_math_modules_bits(name: str) -> None:
    fn = getattr(math, name)
    x = _arguments()
    expected = _bits([_math_c(fn, v) for v in x.tolist()])
    with np.errstate(all="ignore"):
        chosen = getattr(libm, name)(x)
    assert _bits(chosen) == expected, f"libm.{name} ({'numpy' if libm.FAST[name] else 'math'})"
    safe = {"exp": libm._overflow_safe_exp, "log1p": libm._domain_safe_log1p}.get(
        name, libm._finite_only(fn))
    slow = libm._unary(False, getattr(np, name), fn, safe)
    assert _bits(slow(x)) == expected
    # shapes are kept, an empty array is an empty array
    grid = x[:12].reshape(3, 4)
    assert slow(grid).shape == (3, 4) and _bits(slow(grid)) == _bits(slow(x[:12]))
    assert slow(np.empty(0)).shape == (0,)


def test_arctan2_on_both_paths_gives_the_math_modules_bits() -> None:
    rng = np.random.default_rng(8)
    y = np.concatenate([rng.uniform(-10.0, 10.0, 4000), [0.0, -0.0, 0.0, -0.0, 1.0, math.inf,
                                                          -math.inf, math.nan]])
    x = np.concatenate([rng.uniform(-10.0, 10.0, 4000), [0.0, 0.0, -0.0, -0.0, math.inf,
                                                          math.inf, -1.0, 1.0]])
    expected = _bits([math.atan2(a, b) for a, b in zip(y.tolist(), x.tolist(), strict=True)])
    assert _bits(libm.arctan2(y, x)) == expected
    assert _bits(libm._binary(False)(y, x)) == expected
    assert libm._binary(False)(y[:6].reshape(2, 3), x[:6].reshape(2, 3)).shape == (2, 3)


def test_cis_is_cos_plus_i_sin() -> None:
    angles = np.random.default_rng(9).uniform(-10.0, 10.0, 2000)
    z = libm.cis(angles)
    assert z.dtype == np.complex128
    assert _bits(z.real) == _bits([math.cos(a) for a in angles.tolist()])
    assert _bits(z.imag) == _bits([math.sin(a) for a in angles.tolist()])


# A short trial of the e-puck noisy medium with noisy proximity sensors: bearings (arctan2),
# the board's range model (exp) and the noise's normals (log1p, cos, sin) are all computed.
TRIAL = """
import hashlib, sys
from swarm_nav.core import libm
from swarm_nav.experiment.config import load_experiment
from swarm_nav.experiment.inprocess import run_trial
from swarm_nav.experiment.sweep import trial_specs
experiment = load_experiment(sys.argv[1], ["populations=[8]", "algorithms=[cardinality]",
    "repeats=1", "arena.side_m=1.2", "proximity.noise_std_m=0.002", "runtime.backend=inprocess"])
spec = trial_specs(experiment)[0]
result = run_trial(spec.world, spec.controller, spec.roster, spec.seed, max_ticks=400)
fast = sorted(k for k, v in libm.FAST.items() if v)
print(hashlib.sha256(result.poses.tobytes()).hexdigest(), fast)
"""

# numpy's AVX-512 dispatch targets on x86-64: disabled, numpy takes its AVX2 (or older) code.
AVX512 = ("AVX512F AVX512CD AVX512_KNL AVX512_KNM AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL "
          "AVX512_SPR X86_V4")


def _trial_digest(extra_env: dict[str, str]) -> tuple[str, str]:
    """The poses' digest of TRIAL run in a new interpreter, and libm's fast functions there."""
    env = {k: v for k, v in os.environ.items() if k != "NPY_DISABLE_CPU_FEATURES"}
    done = subprocess.run(
        [sys.executable, "-c", TRIAL, str(ROOT / "config" / "decisive" / "epuck_irrb_2.53.yaml")],
        capture_output=True, text=True, timeout=300, cwd=ROOT, env={**env, **extra_env})
    assert done.returncode == 0, done.stderr
    digest, fast = done.stdout.split(maxsplit=1)
    return digest, fast


def test_a_trajectory_is_the_same_whether_numpy_uses_avx512_or_not() -> None:
    """The same config and seed in two interpreters, one with numpy's AVX-512 code disabled
    (NPY_DISABLE_CPU_FEATURES): the same poses, bit for bit. On a CPU with AVX-512 the two take
    different numpy code (the first run's libm falls back to the math module where numpy's
    SIMD differs); on one without, both take the same code and the test only shows that the
    variable changes nothing."""
    default, _ = _trial_digest({})
    without_avx512, _ = _trial_digest({"NPY_DISABLE_CPU_FEATURES": AVX512})
    assert default == without_avx512
