"""Write the identification stage's outputs (docs/architecture.md, docs/identify.md):

    log.parquet, identification.json, residuals.parquet, friction.png
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from bcfe_tools.identify.log import Log, write_log
from bcfe_tools.identify.pipeline import Identification, residual_table


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    if isinstance(x, float | np.floating):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def model_entries(ji) -> dict:
    """The keys of every fitted model m of a joint: ``m`` (all its parameters, SI; null when
    some are unknown, LuGre's σ0, σ1 without presliding data), ``m_stderr``, ``m_rms`` (the
    steady-state fit's RMS residual [N m]), and ``m_steady`` (the steady-state fit's
    parameters) for a model whose steady state leaves some out."""
    out = {}
    for m, fit in ji.fits.items():
        out[m] = ji.model_params(m)
        out[f"{m}_stderr"] = ji.model_stderr(m)
        out[f"{m}_rms"] = fit.rms
        if not ji.complete(m):
            out[f"{m}_steady"] = fit.params
    return out


def solver_status(ji) -> dict:
    """IPOPT's status of every fit: ``m`` (``m_steady`` and ``m_presliding`` for a model whose
    steady state leaves parameters to a presliding fit; null without presliding data)."""
    out = {}
    pre = ji.presliding
    for m, fit in ji.fits.items():
        if ji.complete(m):
            out[m] = fit.status
        else:
            out[f"{m}_steady"] = fit.status
            out[f"{m}_presliding"] = pre.status if pre is not None and pre.model == m else None
    return out


def identification_dict(ident: Identification, seed: int | None, source: str, extra: dict | None = None,
                        log: Log | None = None) -> dict:
    """The content of ``identification.json`` (SI units; non-finite numbers become null)."""
    joints = {}
    for name, ji in ident.joints.items():
        v = np.array([p.velocity for p in ji.points])
        pre = ji.presliding
        joints[name] = {
            **model_entries(ji),
            "presliding_rms": pre.rms if pre is not None else None,
            "n_plateaus": len(ji.plateaus),
            "n_presliding_segments": len(ji.presliding_segments),
            "n_presliding_samples": pre.n if pre is not None else 0,
            "sigma1_source": ("no presliding data" if pre is None else
                              "critical-damping rule 2*sqrt(sigma0*J) - sigma2 (not resolved by the presliding data)"
                              if pre.sigma1_rule else "presliding fit"),
            "velocity_range": [float(np.min(np.abs(v))), float(np.max(np.abs(v)))],
            "solver_status": solver_status(ji),
            "warnings": list(ji.warnings) + ([] if pre is not None else [
                "no presliding segment found: LuGre sigma0, sigma1 unknown ('lugre' is null, "
                "'lugre_steady' holds Fc, Fs, vs, sigma2); log a slow torque ramp below breakaway to get them"]),
            "method": ji.method,
            "offset": ({"value": ji.offset, "stderr": ji.static.offset_stderr}
                       if ji.static.offset is not None else None),
            "parameters": {m: {k: r.as_dict() for k, r in reps.items()} for m, reps in ji.parameters.items()},
            "not_identified": [f"{m}.{k}" for m, reps in ji.parameters.items() for k, r in reps.items()
                               if not r.identified],
            "plateaus": [{"velocity": p.velocity, "friction": p.friction, "stderr": p.stderr, "n": p.n}
                         for p in ji.points],
            "segments": ([{"t0": c.t0, "t1": c.t1, "start": c.start, "stop": c.stop, "velocity": c.velocity,
                           "accepted": c.accepted, "reason": c.reason} for c in ji.scan.candidates]
                         if ji.scan is not None else []),
            "temperature": ji.temperature.as_dict() if ji.temperature is not None else None,
            "pose_bias": ji.pose_bias.as_dict() if ji.pose_bias is not None else None,
            "velocity_noise": ji.scan.noise if ji.scan is not None else None,
            "plateau_coverage": ji.scan.coverage if ji.scan is not None else None,
        }
    doc = {"robot": ident.robot, "seed": seed, "source": source, "units": "SI (N m, rad, rad/s, N m s/rad, N m/rad)",
           "joints": joints, "timings_s": ident.timings, "method": ident.method,
           "method_reason": ident.method_reason, "still_joints": list(ident.still)}
    if ident.inertial is not None:
        doc["trajectory"] = ident.inertial.as_dict()
    if log is not None:
        dt = np.diff(log.t)
        doc["log"] = {"notes": list(log.notes), "warnings": list(log.warnings), "samples": len(log),
                      "dt_median": float(np.median(dt)), "dt_min": float(dt.min()), "dt_max": float(dt.max()),
                      "irregular": bool(dt.max() > 1.5 * dt.min())}
    if extra:
        doc.update(extra)
    return _clean(doc)


def write_outputs(out: Path, ident: Identification, log: Log, doc: dict, plot: bool = True) -> dict[str, Path]:
    """Write all outputs into the (staging) folder ``out``; returns name → path."""
    out = Path(out)
    paths = {"log": write_log(log, out / "log.parquet")}
    paths["identification"] = out / "identification.json"
    paths["identification"].write_text(json.dumps(doc, indent=2) + "\n")
    paths["residuals"] = out / "residuals.parquet"
    residual_table(ident).to_parquet(paths["residuals"], index=False)
    if plot:
        from bcfe_tools.identify.plot import friction_figure

        paths["figure"] = friction_figure(ident, out / "friction.png")
    return paths
