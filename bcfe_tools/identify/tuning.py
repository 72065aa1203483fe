"""The sweep's velocity loop and its damping check, from measured signals only.

Stribeck friction falls with speed below a few vs: its slope −dτ_f/dq̇ (up to
2(Fs − Fc)/(vs √(2e)) − σ2) acts on the joint as negative damping. When it exceeds the
loop's velocity gain Kd, a constant-velocity reference ends in stick-slip, the plateau
detector rejects those plateaus and the Stribeck region goes unmeasured. Before its sweep,
each joint therefore runs a probe at the design's slowest speeds (forward half, back full,
forward half, like a plateau), checked with the same plateau detector the identification
uses (:func:`~bcfe_tools.identify.segments.find_plateaus`). While at some probe speed less
than ``MIN_COVERAGE`` of the ticks lie in detected plateaus, the joint's Kp, Kd and Ki are
raised together ×``KD_STEP`` (raising Kd alone leaves a lightly damped integral mode that
outlasts a plateau) and the probe is repeated, up to Kd = ``KD_DT_LIMIT`` J/dt (the sampled
velocity loop's pole 1 − Kd dt/J leaves the unit circle at 2 J/dt; measured on the plant,
the velocity ripple from amplified sensor noise already grows above ~2 J/dt). Only
measured q, q̇ and the model's J are used; the probe is a tuning step, not part of the
identification log.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bcfe_tools.identify.design import SweepDesign, velocity_profile
from bcfe_tools.identify.segments import find_plateaus

KD_STEP = 1.5  # [-] factor per failed probe
KD_DT_LIMIT = 2.0  # [-] largest Kd = KD_DT_LIMIT J/dt
MIN_COVERAGE = 0.4  # [-] share of a probe speed's ticks that detected plateaus must cover


class PlateauLoop:
    """PID of the swept joint k, PD of the others, gravity and feed-forward from the model:
        τ = g(q) + Kp e + Kd ė;   τ_k += Ki ∫e_k dt + J_kk q̈_ref
    with the integral mirrored (I → −I) at every reversal of the reference velocity.

    Args: kp, kd [N m/rad, N m s/rad] (n,); ki [N m/(rad s)] and jk [kg m²] of joint k;
    gravity: q [rad] (n,) -> g(q) [N m] (n,).
    """

    def __init__(self, k: int, kp: np.ndarray, kd: np.ndarray, ki: float, jk: float, gravity) -> None:
        self.k, self.kp, self.kd, self.ki, self.jk, self.gravity = k, kp, kd, ki, jk, gravity
        self.base = (float(kp[k]), float(kd[k]), float(ki))
        self.gain = 1.0
        self.integ, self.prev_dir = 0.0, 0.0

    def set_gain(self, r: float) -> None:
        """Scale joint k's Kp, Kd and Ki together by ``r`` [-] from their initial values (the
        PID tuned as for an r times heavier joint: the same well-damped pole pattern, ×r damping)."""
        k = self.k
        self.gain = float(r)
        self.kp[k], self.kd[k], self.ki = (r * g for g in self.base)
        self.integ, self.prev_dir = 0.0, 0.0

    def torque(self, m, q_ref: np.ndarray, dq_ref: float, ddq_ref: float, dt: float) -> np.ndarray:
        """Command [N m] (n,) for measurement ``m`` and joint k's reference (q_ref holds all joints)."""
        k = self.k
        e = q_ref - m.q
        de = -m.dq
        de[k] += dq_ref
        d = np.sign(dq_ref)
        if d != 0 and self.prev_dir != 0 and d != self.prev_dir:
            self.integ = -self.integ
        self.prev_dir = d if d != 0 else self.prev_dir
        self.integ += self.ki * e[k] * dt
        tau = self.gravity(m.q) + self.kp * e + self.kd * de
        tau[k] += self.integ + self.jk * ddq_ref
        return tau


