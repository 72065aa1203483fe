"""From a log to fitted friction models: the identification pipeline, data only.

    log → friction samples (τ − RNEA) → plateaus → plateau points → static and LuGre
    steady-state fits → presliding segments → σ0, σ1 fit → :class:`JointIdentification`
"""
from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from bcfe_tools.errors import FitError, LogError
from bcfe_tools.identify.fit_presliding import fit_presliding
from bcfe_tools.identify.fit_steady import (both_directions, fit_lugre_steady, fit_other_models, fit_static,
                                           static_curve)
from bcfe_tools.identify.identifiability import (ParameterReport, assess_lugre, assess_model, assess_static,
                                                 one_direction_flags, stribeck_resolved)
from bcfe_tools.identify.log import Log
from bcfe_tools.identify.pose_bias import TYPICAL_LOAD_COEFF, TYPICAL_RIPPLE, pose_bias
from bcfe_tools.identify.results import Identification, JointIdentification
from bcfe_tools.identify.samples import FrictionSamples, friction_samples, plateau_point
from bcfe_tools.identify.segments import PlateauScan, find_presliding, scan_plateaus, steady_share

MIN_TRAVEL = 0.02  # [rad] a joint whose position spans less does not move (for identification)
MIN_MOVING_S = 0.5  # [s] ... nor one faster than MOVING_SPEED for less time than this
MOVING_SPEED = 0.02  # [rad/s] (q̇ averaged over 20 ms)
PLATEAU_SHARE = 0.55  # auto: plateaus hold at least this share of the continuous motion (segments.steady_share)


def joint_moves(t: np.ndarray, q: np.ndarray, dq: np.ndarray) -> tuple[bool, str]:
    """(moves, how much): the joint travels at least ``MIN_TRAVEL`` and spends at least
    ``MIN_MOVING_S`` faster than ``MOVING_SPEED`` (q̇ averaged over 20 ms)."""
    from bcfe_tools.identify.segments import time_average

    travel = float(np.max(q) - np.min(q))
    fast = np.abs(time_average(t, dq, 0.02)) > MOVING_SPEED
    dts = np.diff(t, append=t[-1])
    moving_s = float(np.sum(dts[fast]))
    how = f"travel {travel:.3g} rad, {moving_s:.3g} s faster than {MOVING_SPEED:g} rad/s"
    return travel >= MIN_TRAVEL and moving_s >= MIN_MOVING_S, how


def _method_choice(scans: dict[str, PlateauScan], shares: dict[str, float]) -> tuple[str, str]:
    """Auto mode's rule and its reason: plateaus when every fitted joint's log is a plateau
    experiment — at least MIN_POINTS accepted plateaus holding at least ``PLATEAU_SHARE`` of
    its continuous motion (:func:`.segments.steady_share`: plateaus joined by ramps or
    rests; the velocity peaks of an excitation that pass the flatness test one by one hold
    a small share) — else trajectory."""
    from bcfe_tools.identify.fit_steady import MIN_POINTS

    def table(names):
        return ", ".join(f"{n} {len(scans[n].plateaus)} plateaus, {100 * shares[n]:.0f} %" for n in names)

    short = [n for n in scans if shares[n] < PLATEAU_SHARE or len(scans[n].plateaus) < MIN_POINTS]
    if not short:
        return "plateaus", (f"auto: a plateau experiment — every joint has >= {MIN_POINTS} constant-velocity "
                            f"plateaus holding >= {100 * PLATEAU_SHARE:.0f} % of its continuous motion "
                            f"({table(scans)})")
    return "trajectory", (f"auto: not a plateau experiment — fewer than {MIN_POINTS} plateaus, or plateaus "
                          f"holding < {100 * PLATEAU_SHARE:.0f} % of the continuous motion ({table(short)}): "
                          f"velocity peaks of continuous motion are not plateaus, so friction is fitted along the "
                          f"whole motion")


