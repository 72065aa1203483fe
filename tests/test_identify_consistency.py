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
    the elbow's load (2 N m) alone stays below the target, so only its one sweep position
    (the unaveraged ripple) flags it."""
    import sys
    import tempfile
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    import synthlogs as S

    from bcfe_tools.identify.log import read_log
    from bcfe_tools.identify.pipeline import identify_log
    from bcfe_tools.identify.pose_bias import LOAD_BIAS_SHARE
    from bcfe_tools.robot import load_robot

    rob = load_robot(S.TWO_LINK)
    flagged, bias = {}, {}
    for moving in ("shoulder", "elbow"):
        path = Path(tempfile.mkdtemp()) / "log.csv"
        S.one_joint_moves(moving=moving).to_csv(path, index=False)
        ji = identify_log(read_log(path, rob), rob, joints=[moving]).joints[moving]
        flagged[moving] = [w for w in ji.warnings if "link-side load" in w]
        bias[moving] = ji.pose_bias
    assert len(flagged["shoulder"]) == 1 and "--load-coulomb" in flagged["shoulder"][0]
    assert bias["shoulder"].load_bias > LOAD_BIAS_SHARE
    assert bias["elbow"].load_bias < LOAD_BIAS_SHARE and bias["elbow"].one_position


def test_a_joint_swept_about_one_position_is_flagged_with_a_bias_that_covers_ripple_and_load():
    """The two-link arm's elbow swept about one position (load 0.3–3.4 N m) with a typical
    reducer ripple (3 % + 1.5 %, at its peak there) and load-dependent Coulomb term (2 % of
    |τ_L|) added to its friction: the fitted Fc moves by 4.1 % (LuGre) and 5.7 % (static, beyond
    the 5 % target), and identification.json's pose_bias flags Fc and Fs with a stated bias
    that covers both shifts; the same sweep without ripple and load gives the same flag (it
    reads no truth)."""
    import sys
    import tempfile
    from pathlib import Path

    import numpy as np

    sys.path.insert(0, str(Path(__file__).parent))
    import synthlogs as S

    from bcfe_tools.dynamics import RigidBody
    from bcfe_tools.identify.log import read_log
    from bcfe_tools.identify.outputs import identification_dict
    from bcfe_tools.identify.pipeline import identify_log
    from bcfe_tools.robot import load_robot

    rob = load_robot(S.TWO_LINK)
    frame = S.one_joint_moves(moving="elbow")
    k = rob.joint_index("elbow")
    t = frame["t"].to_numpy()
    q = np.column_stack([frame[f"q_{n}"] for n in rob.joint_names])
    dq = np.gradient(q, t, axis=0)
    load = np.abs(RigidBody(rob).inverse_dynamics_batch(q, dq, np.gradient(dq, t, axis=0))[:, k])  # [N m]
    qk = q[:, k]  # about -1.2 rad: the ripple's peak
    ripple = 0.03 * np.sin(qk + np.pi / 2 + 1.2) + 0.015 * np.sin(2 * qk + np.pi / 2 + 2.4)
    fits = {}
    for case in ("plain", "ripple+load"):
        if case == "ripple+load":
            frame["tau_elbow"] = frame["tau_elbow"] + np.sign(dq[:, k]) * (S.TRUTH["Fc"] * ripple + 0.02 * load)
        path = Path(tempfile.mkdtemp()) / "log.csv"
        frame.to_csv(path, index=False)
        log = read_log(path, rob)
        ident = identify_log(log, rob, joints=["elbow"])
        fits[case] = (ident.joints["elbow"], identification_dict(ident, 0, str(path), log=log)["joints"]["elbow"])
    (plain, _), (biased, doc) = fits["plain"], fits["ripple+load"]
    shift = {m: biased.fits[m].params["Fc"] / plain.fits[m].params["Fc"] - 1.0 for m in ("lugre", "static")}
    assert shift["lugre"] > 0.035 and shift["static"] > 0.05, shift
    assert doc["pose_bias"]["flagged"] and doc["pose_bias"]["parameters"] == ["Fc", "Fs"]
    assert doc["pose_bias"]["one_position"] and doc["pose_bias"]["bound"] >= max(shift.values())
    assert plain.pose_bias.flagged and plain.pose_bias.one_position
    assert any("biased by up to" in w for w in doc["warnings"])
