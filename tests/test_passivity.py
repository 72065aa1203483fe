"""Energy at the contact port (bcfe_tools/scenarios/passivity.py) on signals with a known answer."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_tools.plant.scene import Push
from bcfe_tools.scenarios.passivity import port_energy


def test_a_spring_contact_returns_what_it_took():
    """A tool pressing into a linear plate (F = k δ) and leaving it: E(t) falls to −½ k δ²
    (the robot's work on the plate) and comes back to 0; with the robot's kinetic energy at
    first contact above that, the margin is positive."""
    t = np.linspace(0.0, 2.0, 20001)
    depth = 1e-3 * np.clip(np.sin(np.pi * t), 0.0, None)   # [m] into the plate
    k = 1e5
    p = np.zeros((len(t), 3))
    p[:, 2] = -depth
    force = k * depth
    force[force < 1.0] = 0.0
    q = np.zeros((len(t), 1))
    dq = np.full((len(t), 1), 0.1)
    pe = port_energy(t, p, force, None, q, dq, lambda _q: np.array([[2.0]]))
    assert pe.port_energy_min_j == pytest.approx(-0.5 * k * 1e-6, rel=0.02)
    assert pe.port_energy_end_j == pytest.approx(0.0, abs=2e-3 * 0.5 * k * 1e-6)
    assert pe.stored_energy_j == pytest.approx(0.5 * 2.0 * 0.01)
    assert pe.passivity_margin_j == pytest.approx(pe.port_energy_min_j + 0.01)


def test_a_push_that_moves_the_tcp_puts_energy_in():
    """A constant 10 N push along +y while the TCP moves 5 mm along +y: E = +0.05 J."""
    t = np.linspace(0.0, 1.0, 1001)
    p = np.zeros((len(t), 3))
    p[:, 1] = 5e-3 * t
    push = Push(t_start=0.0, duration=2.0, force=np.array([0.0, 10.0, 0.0]), ramp=0.0)
    pe = port_energy(t, p, np.zeros(len(t)), push, np.zeros((len(t), 1)), np.zeros((len(t), 1)),
                     lambda _q: np.eye(1))
    assert pe.t0_s == pytest.approx(1e-3)   # the push starts after its t_start sample
    assert pe.port_energy_end_j == pytest.approx(0.05, rel=3e-3)
    assert pe.port_energy_min_j == pytest.approx(0.0, abs=1e-9)


def test_no_contact_no_numbers():
    t = np.linspace(0.0, 1.0, 11)
    pe = port_energy(t, np.zeros((11, 3)), np.zeros(11), None, np.zeros((11, 1)), np.zeros((11, 1)), np.eye)
    assert pe.t0_s is None and pe.passivity_margin_j is None
