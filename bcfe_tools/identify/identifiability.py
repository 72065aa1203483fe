"""What the data determine: a verdict, reason and fallback for every fitted parameter.

A parameter is *identified* when the data constrain it: a finite standard error no larger
than half its value (plus 1 % of the largest friction, so a parameter at zero with a tiny
error counts), and none of these specific failures:

- static Fv2 on a bound of its search range: with Fv2 at the upper bound the viscous part
  is linear over the data (only the slope Fv1/Fv2 is determined), at the lower bound it is
  saturated (only Fc + Fv1 is); speeds spanning less than a factor 3 do not fix Fv2 either;
- LuGre's Stribeck hump (Fs, vs): fewer than 2 plateaus slower than 2 vs (where the hump is
  still > 2 % of itself), vs on a bound, or a hump Fs − Fc within 2 standard errors of 0.
  The fallback is no hump (Fs = Fc, vs = the slowest plateau speed), refitted: a hump the
  data do not show is never reported;
- σ0, σ1 without a presliding segment (fallback: no LuGre dynamics, 'lugre' is null);
  σ1 not resolved by the presliding data (fallback: the critical-damping rule).

Every verdict is a :class:`ParameterReport`; the CLI prints the ones not identified.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from bcfe_tools.identify.nlp import FitResult

FV2_UPPER = "Fv2 at its upper bound"  # the start of that verdict's reason (the CLI groups these)
REL_SE_MAX = 0.5  # a standard error beyond this fraction of the value: not identified
HUMP_SPEEDS = 2.0  # plateaus slower than this × vs see the Stribeck hump
MIN_HUMP_POINTS = 2
MIN_SPEED_SPAN = 3.0  # fastest/slowest plateau speed below this: Fv2 not determined


@dataclass(frozen=True)
class ParameterReport:
    """One parameter's value [SI], standard error (nan: none), verdict, reason and fallback."""

    value: float
    stderr: float
    identified: bool
    reason: str = ""
    fallback: str = ""

    def as_dict(self) -> dict:
        return asdict(self)


ONE_DIRECTION = "data in one direction only"


def one_direction_flags(reports: dict[str, dict[str, ParameterReport]], direction: str) -> dict:
    """Flag the Coulomb level of every model fitted to data of one ``direction`` ("positive" or
    "negative"): a torque offset b and Fc are then the same column (sign(q̇) = ±1 throughout),
    so the fit determines only Fc ± b; the value reported is that combination."""
    sign = "+" if direction == "positive" else "-"
    out = {}
    for m, reps in reports.items():
        reps = dict(reps)
        if "Fc" in reps:
            r = reps["Fc"]
            reps["Fc"] = ParameterReport(
                r.value, r.stderr, False,
                f"{ONE_DIRECTION} ({direction}): a torque offset b and Fc enter as one column, so only "
                f"Fc {sign} b is determined",
                f"Fc is set to that combination, {r.value:.4g} N m: the friction is right in the {direction} "
                "direction; the other direction is assumed symmetric without an offset")
        out[m] = reps
    return out


def _generic(value: float, se: float, scale: float) -> tuple[bool, str]:
    if not np.isfinite(se):
        return False, "no standard error (the data do not constrain it)"
    if se > REL_SE_MAX * abs(value) + 0.01 * scale:
        return False, f"standard error {se:.3g} exceeds {REL_SE_MAX:.0%} of the value"
    return True, ""


def assess_static(fit: FitResult, v: np.ndarray, f: np.ndarray) -> dict[str, ParameterReport]:
    """Verdicts on Fc, Fv1, Fv2 (and the offset b when fitted) of a static fit to plateau
    points at velocities ``v`` [rad/s] with friction ``f`` [N m]."""
    av = np.abs(np.asarray(v, float))
    scale = float(np.max(np.abs(f))) if len(f) else 1.0
    out = {}
    span = float(av.max() / av.min()) if av.min() > 0 else np.inf
    for k in ("Fc", "Fv1", "Fv2"):
        ok, why = _generic(fit.params[k], fit.stderr[k], scale if k != "Fv2" else 0.0)
        fb = ""
        if k in ("Fv1", "Fv2") and "Fv2" in fit.at_bound:
            upper = fit.params["Fv2"] >= 10 * av.max()
            ok = False
            why = (f"{FV2_UPPER}: the viscous part is linear over the data's speeds" if upper else
                   "Fv2 at its lower bound: the viscous part is saturated over the data's speeds")
            fb = (f"kept at the fit; only the slope Fv1/Fv2 = {fit.params['Fv1'] / fit.params['Fv2']:.4g} N m s/rad "
                  f"is determined" if upper else f"kept at the fit; only Fc + Fv1 = "
                  f"{fit.params['Fc'] + fit.params['Fv1']:.4g} N m is determined")
        elif k == "Fv2" and span < MIN_SPEED_SPAN:
            ok, why = False, f"the plateau speeds span only a factor {span:.2g} (< {MIN_SPEED_SPAN:g})"
            fb = "kept at the fit; the curve holds only within the data's speeds"
        elif not ok:
            fb = "kept at the fit; the curve holds only within the data's speeds"
        out[k] = ParameterReport(fit.params[k], fit.stderr[k], ok, why, fb)
    if fit.offset is not None:
        b, se = fit.offset, fit.offset_stderr
        ok = bool(np.isfinite(se))
        out["offset"] = ParameterReport(b, se, ok, "" if ok else "no standard error")
    return out


