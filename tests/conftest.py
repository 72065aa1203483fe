"""Fixtures shared by the test modules: the bundled robot, its rigid-body model, the default
plant profile. Session-scoped: each is built once (they are read-only in tests)."""
from __future__ import annotations

import pytest

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.robot import load_robot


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
