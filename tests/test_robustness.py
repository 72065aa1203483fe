"""The robustness knobs below `bcfe run --payload/--model-error`: an unmodelled payload at
the plant's TCP and a controller model with scaled link masses."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bcfe_tools.plant import Plant, Scene, load_profile

Q0 = np.array([0.0, -0.5, -1.5, 0.0, -1.1416, 0.0])


def test_payload_is_a_mass_at_the_tcp(robot, rb):
    """Scene(payload_kg=5): 5 kg more in the plant's model, centred on the TCP site; the
    gravity torque it adds equals Jᵀ (0, 0, 5 g) of the TCP Jacobian."""
    prof = load_profile("indy7_default")
    bare = Plant(robot, prof, ideal=True)
    loaded = Plant(robot, prof, ideal=True, scene=Scene(payload_kg=5.0))
    assert mujoco.mj_getTotalmass(loaded.model) == pytest.approx(mujoco.mj_getTotalmass(bare.model) + 5.0)
    g = []
    for p in (bare, loaded):
        p.data.qpos[:] = Q0
        p.data.qvel[:] = 0.0
        mujoco.mj_forward(p.model, p.data)
        g.append(p.data.qfrc_bias.copy())
    J = rb.tcp_jacobian(Q0)[:3]
    np.testing.assert_allclose(g[1] - g[0], J.T @ np.array([0, 0, 5.0 * 9.81]), atol=1e-6)


@pytest.mark.parametrize("factor", [0.8, 1.2])
def test_scaled_link_masses_scale_gravity_and_inertia(rb, factor):
    """with_link_masses_scaled(f): g(q) × f exactly; M(q) − armature × f; the original is untouched."""
    g0, M0 = rb.gravity(Q0), rb.mass_matrix(Q0)
    other = rb.with_link_masses_scaled(factor)
    np.testing.assert_allclose(other.gravity(Q0), factor * g0, rtol=1e-9, atol=1e-9)
    arm = np.diag(rb.model.armature)
    np.testing.assert_allclose(other.mass_matrix(Q0) - arm, factor * (M0 - arm), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(rb.gravity(Q0), g0)