@dataclass(frozen=True)
class DampingCheck:
    """Result of the damping check of one joint.

    Attributes: gain: factor on joint k's PID gains chosen [-]; kd: the velocity gain that
    gives [N m s/rad]; trials: (Kd [N m s/rad], smallest plateau coverage over the probe
    speeds [-]) per probe run; accepted: the last probe's
    slow speeds were all accepted as plateaus; ticks: control ticks spent.
    """

    gain: float
    kd: float
    trials: tuple[tuple[float, float], ...]
    accepted: bool
    ticks: int


def probe_reference(design: SweepDesign, v_limit: float, dt: float):
    """Probe velocity reference (:class:`~bcfe_tools.identify.design.Reference`, q relative
    to the start) at the ``design.probe_levels`` slowest speeds; level = speed index."""
    # the slowest speeds, and only those whose probe leg stays within a quarter of the
    # design's span (with --speeds 4 the fourth speed is 2.5 rad/s: 2.5 rad per leg)
    speeds = design.speeds(v_limit)[: design.probe_levels]
    speeds = speeds[speeds * design.probe_s / 2 <= design.span / 4] if np.any(speeds * design.probe_s / 2
                                                                               <= design.span / 4) else speeds[:1]
    leg = design.probe_s
    targets: list[tuple[float, float, int]] = [(0.0, 0.1, -1)]
    for i, v in enumerate(speeds):
        targets += [(v, leg / 2, i), (-v, leg, i), (v, leg / 2, i)]
    targets.append((0.0, 0.2, -1))
    return velocity_profile(targets, design.accel, dt)


def coverage(t: np.ndarray, q: np.ndarray, dq: np.ndarray, level: np.ndarray) -> np.ndarray:
    """Per probe speed level, the share [-] of its ticks inside detected plateaus' steady parts."""
    inside = np.zeros(t.shape[0], dtype=bool)
    for p in find_plateaus(t, q, dq):
        inside[p.steady:p.stop] = True
    levels = np.unique(level[level >= 0])
    return np.array([inside[level == lv].mean() for lv in levels])


def check_damping(plant, m, loop: PlateauLoop, design: SweepDesign, v_limit: float, q_hold: np.ndarray,
                  progress=None, ticks=None):
    """Run the probe on ``plant`` from measurement ``m`` (joint k at rest at ``q_hold[k]``),
    raising ``loop.kd[k]`` until every probe speed is accepted. Sets ``loop.kd[k]`` to the
    chosen gain and returns (DampingCheck, last measurement). ``progress(label, ticks)`` is
    called now and then. ``ticks``: the :class:`~bcfe_tools.identify.ticks.SweepTicks` that
    runs the probes (default: the compiled loop with ``loop.gravity``)."""
    from bcfe_tools.identify.ticks import PID, Record, SweepTicks

    k, dt = loop.k, plant.dt
    if design.probe_levels <= 0:
        return DampingCheck(loop.gain, float(loop.kd[k]), (), True, 0), m
    ticks = SweepTicks(plant, loop, loop.gravity) if ticks is None else ticks
    ref = probe_reference(design, v_limit, dt)
    qref = q_hold[k] + ref.q
    r_cap = max(KD_DT_LIMIT * loop.jk / dt / loop.base[1], 1.0)
    trials: list[tuple[float, float, float]] = []
    done = 0
    r = 1.0
    T = ref.q.shape[0]
    rec = Record.empty(T, plant.n)
    while True:
        loop.set_gain(r)
        label = f"damping check (Kd {loop.kd[k]:.3g} N m s/rad)"
        m = ticks.run(PID, m, q_hold.copy(), qref, rec, dqref=ref.dq, ddqref=ref.ddq,
                      on_block=None if progress is None else (lambda j: progress(label, done + j)))
        done += T
        worst = float(np.min(coverage(rec.t, rec.q[:, k].copy(), rec.dq[:, k].copy(), ref.level)))
        trials.append((r, float(loop.kd[k]), worst))
        if worst >= MIN_COVERAGE or r >= r_cap * (1 - 1e-9):
            break
        r = min(r * KD_STEP, r_cap)
    accepted = trials[-1][2] >= MIN_COVERAGE
    best = trials[-1] if accepted else max(trials, key=lambda x: x[2])
    loop.set_gain(best[0])
    return DampingCheck(best[0], best[1], tuple((kd, c) for _, kd, c in trials), accepted, done), m
