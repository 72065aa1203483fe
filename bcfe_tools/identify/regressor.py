"""The joint-torque regressor and its base parameters (trajectory mode, docs/identify.md).

Rigid-body torque is linear in the standard inertial parameters (Atkeson et al. 1986):

    τ = M(q) q̈ + C(q, q̇) q̇ + g(q) = Y(q, q̇, q̈) φ,     φ = [φ_1 … φ_n, Ia_1 … Ia_n]

with φ_i = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz] of link i (inertia
about the joint frame's origin, pinocchio's ``toDynamicParameters``), Y from
``pin.computeJointTorqueRegressor`` and one armature (rotor inertia) column Ia_i q̈_i per
joint. Not every combination of φ affects τ: the *base parameters* β = φ_B + K φ_D are the
identifiable combinations, found as FIGAROH does by QR with column pivoting of the stacked
regressor and a rank tolerance (Gautier 1990): Y_D = Y_B K, so Y φ = Y_B β.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg

ZERO_COL = 1e-9  # a column with a norm below this × the largest is zero (rounding only)
RANK_TOL = 1e-6  # |R_ii| below this × max |R_ii| (columns scaled to unit norm): dependent


def standard_parameters(model) -> np.ndarray:
    """φ (10 n + n,): every link's 10 inertial parameters, then the n armatures [SI]."""
    links = [model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)]
    return np.concatenate(links + [np.asarray(model.armature, float)])


def regressor_rows(model, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, rows: list[int]) -> np.ndarray:
    """Stacked regressor of the joints ``rows`` at every sample: shape (T·len(rows), 11 n);
    sample k's rows are k·len(rows) … in the order of ``rows``."""
    data = model.createData()
    T, n = q.shape
    out = np.zeros((T, len(rows), 11 * n))
    for k in range(T):
        Y = np.reshape(pin.computeJointTorqueRegressor(model, data, q[k], dq[k], ddq[k]), (n, 10 * n))  # 1-D for n = 1
        out[k, :, : 10 * n] = Y[rows]
        out[k, np.arange(len(rows)), 10 * n + np.asarray(rows)] = ddq[k, rows]
    return out.reshape(T * len(rows), 11 * n)


@dataclass(frozen=True)
class BaseParameters:
    """The base-parameter reduction of a regressor.

    Attributes:
        base: indices of the independent columns (B), r = len(base);
        dependent: indices of the others (D); K: (r, |D|) with Y_D = Y_B K;
        scale: the column norms used for the rank decision.
    """

    base: np.ndarray
    dependent: np.ndarray
    K: np.ndarray
    scale: np.ndarray

    def reduce(self, phi: np.ndarray) -> np.ndarray:
        """β = φ_B + K φ_D for standard parameters φ."""
        return phi[self.base] + self.K @ phi[self.dependent]

    def full_map(self, n_cols: int) -> np.ndarray:
        """The (r, n_cols) matrix G with β = G φ."""
        G = np.zeros((self.base.size, n_cols))
        G[np.arange(self.base.size), self.base] = 1.0
        G[:, self.dependent] = self.K
        return G


