"""Elementwise exp, log1p, arctan2, cos and sin on float64 arrays with the C library's bits, on
any machine numpy runs on.

numpy picks the SIMD code of some float64 ufuncs at import, for the CPU it finds: numpy 2.4 on
an x86-64 CPU with AVX-512 computes np.exp, np.log1p and np.arctan2 with vectorised
approximations whose last bit differs from the C library's in 5 to 8 % of values (measured on
200,000 random arguments), and on a CPU with only AVX2 it calls the C library. The world
computed with them gave another trajectory for the same config and seed on each kind of machine
(bench/inprocess_identity.py's digest followed the CPU). These functions give what the C
library gives (math.exp, math.log1p, math.atan2, math.cos, math.sin, which call it) on every
machine: numpy's ufunc where, at import, it agrees with the math module on every one of a few
thousand test arguments (as on AVX2 CPUs: the fast path), else element by element through the
math module (a hundred nanoseconds or so an element).

`FAST` says which functions take numpy's path in this process. Only the functions the world
computes trajectories with are here; basic arithmetic and sqrt are correctly rounded in every
SIMD path and need nothing.

Complex products too: numpy's complex multiply on a CPU with FMA (its AVX2 and AVX-512 code)
computes ar br - ai bi as one fused multiply-add, fma(ar, br, -(ai bi)), rounded once where a
CPU without FMA rounds twice; a quarter of random products differ in the last bit. `mul`,
`mul_conj` and `dot` compute a product from its four real products, each a correctly rounded
numpy multiply, and their sums and differences: the same bits on every CPU. (A real times a
complex needs nothing: its terms with the zero imaginary part are exact zeros, so fused or not
each part is one rounded product.)
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

_F64 = np.float64


def _overflow_safe_exp(x: float) -> float:
    try:
        return math.exp(x)
    except OverflowError:
        return math.inf


def _domain_safe_log1p(x: float) -> float:
    if x > -1.0:
        return math.log1p(x)
    return -math.inf if x == -1.0 else math.nan  # what the C function returns


def _finite_only(fn: Callable[[float], float]) -> Callable[[float], float]:
    def safe(x: float) -> float:
        return fn(x) if math.isfinite(x) else math.nan  # C's cos and sin of +-inf, nan

    return safe


def _unary(fast: bool, ufunc: np.ufunc, fn: Callable[[float], float],
           safe: Callable[[float], float]) -> Callable[[np.ndarray], np.ndarray]:
    if fast:
        return ufunc

    def apply(x) -> np.ndarray:
        a = np.asarray(x, dtype=_F64)
        values = a.ravel().tolist()
        try:
            out = list(map(fn, values))
        except (OverflowError, ValueError):  # the math module raises where C returns inf, nan
            out = list(map(safe, values))
        return np.array(out, dtype=_F64).reshape(a.shape)

    return apply


def _binary(fast: bool) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    if fast:
        return np.arctan2

    def apply(y, x) -> np.ndarray:
        y, x = np.broadcast_arrays(np.asarray(y, dtype=_F64), np.asarray(x, dtype=_F64))
        out = list(map(math.atan2, y.ravel().tolist(), x.ravel().tolist()))
        return np.array(out, dtype=_F64).reshape(y.shape)

    return apply


def _agrees(ufunc: np.ufunc, fn: Callable[..., float], *args: np.ndarray) -> bool:
    """Whether numpy's ufunc gives the math module's bits on every test argument."""
    ours = ufunc(*args)
    theirs = np.array(list(map(fn, *(a.tolist() for a in args))), dtype=_F64)
    return ours.tobytes() == theirs.tobytes()


def _check() -> dict[str, bool]:
    # Arguments of the kinds the world passes (headings, a few ranges of exponents, uniforms
    # in [0, 1) negated, the parts of short offsets) and wider ones; SIMD approximations that
    # differ from the C library do so on a few per cent of arguments, so thousands find it.
    rng = np.random.default_rng(20261225)
    wide = rng.uniform(-30.0, 30.0, 2048)
    unit = rng.uniform(-1.0, 1.0, 2048)
    angles = rng.uniform(-4.0 * math.pi, 4.0 * math.pi, 2048)
    small = rng.uniform(-1e-3, 1e-3, 512)
    # and a few extremes (large arguments take other code paths in vectorised range reduction)
    exp_args = np.concatenate([wide, unit, small, [0.0, -0.0, 700.0, 709.7, -700.0, -745.0]])
    log1p_args = np.concatenate([-rng.uniform(0.0, 1.0, 2048), rng.uniform(0.0, 30.0, 1024),
                                 small, [0.0, -0.0, 1e300, -0.9999999999999999]])
    trig_args = np.concatenate([angles, unit, small, [0.0, -0.0, 1e6, -1e6, 1e22, 1e300]])
    y = np.concatenate([unit, rng.uniform(-10.0, 10.0, 1024), small, [0.0, -0.0, 0.0, -0.0]])
    x = np.concatenate([rng.uniform(-1.0, 1.0, 2048), rng.uniform(-10.0, 10.0, 1024),
                        small[::-1], [0.0, 0.0, -0.0, -0.0]])
    with np.errstate(all="ignore"):
        return {
            "exp": _agrees(np.exp, math.exp, exp_args),
            "log1p": _agrees(np.log1p, math.log1p, log1p_args),
            "arctan2": _agrees(np.arctan2, math.atan2, y, x),
            "cos": _agrees(np.cos, math.cos, trig_args),
            "sin": _agrees(np.sin, math.sin, trig_args),
        }


FAST: dict[str, bool] = _check()

exp = _unary(FAST["exp"], np.exp, math.exp, _overflow_safe_exp)
log1p = _unary(FAST["log1p"], np.log1p, math.log1p, _domain_safe_log1p)
cos = _unary(FAST["cos"], np.cos, math.cos, _finite_only(math.cos))
sin = _unary(FAST["sin"], np.sin, math.sin, _finite_only(math.sin))
arctan2 = _binary(FAST["arctan2"])


def cis(angle) -> np.ndarray:
    """cos(angle) + i sin(angle) (complex128): what np.exp(1j * angle) gives where numpy's
    complex exp calls the C library's cos and sin."""
    a = np.asarray(angle, dtype=_F64)
    out = np.empty(a.shape, dtype=np.complex128)
    out.real = cos(a)
    out.imag = sin(a)
    return out


