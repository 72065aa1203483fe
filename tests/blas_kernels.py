"""One OpenBLAS kernel family for every test process, whatever the CPU.

numpy's and scipy's OpenBLAS (DYNAMIC_ARCH builds) pick their kernels by the CPU at load
time (Haswell, SkylakeX, Zen, ...), and the kernels round differently in the last bits.
The closed loop with stick-slip friction and a clipped compensation amplifies such bits:
the pinned numbers of tests/test_regression.py moved by up to 2e-3 relative between an
Intel AVX-512 machine (SkylakeX kernels) and an AMD Zen 4 one (identical with
OPENBLAS_CORETYPE=SkylakeX). :func:`pin` forces the Haswell kernels (AVX2 + FMA: every
x86-64 server CPU since 2013, Intel and AMD) before numpy is imported; ``tests/conftest.py``
and ``make_regression.py`` call it, and :func:`core_names` reports what each library really
uses, which test_regression checks against the stored file.

numpy's own SIMD loops are picked by the CPU as well: on AVX-512 CPUs numpy dispatches
float64 exp, log, sin, cos, ... to AVX-512 implementations that round differently from the
AVX2/scalar ones. The file made on the earlier (AVX-512) machines was off by up to 5e-5
relative in the identified parameters on an AMD Zen 3 without AVX-512, with the same
packages and OpenBLAS kernels (2026-12-21); there, numba's code generation (pinned to
haswell or generic) and numpy's AVX2 loops (disabled) changed nothing, which leaves numpy's
AVX-512 loops (not checkable on that machine). :func:`pin` disables numpy's AVX-512
dispatch targets (numpy >= 2.4's names), and :func:`numpy_simd` reports the targets in use,
which test_regression also checks.
"""
from __future__ import annotations

import ctypes
import glob
import os
import platform

#: The kernel family the pinned numbers were made with.
CORETYPE = "Haswell"
#: numpy's dispatch targets above AVX2 (numpy >= 2.4 groups AVX-512 as X86_V4 and two
#: extensions of it), disabled so that AVX-512 CPUs run numpy's AVX2 loops.
NUMPY_DISABLED = "X86_V4 AVX512_ICL AVX512_SPR"


def _has_avx2_fma() -> bool:
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((line for line in f if line.startswith("flags")), "").split()
    except OSError:
        return False
    return "avx2" in flags and "fma" in flags


def pin() -> None:
    """Set OPENBLAS_CORETYPE (unless the environment already sets it) on x86-64 CPUs that
    can run the Haswell kernels. Call before numpy or scipy is first imported."""
    if platform.machine() in ("x86_64", "AMD64") and _has_avx2_fma():
        os.environ.setdefault("OPENBLAS_CORETYPE", CORETYPE)
        if _numpy_version() >= (2, 4):  # older numpy names its targets otherwise
            os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", NUMPY_DISABLED)


def _numpy_version() -> tuple[int, int]:
    """numpy's (major, minor) from its metadata, without importing it."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return tuple(int(x) for x in version("numpy").split(".")[:2])
    except (PackageNotFoundError, ValueError):
        return (0, 0)


def numpy_simd() -> list[str]:
    """numpy's dispatch targets (``numpy._core``'s ``__cpu_dispatch__``) enabled in this
    process, in numpy's order."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    return [t for t in __cpu_dispatch__ if __cpu_features__.get(t)]


def core_names() -> dict[str, str]:
    """{library: OpenBLAS core name in use} for numpy's and scipy's bundled OpenBLAS (the
    ones found; empty for other BLAS builds)."""
    import numpy
    import scipy

    out = {}
    for pkg in (numpy, scipy):
        libs = os.path.join(os.path.dirname(os.path.dirname(pkg.__file__)), f"{pkg.__name__}.libs")
        for path in sorted(glob.glob(os.path.join(libs, "lib*openblas*.so*"))):
            lib = ctypes.CDLL(path)
            for sym in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename"):
                fn = getattr(lib, sym, None)
                if fn is not None:
                    fn.restype = ctypes.c_char_p
                    out[pkg.__name__] = fn().decode()
                    break
    return out
