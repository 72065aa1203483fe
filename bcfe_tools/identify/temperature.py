"""Temperature dependence of the static model, from a log's ``temp_<joint>`` column.

Where the plateaus span at least ``MIN_SPAN_K`` of motor temperature, the static model's
Coulomb and viscous parts get a linear temperature coefficient each (linear least squares
for every Fv2 of a grid, the best kept: speed and temperature are often correlated in a log):

    τ_f = sign(q̇)[Fc (1 + a_c ΔT) + Fv1 (1 + a_v ΔT)(1 − exp(−|q̇|/Fv2))] + b,   ΔT = T − T_ref

with T_ref the median plateau temperature [°C]; a_c, a_v [1/K] with standard errors from
the linear least squares. Reported in ``identification.json`` (``temperature``);
``bcfe fit-bound`` exports the identified ones to ``bcfe.toml`` ``[temperature.<joint>]``
(docs/config.md), where the feed-forward uses them with the measured temperature.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bcfe_tools.friction import static as static_law

MIN_SPAN_K = 3.0  # [K] plateau temperatures must span at least this


@dataclass(frozen=True)
class TemperatureFit:
    """a_c, a_v [1/K] and their standard errors; T_ref [°C]; span [K]; identified flags."""

    a_coulomb: float
    a_coulomb_stderr: float
    a_viscous: float
    a_viscous_stderr: float
    t_ref: float
    span: float

    def as_dict(self) -> dict:
        ok = lambda a, s: bool(np.isfinite(s) and s < 0.5 * abs(a))  # noqa: E731
        return {"a_coulomb": self.a_coulomb, "a_coulomb_stderr": self.a_coulomb_stderr,
                "a_coulomb_identified": ok(self.a_coulomb, self.a_coulomb_stderr),
                "a_viscous": self.a_viscous, "a_viscous_stderr": self.a_viscous_stderr,
                "a_viscous_identified": ok(self.a_viscous, self.a_viscous_stderr),
                "t_ref": self.t_ref, "span_K": self.span, "units": "1/K, degC"}


def fit_temperature(v: np.ndarray, f: np.ndarray, temp: np.ndarray, static: dict) -> TemperatureFit | None:
    """The fit above for plateau velocities ``v`` [rad/s], mean friction ``f`` [N m] and mean
    temperatures ``temp`` [°C]; None when the temperatures span less than ``MIN_SPAN_K``."""
    v, f, temp = (np.asarray(a, float) for a in (v, f, temp))
    span = float(np.ptp(temp))
    if span < MIN_SPAN_K or v.size < 6:
        return None
    t_ref = float(np.median(temp))
    dT = temp - t_ref
    av_ = np.abs(v)
    best = None
    # Fv2 refitted on a grid (speed and temperature are often correlated in a log)
    for fv2 in np.geomspace(0.2 * av_.min(), 20 * av_.max(), 80) if static is None else \
            np.concatenate([[static["Fv2"]], np.geomspace(0.2 * av_.min(), 20 * av_.max(), 80)]):
        coulomb, viscous, _ = static_law.jacobian(v, (1.0, 1.0, fv2)).T  # ∂τ_f/∂Fc, ∂τ_f/∂Fv1 at this Fv2
        cols = [coulomb, coulomb * dT, viscous, viscous * dT]
        if np.any(v > 0) and np.any(v < 0):
            cols.append(np.ones_like(v))  # the torque offset b (with one direction it is Fc's twin)
        A = np.column_stack(cols)
        x, *_ = np.linalg.lstsq(A, f, rcond=None)
        r = f - A @ x
        if best is None or r @ r < best[0]:
            best = (float(r @ r), A, x, r)
    _, A, x, r = best
    cov = np.linalg.pinv(A.T @ A) * float(r @ r) / max(v.size - A.shape[1] - 1, 1)
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    Fc, Fv1 = x[0], x[2]
    # a = (F a) / F: first-order error propagation from the linear coefficients
    ac = x[1] / Fc if Fc != 0 else np.nan
    av = x[3] / Fv1 if Fv1 != 0 else np.nan
    se_ac = abs(ac) * np.sqrt((se[1] / x[1]) ** 2 + (se[0] / Fc) ** 2) if x[1] != 0 and Fc != 0 else np.nan
    se_av = abs(av) * np.sqrt((se[3] / x[3]) ** 2 + (se[2] / Fv1) ** 2) if x[3] != 0 and Fv1 != 0 else np.nan
    return TemperatureFit(float(ac), float(se_ac), float(av), float(se_av), t_ref, span)