def complex_of(real, imag) -> np.ndarray:
    """real + i imag (complex128) without a complex product (numpy's `x + 1j * y` computes one)."""
    re = np.asarray(real, dtype=_F64)
    out = np.empty(np.broadcast_shapes(re.shape, np.shape(imag)), dtype=np.complex128)
    out.real = re
    out.imag = imag
    return out


def mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a * b (complex128, broadcast), from the four real products: the same bits on every CPU."""
    ar, ai, br, bi = a.real, a.imag, b.real, b.imag
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.complex128)
    re, im = out.real, out.imag
    np.multiply(ar, br, out=re)
    np.subtract(re, ai * bi, out=re)
    np.multiply(ar, bi, out=im)
    np.add(im, ai * br, out=im)
    return out


def mul_conj(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The real and imaginary parts of a * conj(b) (float64, broadcast), from the four real
    products: a rotated by -arg(b) when b is a unit vector."""
    ar, ai, br, bi = a.real, a.imag, b.real, b.imag
    return ar * br + ai * bi, ai * br - ar * bi


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The real part of a * conj(b): the dot product of a and b as 2D vectors (float64)."""
    return a.real * b.real + a.imag * b.imag


def platform() -> dict[str, object]:
    """What decides the bits of the world's arithmetic on this machine, for a run's record: the
    architecture, numpy's version, the CPU features its SIMD code dispatches on, and which of
    the functions here take numpy's path (FAST)."""
    import platform as _platform

    try:  # numpy's CPU feature table (not public API; left out where it is missing)
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:  # pragma: no cover - another numpy layout
        features = {}
    return {
        "machine": _platform.machine(),
        "numpy": np.__version__,
        "cpu": sorted(name for name in ("AVX2", "FMA3", "AVX512F", "ASIMD", "SVE")
                      if features.get(name)),
        "numpy_agrees": sorted(name for name, fast in FAST.items() if fast),
    }