def base_parameters(Y: np.ndarray, tol: float = RANK_TOL) -> BaseParameters:
    """QR with column pivoting of ``Y`` (columns scaled to unit norm; zero columns — norm
    below ``ZERO_COL`` × the largest — are dependent with K = 0): rank r where
    |R_ii| > tol · |R_00|."""
    scale = np.linalg.norm(Y, axis=0)
    nz = np.flatnonzero(scale > ZERO_COL * scale.max())  # rounding-level columns are zero
    Ys = Y[:, nz] / scale[nz]
    _, R, P = scipy.linalg.qr(Ys, mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    r = int(np.sum(d > tol * d[0]))
    base = nz[P[:r]]
    dep_nz = nz[P[r:]]
    # Y_D = Y_B K in scaled form: R11 K_s = R12, then undo the scaling
    Ks = scipy.linalg.solve_triangular(R[:r, :r], R[:r, r:]) if r < nz.size else np.zeros((r, 0))
    K = Ks * scale[dep_nz][None, :] / scale[base][:, None]
    zero = np.setdiff1d(np.arange(Y.shape[1]), nz)
    dependent = np.concatenate([dep_nz, zero]).astype(int)
    K = np.concatenate([K, np.zeros((r, zero.size))], axis=1)
    return BaseParameters(base.astype(int), dependent, K, scale)


def parameter_scale(phi0: np.ndarray, n: int) -> np.ndarray:
    """A scale per standard parameter: |φ0| with a floor per kind (0.1 kg, 0.01 kg m,
    1e-3 kg m² for links; 1e-3 kg m² for armatures), so changes are compared relatively."""
    floor = np.tile([0.1, 0.01, 0.01, 0.01, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3], n)
    floor = np.concatenate([floor, np.full(phi0.size - 10 * n, 1e-3)])
    return np.maximum(np.abs(phi0), floor)


def consistent_completion(phi0: np.ndarray, G: np.ndarray, beta: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """The standard parameters nearest to the prior ``phi0`` (least change relative to
    ``scale``, :func:`parameter_scale`) whose base parameters are ``beta``:
    φ = φ0 + S² Gᵀ (G S² Gᵀ)⁻¹ (β − G φ0), S = diag(scale)."""
    S2 = np.ones_like(phi0) if scale is None else scale ** 2
    GS = G * S2[None, :]
    return phi0 + GS.T @ np.linalg.solve(GS @ G.T, beta - G @ phi0)


def physical_consistency(phi: np.ndarray, n: int) -> list[str]:
    """Problems of standard parameters ``phi`` (empty: physically consistent): per link, a
    positive mass and a positive-definite pseudo-inertia [[½ tr(I) 1 − I, h], [hᵀ, m]]
    (Wensing et al. 2017, which holds the triangle inequalities); armatures ≥ 0."""
    out = []
    for i in range(n):
        m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = phi[10 * i: 10 * i + 10]
        I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        h = np.array([hx, hy, hz])
        S = 0.5 * np.trace(I) * np.eye(3) - I
        J = np.block([[S, h[:, None]], [h[None, :], np.array([[m]])]])
        if m <= 0:
            out.append(f"link {i + 1}: mass {m:.3g} kg ≤ 0")
        elif np.min(np.linalg.eigvalsh(J)) < -1e-9 * max(m, 1.0):
            out.append(f"link {i + 1}: pseudo-inertia not positive definite (inertia violates the triangle "
                       f"inequality or the COM lies outside the inertia ellipsoid)")
    arm = phi[10 * n:]
    for i in np.flatnonzero(arm < 0):
        out.append(f"joint {i + 1}: armature {arm[i]:.3g} kg m² < 0")
    return out


#: ρ [N m] of :func:`consistent_parameters`: a change of every standard parameter by its own
#: scale (100 %) costs as much as this RMS increase of the weighted torque residual
PRIOR_RHO = 0.01
CONSISTENCY_MAX_ITER = 3000  # IPOPT iterations of the consistency fit
PD_MARGIN = 1e-6  # pseudo-inertias kept ⪰ this × their prior's largest eigenvalue × I


def _pseudo_inertia(p):
    """Pseudo-inertia J = [[½ tr(I) 1 − I, h], [hᵀ, m]] (4, 4) of one link's 10 parameters
    (numpy)."""
    m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = p
    I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    S = 0.5 * np.trace(I) * np.eye(3) - I
    return np.block([[S, np.array([[hx], [hy], [hz]])], [np.array([[hx, hy, hz, m]])]])


def _log_cholesky_start(p) -> np.ndarray:
    """θ (10,) with U(θ) U(θ)ᵀ = J(p), U upper triangular with diagonal exp(θ_0..3) (J made
    positive definite first where the prior is not)."""
    J = _pseudo_inertia(p)
    w, V = np.linalg.eigh(J)
    floor = max(PD_MARGIN * max(w.max(), 1e-6), 1e-9)
    J = (V * np.maximum(w, floor)) @ V.T
    P = np.eye(4)[::-1]
    U = P @ np.linalg.cholesky(P @ J @ P) @ P
    return np.array([np.log(U[0, 0]), np.log(U[1, 1]), np.log(U[2, 2]), np.log(U[3, 3]),
                     U[0, 1], U[0, 2], U[0, 3], U[1, 2], U[1, 3], U[2, 3]])


def _link_from_theta(t):
    """The 10 standard parameters of a link from its log-Cholesky θ (casadi): J = U Uᵀ,
    m = J33, h = J[:3, 3], I = tr(Σ) 1 − Σ with Σ = J[:3, :3] (Rucker and Wensing 2022)."""
    import casadi as ca

    U = ca.SX.zeros(4, 4)
    for i in range(4):
        U[i, i] = ca.exp(t[i])
    U[0, 1], U[0, 2], U[0, 3], U[1, 2], U[1, 3], U[2, 3] = t[4], t[5], t[6], t[7], t[8], t[9]
    J = U @ U.T
    S = J[:3, :3]
    tr = S[0, 0] + S[1, 1] + S[2, 2]
    return ca.vertcat(J[3, 3], J[0, 3], J[1, 3], J[2, 3], tr - S[0, 0], -S[0, 1], tr - S[1, 1], -S[0, 2],
                      -S[1, 2], tr - S[2, 2])


@dataclass(frozen=True)
class ConsistentFit:
    """Physically consistent standard parameters near the identified base parameters.

    Attributes: phi: standard parameters (consistent by construction); beta: their base
    parameters G φ; cost_data: (Gφ − β)ᵀ H (Gφ − β) / Σw [N m²], the increase of the weighted
    mean-square torque residual over the unconstrained β; cost_prior: ρ² mean(((φ − φ0)/s)²)
    [N m²]; status: IPOPT's return status.
    """

    phi: np.ndarray
    beta: np.ndarray
    cost_data: float
    cost_prior: float
    status: str


def consistent_parameters(phi0: np.ndarray, G: np.ndarray, beta: np.ndarray, H: np.ndarray, wsum: float,
                          n: int, scale: np.ndarray | None = None, rho: float = PRIOR_RHO,
                          start: np.ndarray | None = None) -> ConsistentFit:
    """The physically consistent standard parameters whose base parameters fit the data best,
    regularised toward the prior ``phi0`` (the model's, e.g. the URDF's):

        min_θ  (G φ(θ) − β)ᵀ H (G φ(θ) − β) / Σw + ρ² mean(((φ(θ) − φ0) / s)²)

    with H = Y_Bᵀ W Y_B (the weighted Gram matrix of the base regressor: the first term is
    exactly how much the weighted mean-square torque residual grows when β is replaced by
    G φ) and φ(θ) the log-Cholesky parametrisation of every link's pseudo-inertia (Wensing
    et al. 2017; Rucker and Wensing 2022: J = U Uᵀ is positive definite for every θ, so any
    θ is a physically consistent link — positive mass, COM inside the inertia ellipsoid,
    triangle inequalities) and armatures a_i = θ_a,i² ≥ 0. The prior term picks, among the
    parameters the data cannot tell apart, those nearest the prior (ρ = :data:`PRIOR_RHO`:
    a 100 % change of every parameter weighs like a 0.01 N m RMS residual). casadi + IPOPT,
    started from the prior or from ``start`` (e.g. the unconstrained least-squares
    solution's completion, its pseudo-inertias made positive definite), whichever has the
    lower cost."""
    import casadi as ca

    from bcfe_tools.identify.nlp import IPOPT_OPTS

    s = parameter_scale(phi0, n) if scale is None else scale
    na = phi0.size - 10 * n
    th = ca.SX.sym("theta", 10 * n + na)
    parts = [_link_from_theta(th[10 * i: 10 * i + 10]) for i in range(n)]
    parts.append(th[10 * n:] ** 2)
    phi = ca.vertcat(*parts)
    d = ca.mtimes(ca.DM(G), phi) - ca.DM(beta)
    data = ca.mtimes([d.T, ca.DM(H), d]) / wsum
    prior = rho ** 2 * ca.sumsqr((phi - ca.DM(phi0)) / ca.DM(s)) / phi0.size
    def theta_of(p):
        return np.concatenate([_log_cholesky_start(p[10 * i: 10 * i + 10]) for i in range(n)]
                              + [np.sqrt(np.maximum(p[10 * n:], 0.0))])

    th0 = theta_of(phi0)
    if start is not None:
        cost = ca.Function("cost", [th], [data + prior])
        th_s = theta_of(start)
        if float(cost(th_s)) < float(cost(th0)):
            th0 = th_s
    solver = ca.nlpsol("consistent", "ipopt", {"x": th, "f": data + prior},
                       dict(IPOPT_OPTS, **{"ipopt.max_iter": CONSISTENCY_MAX_ITER}))
    sol = solver(x0=th0)
    status = solver.stats()["return_status"]
    f = ca.Function("f", [th], [phi, data, prior])
    p, cd, cp = (np.asarray(x, float).ravel() for x in f(sol["x"]))
    return ConsistentFit(p, G @ p, float(cd[0]), float(cp[0]), status)
