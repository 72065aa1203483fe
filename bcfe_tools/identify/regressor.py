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
