"""Seeded synthetic residual tables, heteroscedastic in |q̇| like real friction residuals.

For tests and examples of the bound construction without running a sweep. Per plateau
(log-spaced speeds, both directions, a settling ramp then constant velocity) the residual is
a systematic misfit that falls with |q̇| (a Stribeck-like hump the model misses) plus AR(1)
(φ = 0.5) noise whose scale also falls with |q̇|, a position-periodic ripple and a settling transient.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy.signal import lfilter

from bcfe_tools.bounds.residuals import JointResiduals


def synthetic_residuals(seed: int, joint: str = "joint0", speeds: np.ndarray | None = None, samples: int = 2000,
                        settle: int = 300, scale: float = 1.0, rise: float = 0.0, dt: float = 1e-3) -> JointResiduals:
    """One joint's residual samples; ``rise`` [N m per rad/s] adds a misfit growing with |q̇|.

    The same arguments but another ``seed`` give a held-out sweep of the same joint (same
    systematic misfit, new noise, ripple phase and velocity noise).
    """
    rng = np.random.default_rng(seed)
    speeds = np.geomspace(0.003, 1.0, 12) if speeds is None else np.asarray(speeds, float)
    phase = rng.uniform(0.0, 2 * np.pi)
    k = np.arange(samples)
    t, dq, r, pl = [], [], [], []
    t0, q = 0.0, 0.0
    for v in speeds:
        for sgn in (1.0, -1.0):
            vel = sgn * v * (1.0 - np.exp(-k / (settle / 4)))  # [rad/s]
            qk = q + np.cumsum(vel) * dt
            q = qk[-1]
            ar = lfilter([np.sqrt(1 - 0.25)], [1.0, -0.5], rng.normal(size=samples))  # unit-variance AR(1)
            av = np.abs(vel)
            misfit = 3.0 * np.exp(-av / 0.02) + 0.4 + rise * av  # [N m]
            sigma = 0.3 + 1.5 * np.exp(-av / 0.05)  # [N m]
            rr = sgn * misfit + sigma * ar + 0.4 * np.sin(50.0 * qk + phase)
            rr[:settle] += sgn * 2.0 * np.exp(-k[:settle] / 50.0)
            t.append(t0 + k * dt)
            dq.append(vel + rng.normal(scale=2e-4, size=samples))
            r.append(scale * rr)
            pl.append(np.full(samples, len(pl)))
            t0 += samples * dt
    return JointResiduals(joint, np.concatenate(t), np.concatenate(dq), np.concatenate(r), np.concatenate(pl))


def write_identify_folder(folder: str | Path, seed: int = 0, joints: tuple[str, ...] = ("joint0",),
                          robot: str = "indy7", **kwargs) -> Path:
    """An identify-stage folder (``residuals.parquet`` + ``identification.json``) from synthetic
    residuals around a pure Coulomb model of 10 N m (static Fc = 10, Fv1 = 0)."""
    import pandas as pd

    from bcfe_tools.runs import write_marker

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    frames, jd = [], {}
    for i, j in enumerate(joints):
        res = synthetic_residuals(seed * 1000 + i, j, scale=1.0 / (1 + i), **kwargs)
        model = 10.0 * np.sign(res.dq)
        frames.append(pd.DataFrame({"joint": j, "t": res.t, "dq": res.dq, "friction": model + res.r,
                                    "model_static": model, "model_lugre": model, "plateau": res.plateau,
                                    "settling": np.zeros(len(res.t), bool)}))
        jd[j] = {"static": {"Fc": 10.0, "Fv1": 0.0, "Fv2": 0.5},  # = the model column above
                 "lugre": {"Fc": 10.0, "Fs": 12.0, "vs": 0.01, "sigma0": 1e4, "sigma1": 100.0, "sigma2": 1.0}}
    pd.concat(frames, ignore_index=True).to_parquet(folder / "residuals.parquet")
    (folder / "identification.json").write_text(json.dumps({"robot": robot, "seed": seed, "source": "sim", "joints": jd}))
    write_marker(folder, "identify", hashes=False)  # tests edit these files to probe other checks
    return folder
