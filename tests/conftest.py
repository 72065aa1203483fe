"""Fixtures shared by the test modules: the bundled robot, its rigid-body model, the default
plant profile. Session-scoped: each is built once (they are read-only in tests)."""
from __future__ import annotations

import os

import blas_kernels

# One worker per command unless a test asks for more (--workers N): the commands' default is the
# machine's CPUs, and in-process tests patch state that spawned workers would not see.
os.environ["BCFE_WORKERS"] = "1"
blas_kernels.pin()  # before numpy loads: the same OpenBLAS kernels on every CPU (tests/blas_kernels.py)

import fcntl  # noqa: E402

import pytest  # noqa: E402

from bcfe_tools.dynamics import RigidBody  # noqa: E402
from bcfe_tools.robot import load_robot  # noqa: E402


@pytest.fixture(scope="session")
def robot():
    """The bundled Indy7."""
    return load_robot("indy7")


@pytest.fixture(scope="session")
def rb(robot):
    """pinocchio model of the bundled Indy7."""
    return RigidBody(robot)


@pytest.fixture(scope="session")
def profile():
    """The default plant profile (ground truth: tests of the plant and of accuracy only)."""
    from bcfe_tools.plant import load_profile

    return load_profile("indy7_default")


@pytest.fixture()
def runs(tmp_path, monkeypatch):
    """A fresh runs root ($BCFE_RUNS) under tmp_path, and a wide terminal for readable messages."""
    monkeypatch.setenv("BCFE_RUNS", str(tmp_path / "runs"))
    monkeypatch.setenv("COLUMNS", "200")
    return tmp_path / "runs"


@pytest.fixture
def one_ray_instance(tmp_path_factory):
    """Held while a test starts a local Ray instance: the suite's worker processes
    (pytest-xdist) take turns, so two instances never start side by side on a small machine."""
    lock = tmp_path_factory.getbasetemp().parent / "bcfe-ray.lock"  # shared by the xdist workers
    with open(lock, "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        yield
        fcntl.flock(fh, fcntl.LOCK_UN)