def assess_model(fit: FitResult, v: np.ndarray, f: np.ndarray) -> dict[str, ParameterReport]:
    """Verdicts on every parameter of a steady-state fit (:func:`.fit_steady.fit_model`) to
    points at ``v`` [rad/s], ``f`` [N m]: the standard-error rule (torques against 1 % of the
    largest friction as well), a velocity scale on a bound of its search range never identified."""
    scale = float(np.max(np.abs(f))) if len(f) else 1.0
    units = {p.name: p.unit for p in fit.friction_model.parameters}
    out = {}
    for k, value in fit.params.items():
        ok, why = _generic(value, fit.stderr[k], scale if units[k] == "N m" else 0.0)
        if k in fit.at_bound:
            ok, why = False, f"{k} on a bound of its search range: not determined by the data's speeds"
        out[k] = ParameterReport(value, fit.stderr[k], ok, why,
                                 "" if ok else "kept at the fit; the curve holds only within the data's speeds")
    return out


def stribeck_resolved(fit: FitResult, v: np.ndarray, min_points: int = MIN_HUMP_POINTS,
                      what: str = "plateau(s)", speeds: float = HUMP_SPEEDS) -> tuple[bool, str]:
    """(True, "") when the LuGre steady fit's hump (Fs, vs) is determined by the data: vs
    inside its search range, at least ``min_points`` of the fit's velocities ``v`` [rad/s]
    (plateaus; trajectory mode: its weighted samples, ``what``) slower than ``speeds`` × vs,
    and Fs − Fc above two standard errors."""
    av = np.abs(np.asarray(v, float))
    vs, hump = fit.params["vs"], fit.params["Fs"] - fit.params["Fc"]
    below = int(np.sum(av < speeds * vs))
    if "vs" in fit.at_bound:
        return False, f"vs = {vs:.3g} rad/s is on a bound of its search range"
    if below < min_points:
        return False, (f"only {below} {what} slower than {speeds:g} vs = {speeds * vs:.3g} rad/s "
                       f"(the slowest is {av.min():.3g} rad/s): the hump is not seen")
    se = fit.above_stderr.get("Fs", np.nan)
    if not (np.isfinite(se) and hump > 2 * se):
        return False, f"the hump Fs - Fc = {hump:.3g} N m is within 2 standard errors ({se:.3g}) of 0"
    return True, ""


def assess_lugre(steady: FitResult, pre: FitResult | None, v: np.ndarray, f: np.ndarray,
                 hump_reason: str = "", slowest: str = "the slowest plateau speed"
                 ) -> dict[str, ParameterReport]:
    """Verdicts on Fc, Fs, vs, σ2 (steady fit; ``hump_reason`` set when the no-hump fallback
    was used, ``slowest`` naming the speed its vs is fixed at) and σ0, σ1 (presliding fit or
    None)."""
    scale = float(np.max(np.abs(f))) if len(f) else 1.0
    out = {}
    for k in ("Fc", "sigma2"):
        ok, why = _generic(steady.params[k], steady.stderr[k], scale if k == "Fc" else 0.0)
        out[k] = ParameterReport(steady.params[k], steady.stderr[k], ok, why,
                                 "" if ok else "kept at the fit; the curve holds only within the data's speeds")
    for k in ("Fs", "vs"):
        if hump_reason:
            fb = ("Fs = Fc (no Stribeck hump assumed)" if k == "Fs" else
                  f"vs = {slowest} ({steady.params['vs']:.3g} rad/s); irrelevant with Fs = Fc")
            out[k] = ParameterReport(steady.params[k], float("nan"), False, hump_reason, fb)
        else:
            out[k] = ParameterReport(steady.params[k], steady.stderr[k], True)
    if pre is None:
        for k in ("sigma0", "sigma1"):
            out[k] = ParameterReport(float("nan"), float("nan"), False, "no presliding segment in the log",
                                     "none: LuGre's dynamics are unknown ('lugre' is null); log a slow torque ramp "
                                     "below breakaway with the joint still")
        return out
    ok, why = _generic(pre.params["sigma0"], pre.stderr["sigma0"], 0.0)
    out["sigma0"] = ParameterReport(pre.params["sigma0"], pre.stderr["sigma0"], ok, why,
                                    "" if ok else "kept at the fit")
    if pre.sigma1_rule:
        out["sigma1"] = ParameterReport(pre.params["sigma1"], float("nan"), False,
                                        "not resolved by the presliding data (estimate below 2 standard errors)",
                                        "critical-damping rule sigma1 = 2 sqrt(sigma0 J) - sigma2")
    else:
        out["sigma1"] = ParameterReport(pre.params["sigma1"], pre.stderr["sigma1"], True)
    return out
