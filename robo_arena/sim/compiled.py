"""The switch between the compiled (numba) kernels and their numpy reference.

The per-car numeric work of the race step (rays over the culling table, tyre model, track
projection, opponent sensors) has two implementations: numpy, the reference, and numba
kernels compiled on first use (``@njit(cache=True)``: the machine code is cached next to the
module, so later processes load it instead of compiling). :func:`enabled` says which one
runs:

* the environment variable ``ROBO_ARENA_NUMBA=0`` forces numpy (``1``, or unset, asks for
  numba);
* where numba cannot be imported, numpy runs, and a warning says so once;
* :func:`use_compiled` switches for a block of code (the tests compare both paths with it).

The kernels are written to repeat the numpy path's arithmetic operation by operation, so both
give the same floats; ``tests/test_race_kernels.py`` checks them against each other. Where
numpy's own loops round differently from plain IEEE arithmetic (its complex multiply and
``matmul`` fuse a multiply and an add on FMA-capable CPUs; its complex ``abs`` is a scaled
formula, not libm's ``hypot``), probes at import time find out which rounding this numpy uses
and the kernels' helpers (:func:`complex_product`, :func:`two_term_product`,
:func:`complex_abs`) follow it. ``tanh`` (numpy's SIMD version is not libm's) is left to numpy.

numba's cache is keyed on the source file of each kernel (and the CPU): after editing this
module, delete the ``*.nbi``/``*.nbc`` files in ``__pycache__`` so that the kernels that inline
its helpers are compiled again.
"""

from __future__ import annotations

import contextlib
import math
import os
import warnings

import numpy as np

ENV_VAR = "ROBO_ARENA_NUMBA"

try:  # numba is a dependency, but a broken or missing install must not stop the package
    import numba as _numba
except Exception as error:  # pragma: no cover - depends on the install
    _numba = None
    _IMPORT_ERROR: Exception | None = error
else:
    _IMPORT_ERROR = None

AVAILABLE = _numba is not None
_state = {"enabled": None, "warned": False}


def _requested() -> bool:
    value = os.environ.get(ENV_VAR, "1").strip().lower()
    return value not in ("0", "false", "no", "off")


def enabled() -> bool:
    """Whether the compiled kernels run (decided on first call, see the module docstring)."""
    on = _state["enabled"]
    if on is None:
        on = _requested()
        if on and not AVAILABLE:
            if not _state["warned"]:
                warnings.warn(
                    f"robo_arena: numba could not be imported ({_IMPORT_ERROR}); the numpy kernels run instead "
                    f"(set {ENV_VAR}=0 to silence this)",
                    RuntimeWarning,
                    stacklevel=2,
                )
                _state["warned"] = True
            on = False
        _state["enabled"] = on
    return on


@contextlib.contextmanager
def use_compiled(on: bool):
    """Run the block with the compiled kernels on or off (off where numba is missing)."""
    before = _state["enabled"]
    _state["enabled"] = bool(on) and AVAILABLE
    try:
        yield
    finally:
        _state["enabled"] = before


def _numpy_fuses_complex_products() -> bool:
    """Whether numpy's complex multiply rounds ``re = a.re b.re - a.im b.im`` as one fused
    multiply-add (its SIMD loops on FMA-capable CPUs do) or as two products and a difference."""
    a = np.full(4, 1.0 + 2.0 ** -30 + (1.0 + 2.0 ** -29) * 1j)
    b = np.full(4, 1.0 - 2.0 ** -30 + (1.0 - 2.0 ** -31) * 1j)
    plain = a.real * b.real - a.imag * b.imag
    return bool((a * b).real[0] != plain[0])


def _numpy_fuses_two_term_products() -> bool:
    """Whether numpy's ``matmul`` of an (A, 2) matrix with stacked (2, S) blocks (the layout
    of the rays' side test) rounds ``l0 x + l1 y`` as ``fma(l1, y, l0 x)`` (BLAS kernels on
    FMA-capable CPUs do) rather than as two products and a sum."""
    lhs = np.array([[1.0 + 2.0 ** -30, 1.0 - 2.0 ** -30]] * 3)
    z = np.zeros((2, 8, 2))
    z[:, :, 0] = 1.0 + 2.0 ** -29
    z[:, :, 1] = -(1.0 - 2.0 ** -31)
    side = np.matmul(lhs, z.transpose(0, 2, 1))
    plain = lhs[0, 0] * z[0, 0, 0] + lhs[0, 1] * z[0, 0, 1]
    return bool(side[0, 0, 0] != plain)


