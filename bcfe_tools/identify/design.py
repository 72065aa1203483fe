"""The sweep protocol on the simulated robot: one joint at a time (docs/identify.md).

For the swept joint, a reference velocity made of constant-velocity plateaus at
``n_speeds`` log-spaced speeds from ``v_min`` to ``v_max_frac`` × the joint's velocity limit,
each speed run forward, back and forward again (half, full, half plateau) around the pose so
that the joint stays within ``span`` of the pose; transitions at ``accel`` [rad/s²]. Then a
presliding test: the joint is released from its position loop, gravity-compensated, and a
slow torque ramp 0 → +A → 0 → −A → 0 is applied, A = ``presliding_level`` × the friction
measured on the slowest plateaus (a breakaway estimate from the run's own data).
Before the plateaus, a damping check (:mod:`.tuning`) sets the joint's velocity gain.
With ``warmup`` > 0 the plateau series runs twice: cold, then — after ``warmup`` seconds of
fast oscillation that heat the motor (:func:`warmup_reference`) — hot, so the log spans a
temperature range for the temperature fit (:mod:`.temperature`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SweepDesign:
    """Parameters of the sweep of one joint (SI units).

    Attributes:
        n_speeds: speeds per direction (≥ 2); v_min [rad/s]; v_max_frac [-] of the velocity limit.
        plateau_s: duration of a full plateau at low speed [s]; span: largest travel of a
            full plateau [rad] (limits the duration at high speed).
        accel: reference acceleration at speed changes [rad/s²].
        presliding_level: ramp amplitude as a fraction of the breakaway estimate [-].
        ramp_s: duration of each of the four legs of the torque ramp [s].
        bandwidth: position-loop bandwidth ω of the sweep controller [rad/s].
        centres: the whole speed series is repeated about this many centres spaced 2π/centres
            apart (position-dependent friction, e.g. reducer ripple, then averages out over an
            output revolution) — only for joints whose gravity torque stays below
            ``gravity_free`` × their effort limit over that range (load-dependent friction
            would otherwise bias the fit more than ripple); other joints use the pose only.
        probe_levels: slowest speeds run in the damping check before the sweep (0: none);
            probe_s: duration of a full probe leg [s] (:mod:`.tuning`).
        warmup: duration [s] of the warm-up between a cold and a hot run of the plateau
            series (0: one run, no warm-up).
    """

    n_speeds: int = 12
    v_min: float = 0.005
    v_max_frac: float = 0.8
    plateau_s: float = 1.2
    span: float = 2.0
    accel: float = 10.0
    presliding_level: float = 0.8
    ramp_s: float = 1.5
    bandwidth: float = 80.0
    centres: int = 3
    gravity_free: float = 0.05
    probe_levels: int = 4
    probe_s: float = 2.0
    warmup: float = 0.0

    def speeds(self, v_limit: float) -> np.ndarray:
        """The plateau speeds [rad/s] (n_speeds,), ascending."""
        v_max = self.v_max_frac * (v_limit if np.isfinite(v_limit) else 2.0)
        return np.geomspace(self.v_min, max(v_max, 2 * self.v_min), self.n_speeds)


@dataclass(frozen=True)
class Reference:
    """Reference trajectory of the swept joint, arrays (T,) at the control period.

    Attributes: q [rad] (relative to the pose), dq [rad/s], ddq [rad/s²];
    level: index of the speed level at each tick (−1 during transitions to rest).
    """

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    level: np.ndarray


def velocity_profile(targets: list[tuple[float, float, int]], accel: float, dt: float) -> Reference:
    """Rate-limited velocity through (target [rad/s], hold [s], level) segments."""
    v, out_v, out_l = 0.0, [], []
    for target, hold, level in targets:
        n_ramp = int(np.ceil(abs(target - v) / (accel * dt)))
        if n_ramp:
            out_v.append(np.linspace(v, target, n_ramp + 1)[1:])
            out_l.append(np.full(n_ramp, level))
        n_hold = int(round(hold / dt))
        out_v.append(np.full(n_hold, target))
        out_l.append(np.full(n_hold, level))
        v = target
    dq = np.concatenate(out_v)
    q = np.cumsum(dq) * dt
    ddq = np.gradient(dq, dt)
    return Reference(q=q, dq=dq, ddq=ddq, level=np.concatenate(out_l).astype(int))


def plateau_reference(design: SweepDesign, v_limit: float, dt: float, span: float | None = None) -> Reference:
    """The plateau part of one joint's sweep about one centre, ending at rest near its start."""
    span = design.span if span is None else span
    targets: list[tuple[float, float, int]] = [(0.0, 0.3, -1)]
    for k, v in enumerate(design.speeds(v_limit)):
        full = min(design.plateau_s, span / v)
        targets += [(v, full / 2, k), (-v, full, k), (v, full / 2, k)]
    targets.append((0.0, 0.3, -1))
    return velocity_profile(targets, design.accel, dt)


