"""Physical consistency of trajectory mode's inertial parameters is enforced (log-Cholesky
parametrisation, regularised toward the prior), not only checked."""
from __future__ import annotations

import numpy as np

from bcfe_tools.identify import regressor as reg


def _setup():
    from bcfe_tools.robot import load_robot

    model = load_robot("indy7").pinocchio_model()
    n = model.nq
    rng = np.random.default_rng(0)
    q, dq, ddq = (rng.uniform(-1.5, 1.5, (30, n)) for _ in range(3))
    Y = reg.regressor_rows(model, q, dq, ddq, list(range(n)))
    base = reg.base_parameters(Y)
    phi0 = reg.standard_parameters(model)
    YB = Y[:, base.base]
    return n, phi0, base.full_map(phi0.size), YB


def test_consistent_base_parameters_are_kept_and_inconsistent_ones_projected():
    n, phi0, G, YB = _setup()
    H, wsum = YB.T @ YB, float(YB.shape[0])
    # base parameters of consistent standard parameters (other masses): reproduced, consistent
    phi1 = phi0.copy()
    phi1[0::10][:n] *= 1.1
    beta1 = G @ phi1
    fit = reg.consistent_parameters(phi0, G, beta1, H, wsum, n)
    assert not reg.physical_consistency(fit.phi, n)
    assert fit.cost_data < 1e-8 and np.allclose(G @ fit.phi, beta1, rtol=1e-3, atol=1e-4)
    # base parameters whose nearest completion has a negative link mass: projected onto the
    # consistent set, at a small cost in residual
    bad = phi0.copy()
    bad[40] = -2.0  # link 5's mass
    beta2 = G @ bad
    assert reg.physical_consistency(reg.consistent_completion(phi0, G, beta2, reg.parameter_scale(phi0, n)), n)
    fit2 = reg.consistent_parameters(phi0, G, beta2, H, wsum, n)
    assert not reg.physical_consistency(fit2.phi, n) and fit2.phi[40] > 0
    assert 0 < fit2.cost_data < np.mean((YB @ (beta2 - G @ phi0)) ** 2)


def test_a_joint_swept_under_gravity_load_is_flagged():
    """The two-link arm's shoulder swept with the elbow held (mean link-side load 13 N m, 11×
    its Coulomb level): its warnings say a typical load-dependent Coulomb term would bias Fc;
    the elbow (load 2 N m) is not flagged."""
    import sys
    import tempfile
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    import synthlogs as S

    from bcfe_tools.identify.log import read_log
    from bcfe_tools.identify.pipeline import identify_log
    from bcfe_tools.robot import load_robot

    rob = load_robot(S.TWO_LINK)
    flagged = {}
    for moving in ("shoulder", "elbow"):
        path = Path(tempfile.mkdtemp()) / "log.csv"
        S.one_joint_moves(moving=moving).to_csv(path, index=False)
        ji = identify_log(read_log(path, rob), rob, joints=[moving]).joints[moving]
        flagged[moving] = [w for w in ji.warnings if "link-side load" in w]
    assert len(flagged["shoulder"]) == 1 and "--load-coulomb" in flagged["shoulder"][0]
    assert flagged["elbow"] == []
