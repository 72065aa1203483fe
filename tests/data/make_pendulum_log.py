"""Make a friction-identification log of a 1-DOF pendulum, independently of bcfe's sweep.

Its own simulation (MuJoCo for the rigid body; its own LuGre friction, integrated with
the exact bristle update at 0.2 ms sub-steps), its own sensors (quantised encoder,
filtered differenced velocity, torque noise), its own controller and its own experiment
design (8 hand-picked speeds, one forward and one backward pass each, a torque ramp held
against gravity at 0.6 rad) — nothing from bcfe_tools is imported. The ground truth is
TRUTH below; tests compare what `bcfe identify --log` finds with it.

    python tests/data/make_pendulum_log.py OUT.csv [--seed 0]
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import mujoco
import numpy as np

HERE = Path(__file__).resolve().parent
MODEL = HERE / "pendulum.xml"
TRUTH = {"Fc": 1.5, "Fs": 2.0, "vs": 0.03, "sigma0": 5000.0, "sigma1": 20.0, "sigma2": 1.2}
DT = 1e-3  # [s] log period
SUB = 5  # physics sub-steps per log period
RES = 2 * math.pi / 2 ** 20  # [rad] encoder resolution
TAU_NOISE = 0.01  # [N m] torque measurement noise sigma
MGL = 2.0 * 9.81 * 0.3  # [N m] gravity torque amplitude of the bob


def lugre_step(z, v, h, p):
    g = p["Fc"] + (p["Fs"] - p["Fc"]) * math.exp(-(v / p["vs"]) ** 2)
    a = p["sigma0"] * abs(v) / g
    if a * h < 1e-9:
        zn = z + v * h
    else:
        zss = v / a
        zn = zss + (z - zss) * math.exp(-a * h)
    zd = (zn - z) / h
    return zn, p["sigma0"] * zn + p["sigma1"] * zd + p["sigma2"] * v


def reference(dt):
    """Velocity reference [rad/s]: 8 hand-picked speeds (not bcfe's log spacing), no half plateaus."""
    parts = [np.zeros(int(0.5 / dt))]
    for v in (0.006, 0.012, 0.025, 0.05, 0.1, 0.25, 0.6, 1.2):
        hold = min(2.5, 1.0 / v)
        for s in (1, -1):
            ramp = np.linspace(0, s * v, int(0.15 / dt))
            parts += [ramp, np.full(int(hold / dt), s * v), ramp[::-1]]
    return np.concatenate(parts)


def main(out: Path, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    m = mujoco.MjModel.from_xml_path(str(MODEL))
    d = mujoco.MjData(m)
    J = 2.0 * 0.09 + 0.001 + 0.05  # [kg m^2] about the hinge
    kp, kd, ki = 3 * J * 60 ** 2, 3 * J * 60, J * 60 ** 3
    h = DT / SUB
    z, qm_prev, dqf, integ = 0.0, 0.0, 0.0, 0.0
    vref = reference(DT)
    qref = np.cumsum(vref) * DT
    n_pre_hold = int(2.0 / DT)
    ramp = np.concatenate([np.linspace(0, 1.5, 1500), np.linspace(1.5, -1.5, 3000), np.linspace(-1.5, 0, 1500),
                           np.zeros(300)])
    total = vref.size + n_pre_hold + ramp.size
    rows = np.empty((total, 4))
    hold_q = 0.6
    start_hold = qref[-1]
    for k in range(total):
        qm, dqm = qm_prev, dqf
        if k < vref.size:
            e = qref[k] - qm
            integ += ki * e * DT
            tau = MGL * math.sin(qm) + kp * e + kd * (vref[k] - dqm) + integ
        elif k < vref.size + n_pre_hold:
            s = (k - vref.size) / n_pre_hold
            target = start_hold + (hold_q - start_hold) * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
            tau = MGL * math.sin(qm) + kp * (target - qm) - kd * dqm
        else:
            tau = MGL * math.sin(qm) + ramp[k - vref.size - n_pre_hold]
        for _ in range(SUB):
            z, f = lugre_step(z, float(d.qvel[0]), h, TRUTH)
            d.qfrc_applied[0] = tau - f
            mujoco.mj_step(m, d)
        q_meas = math.floor(d.qpos[0] / RES + 0.5) * RES
        dqf += 0.7 * ((q_meas - qm_prev) / DT - dqf)
        qm_prev = q_meas
        rows[k] = ((k + 1) * DT, q_meas, dqf, tau + rng.normal(0.0, TAU_NOISE))
    import pandas as pd

    # column order differs from bcfe's own writer on purpose
    pd.DataFrame({"tau_hinge": rows[:, 3], "t": rows[:, 0], "dq_hinge": rows[:, 2], "q_hinge": rows[:, 1]}).to_csv(
        out, index=False, float_format="%.9g")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    main(a.out, a.seed)
