"""Bounded, scaled nonlinear least squares with casadi + IPOPT, and the fit result type.

    min_u  ½ Σ_k r_k(u)²   s.t.  lb ≤ u ≤ ub,        parameters p = scale ⊙ u (or 10^u)

The solver's status is checked; a failure becomes :class:`~bcfe_tools.errors.FitError`
naming the joint and the model. Standard errors come from the residual Jacobian J at the
optimum: cov(p) = s² (JᵀJ)⁻¹ with s² = Σ r² / (N − p).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from bcfe_tools.errors import FitError

_OK = {"Solve_Succeeded", "Solved_To_Acceptable_Level"}
_STALLED = {"Search_Direction_Becomes_Too_Small", "Maximum_Iterations_Exceeded"}
IPOPT_OPTS = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
              "ipopt.max_iter": 300, "ipopt.tol": 1e-8, "ipopt.acceptable_tol": 1e-6,
              "ipopt.acceptable_iter": 5}


@dataclass(frozen=True)
class FitResult:
    """One fitted model of one joint.

    Attributes:
        model: the friction model's name (a key of :data:`bcfe_tools.friction.MODELS`).
        params: name → value (SI units) of the parameters this fit determines.
        stderr: name → standard error (same units; nan where not identifiable).
        rms: RMS residual of the fitted data [N m].
        n: number of residuals.
        status: IPOPT's return status; iterations: IPOPT iterations.
        part: "steady" (the steady-state law) or "presliding" (LuGre's σ0, σ1).
        at_bound: the velocity scales (e.g. Fv2, vs) that ended on a bound of their search range.
        above_stderr: name → standard error [N m] of its difference to the parameter it is
            fitted above (LuGre's hump Fs − Fc).
        offset, offset_stderr: the torque offset b [N m] fitted with the model (None: not fitted).
        both_directions: the data held both directions of motion (else the symmetric model).
        no_hump: the fallback without a Stribeck hump (Fs = Fc, vs fixed) was fitted.
        raw: fitted to the friction with the torque offset in it (the per-direction model).
        sigma1_rule, sigma1_fitted, inertia: σ1 from the critical-damping rule, the fitted σ1
            it replaced [N m s/rad] and the inertia J [kg m²] the rule used (presliding).
        segments: presliding segments fitted.
        load_coeff, load_coeff_stderr: the load-dependent Coulomb coefficient k [-] (None: not fitted).
    """

    model: str
    params: dict[str, float]
    stderr: dict[str, float]
    rms: float
    n: int
    status: str
    iterations: int
    part: str = "steady"
    at_bound: tuple[str, ...] = ()
    above_stderr: dict[str, float] = field(default_factory=dict)
    offset: float | None = None
    offset_stderr: float = math.nan
    both_directions: bool = True
    no_hump: bool = False
    raw: bool = False
    sigma1_rule: bool = False
    sigma1_fitted: float = math.nan
    inertia: float = math.nan
    segments: int = 0
    load_coeff: float | None = None
    load_coeff_stderr: float = math.nan

    @property
    def friction_model(self):
        """The :class:`~bcfe_tools.friction.FrictionModel` fitted."""
        from bcfe_tools.friction import MODELS

        return MODELS[self.model]

    def to_params(self, **more: float):
        """The model's (validated) parameter object: ``params``, then ``more`` (e.g. the
        presliding fit's σ0, σ1), then each remaining parameter's ``steady_hold``."""
        return self.friction_model.params_type(**self._values(more))

    def _values(self, more: dict | None = None) -> dict[str, float]:
        vals = {**self.params, **(more or {})}
        return {p.name: vals[p.name] if p.name in vals else p.steady_hold for p in self.friction_model.parameters}

    def curve(self, v) -> np.ndarray:
        """The fitted steady-state law [N m] at velocities ``v`` [rad/s] (without the offset;
        not validated, so a fit at a range's edge, e.g. Fs = 0, still draws)."""
        return np.asarray(self.friction_model.steady_state(np.asarray(v, float), self._values()), float)


def solve_least_squares(u: ca.SX, residual: ca.SX, u0, lb, ub, *, joint: str, model: str,
                        g: ca.SX | None = None, lbg=None, ubg=None,
                        gauss_newton: bool = False) -> tuple[np.ndarray, str, int]:
    """Minimise ½‖residual(u)‖² over the box [lb, ub] (and lbg ≤ g(u) ≤ ubg); returns
    (u*, status, iterations). ``gauss_newton=True`` gives IPOPT the Gauss–Newton Hessian
    JᵀJ (for long simulation residuals, where building the exact Hessian costs more than the
    solve; box constraints only). Raises FitError naming ``joint`` and ``model`` on failure."""
    nlp = {"x": u, "f": 0.5 * ca.sumsqr(residual)}
    if g is not None:
        nlp["g"] = g
    try:
        opts = dict(IPOPT_OPTS)
        if gauss_newton:
            J = ca.jacobian(residual, u)
            lam_f, none = ca.SX.sym("lam_f"), ca.SX.sym("none", 0)
            opts["hess_lag"] = ca.Function("gn", [u, none, lam_f, none], [ca.triu(lam_f * (J.T @ J))],
                                           ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
        solver = ca.nlpsol("fit", "ipopt", nlp, opts)
        args = {"x0": np.asarray(u0, float), "lbx": np.asarray(lb, float), "ubx": np.asarray(ub, float)}
        if g is not None:
            args.update(lbg=lbg, ubg=ubg)
        sol = solver(**args)
    except Exception as exc:  # casadi raises RuntimeError with its internals
        raise FitError(f"joint '{joint}', model {model}: the solver failed ({str(exc).splitlines()[0][:160]})") from None
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    x = np.asarray(sol["x"], float).ravel()
    if status in _STALLED and np.all(np.isfinite(x)) and g is None:
        # IPOPT stalls at a flat optimum, e.g. on a bound (the static model's Fv2 at its upper
        # bound when the viscous part is linear) or in a long shallow valley (σ1 barely
        # identifiable); accept it when the projected gradient is tiny relative to the cost
        cost = ca.Function("cost", [u], [nlp["f"], ca.gradient(nlp["f"], u)])
        c_x, grad = cost(x)
        grad = np.asarray(grad, float).ravel()
        free = ~(((x <= np.asarray(lb) + 1e-9) & (grad > 0)) | ((x >= np.asarray(ub) - 1e-9) & (grad < 0)))
        if np.max(np.abs(grad[free]), initial=0.0) <= 1e-3 * (1 + float(c_x)):
            status = f"{status} (accepted: flat optimum, projected gradient ≤ 1e-3 (1 + cost))"
            return x, status, int(stats.get("iter_count", -1))
    if status not in _OK or not np.all(np.isfinite(x)):
        raise FitError(f"joint '{joint}', model {model}: IPOPT did not converge (status {status})")
    return x, status, int(stats.get("iter_count", -1))


def covariance(jac: np.ndarray, resid: np.ndarray, dof: int | None = None) -> np.ndarray:
    """Covariance (p, p) of the variables at a least-squares optimum, s² (JᵀJ)⁺ with
    s² = ‖r‖²/dof (dof default N − p), from the residual Jacobian (N, p) and residuals (N,);
    NaN where JᵀJ cannot be inverted."""
    n, p = jac.shape
    s2 = float(resid @ resid) / max(n - p if dof is None else dof, 1)
    try:
        return np.linalg.pinv(jac.T @ jac, rcond=1e-12) * s2
    except np.linalg.LinAlgError:
        return np.full((p, p), np.nan)


def propagated_stderr(cov: np.ndarray, T: np.ndarray | None = None) -> np.ndarray:
    """Standard errors of parameters p = g(u) from the covariance of u: sqrt(diag(T C Tᵀ)) with
    T = ∂p/∂u (k, p) at the optimum (None: of u itself). The one propagation every fit uses."""
    c = cov if T is None else T @ cov @ T.T
    return np.sqrt(np.clip(np.diag(c), 0.0, None))



def casadi_jacobian(u: ca.SX, residual: ca.SX, u_opt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(J (N, p), r (N,)) of ``residual`` with respect to ``u`` evaluated at ``u_opt``."""
    f = ca.Function("rj", [u], [residual, ca.jacobian(residual, u)])
    r, J = f(u_opt)
    return np.asarray(J, float), np.asarray(r, float).ravel()
