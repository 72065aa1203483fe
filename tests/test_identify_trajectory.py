"""Trajectory mode on the bundled Indy7 plant: a short Fourier excitation of every joint,
identified with a model whose link masses and COMs are 20 % off (the long version with the
sweep comparison is benchmarks/bench_trajectory.py)."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from bcfe_tools.friction import lugre_steady_state, static_friction

sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def excitation(robot, profile):
    from bcfe_tools.identify.excitation import Excitation, run_excitation

    return run_excitation(robot, profile, Excitation(duration=12.0, period=6.0), seed=1)


def test_perturbed_model_gives_the_plant_friction(robot, profile, excitation):
    """With masses and COMs ±20 % off, every joint's static curve is within 15 % of the plant's
    nominal steady-state friction over the excited speeds (the plant's load-dependent Coulomb
    and ripple make up most of the difference), and the inertial correction is reported."""
    from bench_trajectory import perturbed_model

    from bcfe_tools.identify.trajectory import REVERSAL_SPEED, identify_trajectory

    joints, rep = identify_trajectory(excitation, robot, model=perturbed_model(robot, 0.2, 1))
    for name, ji in joints.items():
        tr = profile.joints[name]
        v = np.geomspace(REVERSAL_SPEED, float(np.percentile(np.abs(excitation.joints[name].dq), 99)), 50)
        want = lugre_steady_state(v, tr.Fc, tr.Fs, tr.vs, tr.sigma2)
        got = static_friction(v, **ji.static.params)
        assert np.max(np.abs(got - want) / want) < 0.15, name
        assert all(np.isfinite(list(ji.static.stderr.values())))
    assert rep.n_base < rep.n_standard and np.isfinite(rep.condition) and rep.condition < 1e4
    assert max(rep.correction_rms.values()) > 0.1  # the 20 % error in the prior is corrected
    assert rep.enforced and not rep.problems  # physically consistent inertial parameters (enforced)