def _numpy_scales_complex_abs() -> bool:
    """Whether numpy's ``np.abs`` of a contiguous complex array is its SIMD formula
    ``larger * sqrt(fma(smaller / larger, smaller / larger, 1))`` rather than libm's ``hypot``."""
    rng = np.random.default_rng(0)
    z = rng.normal(size=256) + 1j * rng.normal(size=256)
    larger = np.maximum(np.abs(z.real), np.abs(z.imag))
    smaller = np.minimum(np.abs(z.real), np.abs(z.imag))
    return bool((np.abs(z) != np.hypot(z.real, z.imag)).any()) and _fma_available_for_probe(larger, smaller, np.abs(z))


def _fma_available_for_probe(larger, smaller, numpy_abs) -> bool:
    """True where ``numpy_abs`` equals ``larger * sqrt(1 + ratio^2)`` rounded with a fused
    ``ratio * ratio + 1`` (checked exactly with fractions on a few entries)."""
    from fractions import Fraction

    for big, small, value in zip(larger[:64], smaller[:64], numpy_abs[:64]):
        ratio = float(small) / float(big)
        fused = float(Fraction(ratio) * Fraction(ratio) + 1)
        if math.sqrt(fused) * float(big) != float(value):
            return False
    return True


FUSED_COMPLEX_PRODUCTS = _numpy_fuses_complex_products()
SCALED_COMPLEX_ABS = _numpy_scales_complex_abs()
FUSED_TWO_TERM_PRODUCTS = _numpy_fuses_two_term_products()


def njit(function):
    """``numba.njit(cache=True)`` where numba is installed; the plain function otherwise (then
    never called: :func:`enabled` is False)."""
    if _numba is None:
        return function
    return _numba.njit(cache=True)(function)


if _numba is not None:
    from llvmlite import ir as _ir
    from numba import types as _types
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def fma(typingctx, x, y, z):
        """``x * y + z`` rounded once (LLVM's ``llvm.fma.f64``), in compiled code only."""
        signature = _types.float64(_types.float64, _types.float64, _types.float64)

        def codegen(context, builder, sig, args):
            double = _ir.DoubleType()
            function = builder.module.declare_intrinsic("llvm.fma", [double], _ir.FunctionType(double, [double] * 3))
            return builder.call(function, args)

        return signature, codegen

    if FUSED_COMPLEX_PRODUCTS:
        @_numba.njit(cache=True, inline="always")
        def complex_product(ar, ai, br, bi):
            """``(ar + i ai) * (br + i bi)`` as numpy's complex multiply rounds it: (re, im)."""
            return fma(ar, br, -(ai * bi)), fma(ar, bi, ai * br)
    else:
        @_numba.njit(cache=True, inline="always")
        def complex_product(ar, ai, br, bi):
            """``(ar + i ai) * (br + i bi)`` as numpy's complex multiply rounds it: (re, im)."""
            return ar * br - ai * bi, ar * bi + ai * br

    if FUSED_TWO_TERM_PRODUCTS:
        @_numba.njit(cache=True, inline="always")
        def two_term_product(l0, x, l1, y):
            """``l0 x + l1 y`` as numpy's ``matmul`` rounds it (see the probe above)."""
            return fma(l1, y, l0 * x)
    else:
        @_numba.njit(cache=True, inline="always")
        def two_term_product(l0, x, l1, y):
            """``l0 x + l1 y`` as numpy's ``matmul`` rounds it (see the probe above)."""
            return l0 * x + l1 * y

    @_numba.njit(cache=True, inline="always")
    def _scaled_abs(re, im):
        """numpy's SIMD complex absolute: ``larger * sqrt(fma(ratio, ratio, 1))``, ``ratio =
        smaller / larger`` (0 where ``larger`` is 0 or ``smaller`` infinite)."""
        re = abs(re)
        im = abs(im)
        if re != re or im != im:
            return np.inf if (re == np.inf or im == np.inf) else np.nan
        larger = max(re, im)
        smaller = min(re, im)
        ratio = 0.0 if (larger == 0.0 or smaller == np.inf) else smaller / larger
        return math.sqrt(fma(ratio, ratio, 1.0)) * larger

    if SCALED_COMPLEX_ABS:
        @_numba.njit(cache=True, inline="always")
        def complex_abs(re, im):
            """``abs(re + i im)`` as numpy's ``np.abs`` on a contiguous complex array rounds it."""
            return _scaled_abs(re, im)
    else:
        @_numba.njit(cache=True, inline="always")
        def complex_abs(re, im):
            """``abs(re + i im)`` as numpy's ``np.abs`` on a contiguous complex array rounds it."""
            return math.hypot(re, im)
else:  # pragma: no cover - without numba the kernels are never called
    def complex_product(ar, ai, br, bi):
        """Placeholder: the compiled kernels do not run without numba."""
        return ar * br - ai * bi, ar * bi + ai * br

    def two_term_product(l0, x, l1, y):
        """Placeholder: the compiled kernels do not run without numba."""
        return l0 * x + l1 * y

    def complex_abs(re, im):
        """Placeholder: the compiled kernels do not run without numba."""
        return math.hypot(re, im)