def centre_offsets(design: SweepDesign, lower: float, upper: float, pose: float, multi: bool) -> tuple[np.ndarray, float]:
    """Centres of the speed series (offsets from the pose, [rad]) and the span [rad] that
    keeps every plateau inside the joint range [lower, upper] with a 0.05 rad margin. The
    centres spaced 2π/``design.centres`` are used only where each leaves room for a span of
    at least :data:`MIN_SWEEP_SPAN`; otherwise the series runs about the pose alone."""
    if not multi or design.centres <= 1:
        offs = np.zeros(1)
    else:
        step = 2 * np.pi / design.centres
        offs = (np.arange(design.centres) - (design.centres - 1) / 2) * step
    room = np.min(np.minimum(upper - (pose + offs), (pose + offs) - lower)) - 0.05
    if 2 * room - SPEED_CHANGE_TRAVEL < MIN_SWEEP_SPAN:  # too little room at some centre: sweep about the pose only
        offs = np.zeros(1)
        room = min(upper - pose, pose - lower) - 0.05
    return offs, float(min(design.span, 2 * room - SPEED_CHANGE_TRAVEL))


#: Least travel [rad] of a speed series: below it the plateaus would last no control tick
#: at the faster speeds (a gripper finger's or a nearly locked joint's range)
MIN_SWEEP_SPAN = 0.1
#: Travel [rad] the speed changes of a series add beyond its span (0.35 each side)
SPEED_CHANGE_TRAVEL = 0.7


def warmup_reference(design: SweepDesign, v_limit: float, centre: float, amplitude: float, dt: float) -> Reference:
    """The warm-up: q = centre + A sin(ω t) for ``design.warmup`` seconds [rad], peak speed
    A ω = ``v_max_frac`` × the velocity limit (the sweep's fastest plateau), A = ``amplitude``
    [rad]; whole periods, so it starts and ends at the centre at peak speed — entered and
    left through a 1-s envelope ramp of A ω t. Friction and copper losses heat the motor."""
    v = design.v_max_frac * (v_limit if np.isfinite(v_limit) else 2.0)
    w = v / amplitude
    periods = max(int(np.ceil(design.warmup * w / (2 * np.pi))), 1)
    t = np.arange(int(round(periods * 2 * np.pi / w / dt))) * dt
    env = np.clip(np.minimum(t, t[-1] - t) / 1.0, 0, 1)
    env = env * env * (3 - 2 * env)
    q = centre + env * amplitude * np.sin(w * t)
    dq = np.gradient(q, dt)
    return Reference(q=q, dq=dq, ddq=np.gradient(dq, dt), level=np.full(t.size, -1))


def return_move(q_from: float, q_to: float, duration: float, dt: float) -> np.ndarray:
    """Minimum-jerk position move [rad] (duration/dt,) from ``q_from`` to ``q_to``."""
    s = np.linspace(0.0, 1.0, max(int(round(duration / dt)), 2))
    return q_from + (q_to - q_from) * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)


def torque_ramp(amplitude: float, ramp_s: float, dt: float, hold_s: float = 0.3) -> np.ndarray:
    """The presliding torque ramp 0 → +A → 0 → −A → 0, then a hold at 0 [N m]."""
    n = int(round(ramp_s / dt))
    legs = [np.linspace(0, amplitude, n), np.linspace(amplitude, 0, n),
            np.linspace(0, -amplitude, n), np.linspace(-amplitude, 0, n), np.zeros(int(round(hold_s / dt)))]
    return np.concatenate(legs)
