"""`bcfe identify --asymmetric`: the static model with its own parameters per direction
(:mod:`bcfe_tools.friction.asymmetric`), fitted to the plateau points of each direction.

    τ_f = sign(q̇)[Fc± + Fv1±(1 − exp(−|q̇|/Fv2±))]

Each side is the static fit (:func:`.fit_steady.fit_static`) of that direction's plateaus,
without a torque offset: a constant difference between the directions (a gravity-loaded
joint, a sensor bias) is part of the per-direction levels here, so the residuals are those
of the raw friction. Where a direction has fewer plateaus than a static fit needs, or none,
the symmetric static fit is used for both directions, with a warning.

Trajectory mode (:func:`fit_asymmetric_samples`): each side is the weighted static fit of
that direction's friction samples τ − Y_B β (the base parameters β of the symmetric fit, the
same weights), its verdicts judged on that direction's binned points.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from bcfe_tools.errors import FitError
from bcfe_tools.friction import MODELS
from bcfe_tools.identify.fit_steady import MIN_POINTS, fit_static
from bcfe_tools.identify.identifiability import assess_static
from bcfe_tools.identify.nlp import FitResult

SIDES = (("pos", 1.0), ("neg", -1.0))


def fit_asymmetric(ji):
    """``ji`` (a plateau-method :class:`~.pipeline.JointIdentification`) with ``fits["asymmetric"]``
    set: a FitResult with Fc_pos … Fv2_neg [N m, N m, rad/s] and their standard errors, and
    verdicts in ``parameters["asymmetric"]``."""
    v = np.array([p.velocity for p in ji.points])
    f = np.array([p.friction for p in ji.points])
    fits = {}
    for side, sg in SIDES:
        sel = np.sign(v) == sg
        if sel.sum() >= MIN_POINTS:
            try:
                fits[side] = fit_static(v[sel], f[sel], ji.joint, offset=False)
            except FitError:
                pass
    return _with_fits(ji, fits, v, f, "plateaus")


def fit_asymmetric_samples(ji, v: np.ndarray, f: np.ndarray, w: np.ndarray):
    """Trajectory mode: ``ji`` with ``fits["asymmetric"]`` set from the friction samples ``f`` [N m]
    (offset included) at velocities ``v`` [rad/s] with weights ``w`` (the samples the
    symmetric fit used); a side with fewer than 10 × MIN_POINTS weighted samples falls back
    to the symmetric fit, with a warning."""
    fits = {}
    for side, sg in SIDES:
        sel = (np.sign(v) == sg) & (w > 0)
        if sel.sum() >= 10 * MIN_POINTS:
            try:
                fits[side] = fit_static(v[sel], f[sel], ji.joint, offset=False, weights=w[sel])
            except FitError:
                pass
    pv = np.array([p.velocity for p in ji.points])
    pf = np.array([p.friction for p in ji.points])
    return _with_fits(ji, fits, pv, pf, "samples")


def _with_fits(ji, fits: dict, v: np.ndarray, f: np.ndarray, what: str):
    """The per-direction result from each side's static fit (``fits``: side → FitResult),
    judged on the points ``v``, ``f``; the symmetric fit for both sides when one is missing."""
    params, stderr, reports, warnings = {}, {}, {}, list(ji.warnings)
    if len(fits) < 2:
        warnings.append(f"--asymmetric: too few {what} in one direction; the symmetric "
                        f"static fit is used for both directions")
        fits = {"pos": ji.static, "neg": ji.static}
    res2 = []
    for side, sg in SIDES:
        fit = fits[side]
        sel = np.sign(v) == sg
        for k in ("Fc", "Fv1", "Fv2"):
            params[f"{k}_{side}"] = fit.params[k]
            stderr[f"{k}_{side}"] = fit.stderr[k]
        if sel.any():
            for k, r in assess_static(fit, v[sel], f[sel]).items():
                if k != "offset":
                    reports[f"{k}_{side}"] = r
        model = MODELS["static"].steady_state(v[sel], fit.params)
        res2.append((f[sel] - model) ** 2)
    rms = float(np.sqrt(np.mean(np.concatenate(res2)))) if res2 else float("nan")
    status = "; ".join(f"{s}: {fits[s].status}" for s, _ in SIDES)
    result = FitResult("asymmetric", params, stderr, rms, int(v.size), status,
                       sum(fits[s].iterations for s, _ in SIDES), raw=True)
    return dataclasses.replace(ji, fits={**ji.fits, "asymmetric": result},
                               parameters=dict(ji.parameters, asymmetric=reports),
                               warnings=tuple(warnings))