def identify_joint(joint: str, s: FrictionSamples, scan: PlateauScan | None = None) -> JointIdentification:
    """Detect segments and fit both models for one joint's friction samples (plateau method);
    ``scan``: the plateau scan of these samples when already made (auto mode's decision)."""
    scan = scan_plateaus(s.t, s.q, s.dq) if scan is None else scan
    plateaus = scan.plateaus
    rejected = sum(not c.accepted for c in scan.candidates)
    if not plateaus:
        raise FitError(f"joint '{joint}': no constant-velocity plateau found in the log ({rejected} candidate(s) "
                       f"rejected, see --explain; hold the joint at several constant speeds, or use --method "
                       f"trajectory for continuous motion)")
    points = [plateau_point(s.friction[p.steady:p.stop], p.velocity) for p in plateaus]
    v = np.array([p.velocity for p in points])
    f = np.array([p.friction for p in points])
    warnings = []
    static = fit_static(v, f, joint)
    offset = 0.0 if static.offset is None else float(static.offset)
    if not both_directions(v):
        side = "positive" if v[0] > 0 else "negative"
        warnings.append(f"plateaus in the {side} direction only: the symmetric model is assumed "
                        f"(friction the same both ways) and no torque offset can be fitted: Fc is Fc plus the "
                        f"offset (flagged)")
    f_c = f - offset
    steady = fit_lugre_steady(v, f_c, joint)
    ok, hump_reason = stribeck_resolved(steady, v)
    if not ok:
        steady = fit_lugre_steady(v, f_c, joint, no_hump=True)
    # breakaway estimate: mean |friction| of the slowest plateaus, one per direction
    order = np.argsort(np.abs(v))
    slow = [np.abs(f_c[i]) for i in order[: max(2, len(order) // 6)]]
    breakaway = float(np.mean(slow))
    friction = s.friction - offset
    segs = find_presliding(s.t, s.dq, friction, breakaway, exclude=plateaus)
    pre = fit_presliding([(s.t[a.start:a.stop], s.q[a.start:a.stop], friction[a.start:a.stop]) for a in segs],
                         steady.params, joint) if segs else None
    others = fit_other_models(v, f_c, joint)
    params = {"static": assess_static(static, v, f), "lugre": assess_lugre(steady, pre, v, f_c, hump_reason if not ok else ""),
              **{m: assess_model(fit, v, f_c) for m, fit in others.items()}}
    if not both_directions(v):
        params = one_direction_flags(params, "positive" if v[0] > 0 else "negative")
    temp_fit = None
    lo_t, hi_t = TEMPERATURE_RANGE
    if s.temp is not None and not np.all((s.temp >= lo_t) & (s.temp <= hi_t)):
        bad = s.temp[~((s.temp >= lo_t) & (s.temp <= hi_t))]
        warnings.append(f"motor temperatures up to {bad[np.argmax(np.abs(bad))]:g} °C outside the plausible "
                        f"{lo_t:g} … {hi_t:g} °C (another unit?): no temperature fit")
    elif s.temp is not None:
        from bcfe_tools.identify.temperature import fit_temperature

        temps = np.array([float(np.mean(s.temp[p.steady:p.stop])) for p in plateaus])
        temp_fit = fit_temperature(v, f, temps, static.params)
    fits = {"static": static, "lugre": steady, **others}
    return JointIdentification(joint, s, plateaus, points, fits, pre, segs, scan=scan, offset=offset,
                               parameters=params, warnings=tuple(warnings), temperature=temp_fit)


def identify_log(log: Log, robot, pose: np.ndarray | None = None, workers: int = 1,
                 method: str = "auto", asymmetric: bool = False, load_coulomb: bool = False,
                 joints=None) -> Identification:
    """Identify the joints of ``log`` against ``robot``'s rigid-body model.

    Every logged joint's state (q, q̇, q̈) goes into the rigid-body model; ``joints`` are
    the joints fitted (default: every logged joint that moves, :func:`joint_moves`; a
    requested joint that does not move is refused). ``pose`` [rad] holds only model joints
    the log does not have.

    ``method``: "plateaus" (constant-velocity plateaus), "trajectory" (:mod:`.trajectory`:
    any motion, base inertial parameters identified with friction) or "auto"
    (:func:`_method_choice`; the choice and its reason are in the result). ``asymmetric``:
    also fit the per-direction static model (plateau points, or in trajectory mode the
    friction samples of each direction). ``load_coulomb``: trajectory mode's load-dependent
    Coulomb term (:func:`.trajectory.identify_trajectory`; ignored by the plateau method).

    Raises LogError for a log that does not fit the model and FitError (naming joint and
    model) for a fit that fails or lacks data.
    """
    for name in log.joint_names:
        if name not in robot.joint_names:
            raise LogError(f"{log.source or 'log'}: joint '{name}' is not in the model {robot.path.name}")
    if method not in ("auto", "plateaus", "trajectory"):
        raise FitError(f"unknown method '{method}' (expected auto, plateaus or trajectory)")
    where = f"{log.source}: " if log.source else ""
    moves = {n: joint_moves(log.t, log.joints[n].q, log.joints[n].dq) for n in log.joint_names}
    still = tuple(n for n in log.joint_names if not moves[n][0])
    if joints is not None:
        for n in joints:
            if n not in log.joints:
                raise LogError(f"{where}joint '{n}' is not in the log (it holds {', '.join(log.joint_names)})")
            if n in still:
                raise FitError(f"{where}joint '{n}' does not move in the log ({moves[n][1]}; at least "
                               f"{MIN_TRAVEL:g} rad and {MIN_MOVING_S:g} s are needed): its friction cannot be "
                               f"identified (its logged position is used in the model of the other joints)")
    fit = [n for n in robot.joint_names if n in log.joints and n not in still and (joints is None or n in joints)]
    still = still if joints is None else ()  # with --joints, the others were not asked for
    if not fit:
        raise FitError(f"{where}no joint moves in the log ("
                       + "; ".join(f"{n}: {moves[n][1]}" for n in log.joint_names)
                       + f"; a joint needs at least {MIN_TRAVEL:g} rad of travel and {MIN_MOVING_S:g} s of motion)")
    t0 = time.perf_counter()
    scans: dict[str, PlateauScan] = {}
    reason = f"--method {method}"
    if method == "auto":  # the scans made for the decision are the plateau method's (one scan per joint)
        scans = {n: scan_plateaus(log.t, log.joints[n].q, log.joints[n].dq) for n in fit}
        shares = {n: steady_share(log.t, log.joints[n].dq, sc) for n, sc in scans.items()}
        method, reason = _method_choice(scans, shares)
    if method == "trajectory":
        from bcfe_tools.identify.trajectory import identify_trajectory

        try:
            fitted, report = identify_trajectory(log, robot, pose, asymmetric=asymmetric, load_coulomb=load_coulomb,
                                                 joints=fit)
        except FitError as exc:
            raise FitError(f"{where}{exc}") from None
        t1 = time.perf_counter()
        fitted = {n: plausible_friction(r, robot, log.source) for n, r in fitted.items()}
        return Identification(robot=robot.name, joints=fitted, timings={"fits": t1 - t0}, method="trajectory",
                              inertial=report, method_reason=reason, still=still)
    samples = friction_samples(log, robot, pose)
    t1 = time.perf_counter()
    try:
        results = _identify_all(fit, samples, workers, scans)
    except FitError as exc:
        raise FitError(f"{where}{exc}") from None
    results = [plausible_friction(_sigma1_rule(r, robot, log, pose), robot, log.source) for r in results]
    if asymmetric:
        from bcfe_tools.identify.asymmetric import fit_asymmetric

        results = [fit_asymmetric(r) for r in results]
    results = [_load_warning(_share_warning(r, log), log) for r in results]
    t2 = time.perf_counter()
    return Identification(robot=robot.name, joints={r.joint: r for r in results},
                          timings={"friction_samples": t1 - t0, "fits": t2 - t1}, method="plateaus",
                          method_reason=reason, still=still)


#: Smallest plausible friction level (Fc + Fv1, static model) as a share of the joint's effort
#: limit: geared arms have 1–10 % (the Indy7 2.5–4.6 %); below this it is flagged.
MIN_FRICTION_SHARE = 1e-4
#: Plausible motor temperatures [°C] (the config's t_ref range): outside, no temperature fit.
TEMPERATURE_RANGE = (-40.0, 150.0)


def plausible_friction(r: JointIdentification, robot, source: str | None = None) -> JointIdentification:
    """The joint's fit checked against the robot model's effort limit (docs/reliability.md):
    a static friction level — the static model's largest |friction| over the log's speeds,
    Coulomb level included — above the effort limit is refused (FitError: the joint could
    not have moved; a torque column in another unit, e.g. mN m), one below
    :data:`MIN_FRICTION_SHARE` of it is flagged in the joint's warnings (an all-zero or
    mis-scaled torque column)."""
    i = robot.joint_index(r.joint)
    effort = float(robot.effort_limit[i])
    if not np.isfinite(effort):
        return r
    p = r.static.params
    vmax = float(np.max(np.abs(r.samples.dq))) if r.samples.dq.size else 0.0
    level = float(np.max(np.abs([p.get("Fc", 0.0), *static_curve(p, np.array([vmax, -vmax]))])))
    where = f"{source}: " if source else ""
    if not np.isfinite(level) or level > effort:
        raise FitError(f"{where}joint '{r.joint}': fitted static friction of {level:.6g} N m exceeds the "
                       f"joint's effort limit {effort:g} N m ({robot.path.name}); the joint could not move: is the "
                       "torque column in another unit (mN m? motor side?) or of another joint?")
    if level < MIN_FRICTION_SHARE * effort:
        w = (f"fitted static friction of at most {level:.3g} N m is below {MIN_FRICTION_SHARE:g} of the effort "
             f"limit {effort:g} N m: implausibly small for a geared joint (a torque column of zeros, or in kN m?)")
        return replace(r, warnings=(*r.warnings, w))
    return r


def _load_warning(ji: JointIdentification, log: Log) -> JointIdentification:
    """Attach :func:`pose_bias` to the joint; a flagged one gets a warning that says at
    which load and about how many positions its Fc and Fs were measured, and by up to how
    much a typical reducer's load-dependent Coulomb term and position ripple bias them."""
    b = pose_bias(ji, log)
    if b is None:
        return ji
    ji = replace(ji, pose_bias=b)
    if not b.flagged:
        return ji
    parts = [f"a load-dependent Coulomb term of {100 * TYPICAL_LOAD_COEFF:g} % of the load would add "
             f"~{100 * b.load_bias:.1f} %"]
    if b.one_position:
        parts.append(f"the plateaus ran about one position (spread {b.spread:.2f} rad), so a reducer ripple of "
                     f"~{100 * TYPICAL_RIPPLE:g} % is not averaged")
    return replace(ji, warnings=ji.warnings + (
        f"Fc and Fs measured under a mean link-side load of {b.load:.3g} N m ({b.load_min:.3g}–{b.load_max:.3g} N m "
        f"over the plateaus; Fc {b.fc:.3g} N m): biased by up to ~{100 * b.bound:.1f} % at typical harmonic-drive "
        f"values ({'; '.join(parts)}), which the models take as Coulomb friction; sweep from a pose with less "
        "gravity load (--pose), or fit the load term along a trajectory (--method trajectory --load-coulomb)",))


def _share_warning(ji: JointIdentification, log: Log) -> JointIdentification:
    """The plateau method's flag on a joint whose plateaus hold a small share of its motion."""
    import dataclasses

    share = steady_share(log.t, log.joints[ji.joint].dq, ji.scan) if ji.scan is not None else 1.0
    if share >= PLATEAU_SHARE:
        return ji
    return dataclasses.replace(ji, warnings=ji.warnings + (
        f"plateaus hold only {100 * share:.0f} % of the joint's continuous motion: the log looks like "
        "continuous motion, whose velocity peaks can pass as plateaus; --method trajectory fits it along the "
        "whole motion",))


def model_modules() -> tuple[str, ...]:
    """The modules of the registered friction models that are not bcfe's: a worker process
    (spawned: it imports bcfe afresh, and entry points, but nothing else) imports them, so it
    fits the same models as this process."""
    from bcfe_tools.friction import MODELS

    return tuple(sorted({m.law.__module__ for m in MODELS.values() if not m.law.__module__.startswith("bcfe_tools.")}))


def _import_models(modules: tuple[str, ...]) -> None:
    """Import the friction model ``modules`` of the parent process (:func:`model_modules`); a
    FitError naming one a worker cannot import."""
    import importlib

    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as exc:
            raise FitError(f"friction model module '{name}' (registered in the main process) cannot be imported by a "
                           f"worker process ({exc}): put its folder on the Python path, install it with a "
                           "'bcfe.friction_models' entry point, or use --workers 1") from None


def _identify_job(job: tuple[str, FrictionSamples, PlateauScan | None, tuple[str, ...]]) -> JointIdentification:
    *args, modules = job
    _import_models(modules)
    return identify_joint(*args)


def _identify_all(names: list[str], samples: dict, workers: int,
                  scans: dict[str, PlateauScan] | None = None) -> list[JointIdentification]:
    from bcfe_tools.parallel import parallel_map

    scans = scans or {}
    modules = model_modules()
    return parallel_map(_identify_job, [(n, samples[n], scans.get(n), modules) for n in names], workers=workers,
                        label="joint fit")


def _sigma1_rule(ji: JointIdentification, robot, log: Log, pose) -> JointIdentification:
    """Where the presliding data cannot resolve σ1 (estimate below twice its standard error,
    typical for slow ramps: σ1 ż is tiny), use the critical-damping rule of Åström and
    Canudas de Wit (2008), σ1 = 2 √(σ0 J) − σ2 (≥ 0), with J = M_jj from the model at the
    presliding pose; the result records which was used (``sigma1_rule``)."""
    import dataclasses

    from bcfe_tools.dynamics import RigidBody

    pre = ji.presliding
    if pre is None:
        return ji
    s1, se = pre.params["sigma1"], pre.stderr["sigma1"]
    if s1 > 2 * se and s1 > 0:
        return ji
    seg = ji.presliding_segments[0]
    row = (seg.start + seg.stop) // 2
    q = np.zeros(robot.n) if pose is None else np.asarray(pose, float).copy()
    for name, j in log.joints.items():
        q[robot.joint_index(name)] = j.q[row]
    k = robot.joint_index(ji.joint)
    J = float(RigidBody(robot).mass_matrix(q).diagonal()[k])
    rule = max(2.0 * np.sqrt(pre.params["sigma0"] * J) - ji.lugre_steady.params["sigma2"], 0.0)
    params = dict(pre.params, sigma1=float(rule))
    stderr = dict(pre.stderr, sigma1=float("nan"))
    pre = dataclasses.replace(pre, params=params, stderr=stderr, sigma1_rule=True, sigma1_fitted=float(s1), inertia=J)
    reports = dict(ji.parameters)
    if "lugre" in reports:
        lug = dict(reports["lugre"])
        lug["sigma1"] = ParameterReport(pre.params["sigma1"], float("nan"), False,
                                        "not resolved by the presliding data (estimate below 2 standard errors)",
                                        "critical-damping rule sigma1 = 2 sqrt(sigma0 J) - sigma2")
        reports["lugre"] = lug
    return dataclasses.replace(ji, presliding=pre, parameters=reports)


def residual_table(ident: Identification):
    """The residual samples (docs/architecture.md): one row per sample of every plateau, a
    ``model_<m>`` column per fitted model m (its steady-state law, offset-free like ``friction``)."""
    import pandas as pd

    parts = []
    for name, ji in ident.joints.items():
        s = ji.samples
        for pid, p in enumerate(ji.plateaus):
            sl = slice(p.start, p.stop)
            dq = s.dq[sl]
            settling = np.zeros(p.stop - p.start, dtype=bool)
            settling[: p.steady - p.start] = True
            cols = {"joint": name, "t": s.t[sl], "dq": dq, "friction": s.friction[sl] - ji.offset}
            for m, fit in ji.fits.items():  # a fit to the raw friction: its offset-free column
                cols[f"model_{m}"] = fit.curve(dq) - ji.offset if fit.raw else fit.curve(dq)
            parts.append(pd.DataFrame({**cols, "plateau": pid, "settling": settling}))
    if not parts:
        from bcfe_tools.identify.fit_steady import OWN_STEPS, other_models

        always = [m for m in OWN_STEPS if m != "asymmetric"] + list(other_models())
        return pd.DataFrame(columns=["joint", "t", "dq", "friction", *(f"model_{m}" for m in always),
                                     "plateau", "settling"])
    df = pd.concat(parts, ignore_index=True)
    df["joint"] = df["joint"].astype(str)
    df["plateau"] = df["plateau"].astype("int64")
    return df
