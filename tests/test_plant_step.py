"""The plant's one-call step (for closed-loop speed) computes what the Python-level
step computes: same numbers, whether mj_step is called from the kernel or from Python."""
from __future__ import annotations

import numpy as np

from bcfe_tools.plant import Plant
from bcfe_tools.plant import _kernels as kern
from bcfe_tools.scenarios import build_scenario
from bcfe_tools.scenarios.simulate import make_scene


def _measurements(plant, rb, q0, steps):
    m = plant.reset(q0)
    out = [m]
    for k in range(steps):
        tau = rb.gravity(plant.true_q) + 20.0 * np.sin(2 * np.pi * 2.0 * k * plant.dt) * np.array([1, 1, 1, .3, .3, .3])
        m = plant.step(tau)
        out.append(m)
    return out


def test_kernel_called_mj_step_equals_the_python_binding(robot, rb, profile):
    """On Exp2's plate scene with drive noise and 4 substeps per period, the fused step and the
    fallback (mujoco.mj_step from Python between the two kernels) give identical measurements."""
    assert kern.mj_step_address() != 0  # this installation takes the fused path
    sc = build_scenario("exp2", robot, duration=1.0)
    prof = profile.replace(substeps=4)
    fused = Plant(robot, prof, seed=3, scene=make_scene(sc, ideal=False), rate_hz=4000)
    python = Plant(robot, prof, seed=3, scene=make_scene(sc, ideal=False), rate_hz=4000)
    python._mj = None
    a, b = _measurements(fused, rb, sc.q0, 300), _measurements(python, rb, sc.q0, 300)
    for ma, mb in zip(a, b):
        assert ma.t == mb.t
        for x, y in zip(ma[1:], mb[1:]):
            assert np.array_equal(x, y)
    assert np.ptp([m.q for m in a], axis=0).max() > 1e-3  # it moved
