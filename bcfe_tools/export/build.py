"""The system C compiler and the library's sources: find ``cc``, compile with strict flags.

The library must build warning-free under :data:`STRICT_FLAGS`. Its source switches off the
contraction of a*b + c into fused multiply-adds (GCC and clang pragmas), which is what lets the
C tick round exactly as the numba one.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from importlib import resources
from pathlib import Path

from bcfe_tools.errors import BcfeError

SOURCES = ("bcfe_controller.h", "bcfe_controller.c")
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-pedantic", "-O2", "-Werror")


class BuildError(BcfeError):
    """The C compiler is missing or refused the library."""


def source_dir() -> Path:
    """The folder of the packaged C sources."""
    return Path(str(resources.files("bcfe_tools.export") / "c"))


def find_compiler(kind: str = "c") -> str | None:
    """Path of the system C (``$CC``, cc, gcc, clang) or C++ (``$CXX``, c++, g++, clang++) compiler, or None."""
    env, names = (("CC", ("cc", "gcc", "clang")) if kind == "c" else ("CXX", ("c++", "g++", "clang++")))
    for name in ((os.environ[env],) if os.environ.get(env) else ()) + names:
        path = shutil.which(name)
        if path:
            return path
    return None


def compile_shared(out: Path, extra: tuple[str, ...] = (), sources: tuple[Path, ...] = ()) -> Path:
    """Compile the library (and ``sources``) into the shared object ``out`` with
    :data:`STRICT_FLAGS` → ``out``. BuildError with the compiler's message otherwise."""
    cc = find_compiler()
    if cc is None:
        raise BuildError("no C compiler found (set CC, or install cc/gcc/clang)")
    src = source_dir()
    cmd = [cc, *STRICT_FLAGS, "-fPIC", "-shared", *extra, "-I", str(src), str(src / "bcfe_controller.c"),
           *map(str, sources), "-o", str(out), "-lm"]
    run(cmd)
    return Path(out)


def run(cmd: list[str]) -> None:
    """Run a compiler command; BuildError with its output when it fails or warns under -Werror."""
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise BuildError(f"{' '.join(cmd)} failed:\n{res.stderr.strip() or res.stdout.strip()}")
