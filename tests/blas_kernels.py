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
"""
from __future__ import annotations

import ctypes
import glob
import os
import platform

#: The kernel family the pinned numbers were made with.
CORETYPE = "Haswell"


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
