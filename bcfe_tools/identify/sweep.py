"""Run the sweep protocol (:mod:`.design`) on the simulated robot and log it.

The controller sees only the plant's measurements (q, q̇) and the rigid-body model:
    τ = g(q) + J_jj q̈_ref + Kp (q_ref − q) + Kd (q̇_ref − q̇) + Ki ∫(q_ref − q) dt
for the swept joint (PID with bandwidth ω: Kp = 3Jω², Kd = 3ω max(J, 0.2 kg m²), Ki = Jω³,
where J is the model's M_jj at the pose; :class:`.tuning.PlateauLoop`) and a PD plus
gravity for the joints held at the pose. The integral, which ends up carrying the friction,
is mirrored (I → −I) whenever the reference reverses, so plateaus after a reversal settle
quickly. A damping check (:func:`.tuning.check_damping`) first raises the swept joint's
gains where its slowest plateaus stick-slip; it is not logged, the sweep's facts
(``Log.sweep``) record the gains used.
Joints are independent experiments, each from a reset at the pose with its own seed, so
they run in parallel processes; their logs are joined in order. Each phase's ticks (law,
plant step, log rows) run in compiled blocks (:mod:`.ticks`, :mod:`._sweep_loop`).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from bcfe_tools.control.checks import gains_for_rate
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import ModelError
from bcfe_tools.identify.design import (MIN_SWEEP_SPAN, Reference, SweepDesign, centre_offsets, plateau_reference,
                                        return_move, torque_ramp, warmup_reference)
from bcfe_tools.identify._sweep_loop import Gravity
from bcfe_tools.identify.log import JointLog, Log, concat_logs
from bcfe_tools.identify.ticks import PD, PID, RELEASE, Record, SweepTicks
from bcfe_tools.identify.tuning import PlateauLoop, check_damping, probe_reference

Progress = Callable[[str, str, int, int], None]  # (joint, label, ticks done, ticks total)
KD_INERTIA_FLOOR = 0.2  # [kg m²]
KD_FLOOR_DT = 0.5  # [-] the floor's Kd is at most this × J/dt


def joint_seed(seed: int, k: int) -> int:
    """Plant seed of joint ``k``'s experiment, derived from the run's seed."""
    return int(np.random.SeedSequence([int(seed), int(k)]).generate_state(1)[0])


def default_pose(robot) -> np.ndarray:
    """q = 0 clipped into the joint ranges (upright for the Indy7: straight arm, no gravity
    load on any joint at the centre of its sweep)."""
    return np.clip(np.zeros(robot.n), robot.lower, robot.upper)


#: joint k keeps q = 0 (clipped) as its sweep pose when its gravity torque there is at most
#: this fraction of its effort limit (upright at the sweep centre, as every Indy7 joint)
UPRIGHT_FRACTION = 0.01
#: least distance [rad] from the sweep pose to joint k's limits: the margin (0.05), half the
#: speed changes' travel (0.35) and half of MIN_SWEEP_SPAN (:func:`.design.centre_offsets`)
SWEEP_ROOM = 0.45


def sweep_pose(robot, rb: RigidBody, k: int) -> np.ndarray:
    """The pose [rad] (n,) joint k is swept from: q = 0 clipped when joint k is upright there
    (:data:`UPRIGHT_FRACTION`), else the gravity-chosen pose of :func:`.pose.joint_pose`
    (the UR5's shoulder at q = 0 holds its horizontal upper arm: 59 of 150 N m). q = 0
    clipped is not used either where it leaves joint k less than SWEEP_ROOM to a limit (a
    range such as the Kinova's [0.82, 5.46] rad clips q = 0 onto its end)."""
    q0 = default_pose(robot)
    eff = robot.effort_limit[k] if np.isfinite(robot.effort_limit[k]) else 100.0
    room = min(robot.upper[k] - q0[k], q0[k] - robot.lower[k])
    if abs(rb.gravity(q0)[k]) <= UPRIGHT_FRACTION * eff and room >= SWEEP_ROOM:
        return q0
    from bcfe_tools.identify.pose import joint_pose

    return joint_pose(robot, k, rb).q


def gravity_free(robot, rb: RigidBody, k: int, pose: np.ndarray, lo: float, hi: float, limit: float) -> bool:
    """True when joint k's gravity torque stays below ``limit`` [N m] for q_k in [lo, hi]."""
    q = pose.copy()
    worst = 0.0
    for x in np.linspace(lo, hi, 25):
        q[k] = x
        worst = max(worst, abs(rb.gravity(q)[k]))
    return worst <= limit


def _plateaus_within_range(design: SweepDesign, v_lim: float, dt: float, span: float, centre: float,
                           lo: float, hi: float, margin: float = 0.05) -> Reference:
    """The speed series about ``centre`` [rad], as relative positions, inside
    [lo + margin, hi − margin]. The speed changes add travel beyond ``span`` (the series
    drifts toward the first direction), so the excursion is measured on the built reference;
    if it leaves the range, the series is centred on ``centre`` and ``span`` shrunk until it
    fits: a sweep that ran into the joint's end stop would log the stop's impact as friction."""
    def fits(q):
        return centre + q.min() >= lo + margin and centre + q.max() <= hi - margin

    r = plateau_reference(design, v_lim, dt, span)
    if fits(r.q):
        return r
    while True:
        r = plateau_reference(design, v_lim, dt, span)
        q = r.q - (r.q.max() + r.q.min()) / 2
        if fits(q) or span < 0.05:
            return Reference(q=q, dq=r.dq, ddq=r.ddq, level=r.level)
        span *= 0.85


def joint_reference(robot, rb: RigidBody, k: int, pose: np.ndarray, design: SweepDesign, dt: float):
    """The plateau part of joint k's sweep: the speed series about each centre, joined by
    minimum-jerk transits. Returns (Reference with absolute q [rad], centres [rad])."""
    lo, hi, v_lim = robot.lower[k], robot.upper[k], robot.velocity_limit[k]
    lo_f = lo if np.isfinite(lo) else pose[k] - np.pi - 0.5
    hi_f = hi if np.isfinite(hi) else pose[k] + np.pi + 0.5
    offs, span = centre_offsets(design, lo_f, hi_f, pose[k], multi=True)
    if len(offs) > 1:
        reach = (pose[k] + offs[0] - span / 2, pose[k] + offs[-1] + span / 2)
        limit = design.gravity_free * (robot.effort_limit[k] if np.isfinite(robot.effort_limit[k]) else 100.0)
        if not gravity_free(robot, rb, k, pose, reach[0], reach[1], limit):
            offs, span = centre_offsets(design, lo_f, hi_f, pose[k], multi=False)
    if not span >= MIN_SWEEP_SPAN:
        raise ModelError(
            f"{robot.path}: joint '{robot.joint_names[k]}' cannot be swept: its range [{lo:.4g}, {hi:.4g}] rad "
            f"leaves {max(span, 0.0):.3g} rad of travel about the sweep pose {pose[k]:.4g} rad, and the plateau "
            f"sweep needs {MIN_SWEEP_SPAN:g} rad plus 0.05 rad margins and 0.35 rad each side for the speed changes "
            "(identify the other joints with --joints, or sweep from another --pose)")
    parts, pos = [], pose[k]

    def move_to(start):
        if abs(start - pos) > 1e-9:
            dur = max(1.0, 1.5 * abs(start - pos))
            mv = return_move(pos, start, dur, dt)
            parts.append(Reference(q=mv, dq=np.gradient(mv, dt), ddq=np.gradient(np.gradient(mv, dt), dt),
                                   level=np.full(mv.shape[0], -1)))

    series = [(c, _plateaus_within_range(design, v_lim, dt, span, c, lo_f, hi_f)) for c in pose[k] + offs]
    for run in range(2 if design.warmup > 0 else 1):  # cold, then (with a warm-up) hot
        if run == 1:
            amp = max(min(span / 2, hi_f - pose[k] - 0.1, pose[k] - lo_f - 0.1), 0.1)
            move_to(pose[k])
            pos = pose[k]
            parts.append(warmup_reference(design, v_lim, pose[k], amp, dt))
        for c, r in series:
            move_to(c + r.q[0])
            parts.append(Reference(q=c + r.q, dq=r.dq, ddq=r.ddq, level=r.level))
            pos = c + r.q[-1]
    ref = Reference(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("q", "dq", "ddq", "level")))
    return ref, pose[k] + offs


def check_sweepable(robot, ks: list[int], design: SweepDesign, pose: np.ndarray | None, dt: float) -> None:
    """Build every joint's plateau reference (at its sweep pose, or ``pose`` [rad]) before any
    sweep runs: ModelError naming the first joint whose range cannot hold the design."""
    rb = RigidBody(robot)
    for k in ks:
        p = sweep_pose(robot, rb, k) if pose is None else np.asarray(pose, float)
        joint_reference(robot, rb, k, p, design, dt)


def _ramp_to(ticks: SweepTicks, m, k: int, q_ref: np.ndarray, target: float, dt: float):
    """Move joint k from where it is to ``target`` [rad] (minimum jerk, ≥ 0.5 s, 1.5 s/rad),
    then hold 0.3 s, under PD + gravity; not logged. Returns the last measurement."""
    dist = abs(target - m.q[k])
    move = np.concatenate([return_move(m.q[k], target, max(0.5, 1.5 * dist), dt),
                           np.full(int(round(0.3 / dt)), target)])
    return ticks.run(PD, m, q_ref, move, Record.empty(move.shape[0], q_ref.shape[0]))


#: a plateau settles when no sample exceeds SPEED_LIMIT_MARGIN × the velocity limit and, at
#: reference speeds of at least SETTLE_MIN_SPEED, its measured mean velocity (second half)
#: is within SETTLE_TOLERANCE of the reference (slower plateaus may stick-slip: the damping
#: check and the plateau detector handle those)
SETTLE_TOLERANCE = 0.25
SETTLE_MIN_SPEED = 0.05  # [rad/s]
SPEED_LIMIT_MARGIN = 1.05


def unsettled_levels(ref: Reference, dq: np.ndarray, v_limit: float) -> list[float]:
    """Reference speeds [rad/s] of the levels with a plateau that did not settle: its
    measured velocity ``dq`` [rad/s] (ticks of ``ref``) off the reference by more than
    :data:`SETTLE_TOLERANCE` on average over the plateau's second half, or beyond the
    joint's velocity limit (a wound-up loop racing at 8–10 rad/s on a 3.15 rad/s joint)."""
    on = (ref.level >= 0) & (np.abs(ref.dq) > 0) & (np.abs(np.gradient(ref.dq)) < 1e-12)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
    bad: list[float] = []
    for a, b in zip(edges[::2], edges[1::2]):
        v = float(ref.dq[a])
        half = dq[(a + b) // 2:b]
        fast = np.isfinite(v_limit) and np.abs(dq[a:b]).max() > SPEED_LIMIT_MARGIN * v_limit
        off = abs(v) >= SETTLE_MIN_SPEED and half.size and abs(half.mean() - v) > SETTLE_TOLERANCE * abs(v)
        if off or fast:
            if abs(v) not in bad:
                bad.append(abs(v))
    return sorted(bad)


def sweep_joint(robot, profile, k: int, design: SweepDesign, seed: int, pose: np.ndarray | None = None,
                progress: Progress | None = None, rate_hz: float | None = None, loop_mode: str = "compiled") -> Log:
    """Sweep joint ``k`` on a fresh :class:`~bcfe_tools.plant.Plant` and return its log.

    ``rate_hz``: the sweep loop's (and the log's) rate [Hz], an integer fraction of the
    plant's step rate (ConfigError otherwise); None: the plant's own step rate.
    ``loop_mode``: ``compiled`` (blocks of ticks in one compiled call each, where the plant
    and the model allow it) or ``python``, the same numbers (:mod:`.ticks`)."""
    from bcfe_tools.plant import Plant  # the simulated robot: the only place a profile is used

    plant = Plant(robot, profile, seed=joint_seed(seed, k), rate_hz=rate_hz)
    dt, n, name = plant.dt, robot.n, robot.joint_names[k]
    rb = RigidBody(robot)
    pose = sweep_pose(robot, rb, k) if pose is None else np.asarray(pose, float)
    J = rb.mass_matrix(pose).diagonal()
    w = design.bandwidth
    kp = 3 * J * w ** 2
    # velocity gain on at least KD_INERTIA_FLOOR: light joints (wrist, J ~ 0.1 kg m²) limit-cycle
    # at low speed with Kd = 3Jω (measured on the plant: velocity ripple 60 % → 8 % at 5 mrad/s);
    # the floor stops at KD_FLOOR_DT J/dt, inside the sampled loop's limit 2 J/dt (URDF arms
    # without rotor inertia: the Panda's last joint has J = 0.007 kg m²)
    kd = np.maximum(3 * J * w, np.minimum(3 * KD_INERTIA_FLOOR * w, KD_FLOOR_DT * J / dt))
    # a slow control rate caps the damper: dt·Kd/J ≤ 0.8 keeps its sampled pole real and
    # positive (the NRIC rule, with 1/γ² = 0); unchanged at ≥ 1 kHz with the default bandwidth
    kd = gains_for_rate(kd, np.inf, J, 1.0 / dt)
    kd_base = kd[k]
    ki = J[k] * w ** 3
    ref, centres = joint_reference(robot, rb, k, pose, design, dt)
    q_ref = pose.copy()
    q_ref[k] = ref.q[0]
    n_plateau = ref.q.shape[0]
    n_back = int(round(max(1.0, 1.5 * abs(ref.q[-1] - pose[k])) / dt))
    n_settle = int(round(0.5 / dt))
    n_ramp = torque_ramp(1.0, design.ramp_s, dt).shape[0]
    total = n_plateau + n_back + n_settle + n_ramp
    rec = Record.empty(total, n)
    m = plant.reset(q_ref)
    grav = Gravity.of(rb) or rb.gravity  # g(q) of the numba rigid-body terms, which the compiled loop runs
    loop = PlateauLoop(k, kp, kd, ki, J[k], grav)
    ticks = SweepTicks(plant, loop, grav, mode=loop_mode)
    n_probe = probe_reference(design, robot.velocity_limit[k], dt).q.shape[0] if design.probe_levels > 0 else 0

    def probe_progress(label, done):  # the time left assumes one more probe, then the sweep
        if progress is not None:
            progress(name, label, done, (done // max(n_probe, 1) + 1) * n_probe + total)

    check, m = check_damping(plant, m, loop, design, robot.velocity_limit[k], q_ref.copy(), probe_progress, ticks)
    m = _ramp_to(ticks, m, k, q_ref, ref.q[0], dt)  # no step into the sweep
    loop.set_gain(loop.gain)  # fresh integral for the plateaus
    # which centre each tick belongs to: a new centre starts where the speed level drops back
    centre_of = np.cumsum(np.concatenate([[0], (np.diff(np.maximum.accumulate(ref.level)) == 0)
                                          & (np.diff(ref.level) < -1)]))
    label = ""

    def report(i0):  # progress before tick i0 + j of the phase starting at tick i0
        def on_block(j):
            nonlocal label
            i = i0 + j
            if i < n_plateau and ref.level[i] >= 0:
                where = f"centre {centre_of[i] + 1}/{len(centres)}, " if len(centres) > 1 else ""
                label = f"{where}plateau {ref.level[i] + 1}/{design.n_speeds} ({abs(ref.dq[i]):.3g} rad/s)"
            elif i >= n_plateau:
                label = "presliding"
            progress(name, label, check.ticks + i, check.ticks + total)
        return None if progress is None else on_block

    # constant-velocity plateaus, |τ_k − g_k| kept for the breakaway estimate of the ramp
    low = np.zeros(n_plateau)
    m = ticks.run(PID, m, q_ref, ref.q, rec, dqref=ref.dq, ddqref=ref.ddq, aux=low, on_block=report(0))
    back = return_move(m.q[k], pose[k], n_back * dt, dt)  # back to the pose, settle, then release
    m = ticks.run(PD, m, q_ref, back, rec, row0=n_plateau, on_block=report(n_plateau))
    m = ticks.run(PD, m, q_ref, np.full(n_settle, q_ref[k]), rec, row0=n_plateau + n_back,
                  on_block=report(n_plateau + n_back))
    n_low = max(np.argmax(ref.level >= 2), 1)  # ticks of the two slowest levels
    sel = (np.abs(ref.dq[:n_low]) > 0) & (ref.level[:n_low] >= 0)
    amp = design.presliding_level * float(np.median(low[:n_low][sel])) if sel.any() else 0.0
    ramp = torque_ramp(amp, design.ramp_s, dt)
    # presliding: joint k released, gravity-compensated, torque ramp
    m = ticks.run(RELEASE, m, q_ref, ramp, rec, row0=n_plateau + n_back + n_settle, ramp=ramp,
                  on_block=report(n_plateau + n_back + n_settle))
    if progress is not None:
        progress(name, label, check.ticks + total, check.ticks + total)
    T, Q, DQ, TAU, TEMP = rec
    bad = plant.sim_warnings()
    if bad:  # MuJoCo reset the state: the log holds jumps, not friction
        from bcfe_tools.errors import SimulationError

        raise SimulationError(f"joint '{name}': the simulated sweep went unstable (MuJoCo "
                              + ", ".join(f"{w} ×{c}" for w, c in bad.items())
                              + "; it then resets the state): no friction can be identified from it")
    unsettled = unsettled_levels(ref, DQ[:n_plateau, k], robot.velocity_limit[k])
    joints = {nm: JointLog(q=Q[:, j], dq=DQ[:, j], tau=TAU[:, j], temp=TEMP[:, j])
              for j, nm in enumerate(robot.joint_names)}
    facts = {"gain": float(check.gain), "kd": float(check.kd), "kd_base": float(kd_base),
             "damping_trials": [[float(a), float(b)] for a, b in check.trials],
             "damping_accepted": bool(check.accepted),
             "unsettled_speeds": [float(v) for v in unsettled]}
    return Log(t=T, joints=joints, sweep={name: facts})


def _sweep_job(job) -> Log:
    """One joint's sweep (a :func:`~bcfe_tools.parallel.parallel_map` job, here or in a worker)."""
    from bcfe_tools.parallel import report
    from bcfe_tools.robot import load_robot

    robot, profile, k, design, seed, pose, rate_hz = job
    robot = load_robot(robot) if isinstance(robot, str) else robot
    return sweep_joint(robot, profile, k, design, seed, pose,
                       progress=lambda _joint, label, done, total: report(done, total, label), rate_hz=rate_hz)


def run_sweeps(robot, profile, joints: list[str], design: SweepDesign, seed: int, workers: int = 2,
               pose: np.ndarray | None = None, progress: Progress | None = None,
               rate_hz: float | None = None) -> Log:
    """Sweep each joint of ``joints`` (names, model order kept) and join their logs.

    ``workers`` > 1 runs joints in that many processes; ``progress`` is called in this
    process with (joint, label, ticks done, ticks total). ``rate_hz``: the sweep loop's
    rate [Hz] (:func:`sweep_joint`; checked against the plant before any sweep).
    """
    from bcfe_tools.parallel import parallel_map
    from bcfe_tools.plant.plant import check_profile_fits

    check_profile_fits(robot, profile, rate_hz)

    ks = [robot.joint_index(j) for j in joints]
    names = [robot.joint_names[k] for k in ks]
    check_sweepable(robot, ks, design, pose, 1.0 / rate_hz if rate_hz else profile.dt)
    # workers load the robot by name or path; in this process the loaded one is used
    from bcfe_tools.paths import bundled_robots

    robot_arg = robot if workers <= 1 or len(ks) == 1 else (robot.name if robot.name in bundled_robots()
                                                            else str(robot.path))
    tick = None if progress is None else (lambda i, done, total, label: progress(names[i], label, done, total))
    logs = parallel_map(_sweep_job, [(robot_arg, profile, k, design, seed, pose, rate_hz) for k in ks],
                        workers=workers, label="joint sweep", progress=tick)
    return _checked(concat_logs(logs))


def _checked(log: Log) -> Log:
    """FitError for the first joint whose sweep plateaus did not settle: reported, not fitted."""
    from bcfe_tools.errors import FitError

    for name, facts in (log.sweep or {}).items():
        bad = facts.get("unsettled_speeds") or []
        if bad:
            raise FitError(f"joint '{name}': the sweep plateaus at {', '.join(f'{v:.3g}' for v in bad)} rad/s did not "
                           "settle (measured velocity off the reference by > 25 % or beyond the velocity limit); "
                           "not fitted — use fewer/slower --speeds or a longer --plateau-s")
    return log
