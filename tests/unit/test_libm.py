"""core/libm.py: the world's transcendental functions have the C library's bits on every CPU
numpy dispatches to, its complex products are the same rounded real arithmetic on every CPU,
and so the trajectory computed with them is the same bits on each."""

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


def _complex_arguments(count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    z = rng.standard_normal(count) + 1j * rng.standard_normal(count)
    # Unit vectors (headings), exact zeros of either sign and huge and tiny parts.
    z[:8] = [1.0, -1.0, 1j, -1j, complex(0.0, -0.0), complex(-0.0, 0.0), 1e300 + 1e-300j,
             1e-300 - 1e300j]
    return z


def test_complex_products_are_their_real_arithmetic_rounded_step_by_step() -> None:
    """mul, mul_conj and dot give what Python's float arithmetic gives for the textbook
    formulas (each product and sum rounded on its own, never fused), element for element."""
    a, b = _complex_arguments(5000, 9), _complex_arguments(5000, 10)[::-1].copy()
    pairs = list(zip(a.tolist(), b.tolist(), strict=True))
    with np.errstate(all="ignore"):
        product = libm.mul(a, b)
        ahead, left = libm.mul_conj(a, b)
        dot = libm.dot(a, b)
    assert product.dtype == np.complex128
    assert _bits(product.real) == _bits([p.real * q.real - p.imag * q.imag for p, q in pairs])
    assert _bits(product.imag) == _bits([p.real * q.imag + p.imag * q.real for p, q in pairs])
    assert _bits(ahead) == _bits([p.real * q.real + p.imag * q.imag for p, q in pairs])
    assert _bits(left) == _bits([p.imag * q.real - p.real * q.imag for p, q in pairs])
    assert _bits(dot) == _bits(ahead)
    # They broadcast as numpy's operators do: (N, 1) against (1, K).
    grid = libm.mul(a[:6, None], b[None, :4])
    assert grid.shape == (6, 4) and _bits(grid.real[2]) == _bits(libm.mul(a[2:3], b[:4]).real)
    parts = libm.mul_conj(a[:6, None], b[None, :4])
    assert parts[0].shape == parts[1].shape == (6, 4)


def test_complex_of_is_exact() -> None:
    x, y = np.array([1.5, -0.0, 0.0, 3.0]), np.array([-0.0, 2.0, -0.0, 1e-320])
    z = libm.complex_of(x, y)
    assert z.dtype == np.complex128
    assert _bits(z.real) == _bits(x) and _bits(z.imag) == _bits(y)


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


# And its AVX2 ones (x86-64-v3, with FMA): what is left is numpy's baseline, the SIMD of every
# x86-64 CPU numpy 2 runs on (SSE up to 4.2), whose complex products are not fused.
AVX2 = f"{AVX512} AVX2 FMA3 X86_V3"


@pytest.mark.parametrize("disabled", [AVX512, AVX2], ids=["avx512-off", "avx2-fma-off"])
def test_a_trajectory_is_the_same_whatever_simd_numpy_uses(disabled: str) -> None:
    """The same config and seed in two interpreters, one with some of numpy's SIMD code
    disabled (NPY_DISABLE_CPU_FEATURES): the same poses, bit for bit. On a CPU with AVX-512
    the AVX-512 case takes other numpy code for exp, log1p and arctan2 (libm falls back to the
    math module where numpy's differs); on one with AVX2 and FMA the second case takes complex
    products without fused multiply-adds (libm's products are unfused everywhere). On a CPU
    without those features both interpreters take the same code and the test only shows that
    the variable changes nothing."""
    default, _ = _trial_digest({})
    other, _ = _trial_digest({"NPY_DISABLE_CPU_FEATURES": disabled})
    assert default == other
