"""From a log to fitted friction models: the identification pipeline, data only.

    log → friction samples (τ − RNEA) → plateaus → plateau points → static and LuGre
    steady-state fits → presliding segments → σ0, σ1 fit → :class:`JointIdentification`
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from bcfe_tools.errors import FitError, LogError
from bcfe_tools.identify.fit_presliding import fit_presliding
from bcfe_tools.identify.fit_steady import both_directions, fit_lugre_steady, fit_static, lugre_curve, static_curve
from bcfe_tools.identify.identifiability import ParameterReport, assess_lugre, assess_static, stribeck_resolved
from bcfe_tools.identify.log import Log
from bcfe_tools.identify.nlp import FitResult
from bcfe_tools.identify.samples import FrictionSamples, PlateauPoint, friction_samples, plateau_point
from bcfe_tools.identify.segments import Plateau, PlateauScan, Presliding, find_presliding, scan_plateaus




def _lugre_keys(steady: dict[str, float], presliding: dict[str, float]) -> dict[str, float]:
    """The six LuGre values in order, steady-state fit first, presliding fit on top."""
    merged = {**steady, **presliding}
    return {k: merged[k] for k in ("Fc", "Fs", "vs", "sigma0", "sigma1", "sigma2")}

@dataclass(frozen=True)
class JointIdentification:
    """Everything identified for one joint.

    Attributes:
        joint: name; samples: the joint's friction samples; plateaus / points: the detected
        plateaus and their mean friction; static, lugre_steady, presliding: fit results
        (presliding is None when the log has no presliding segment: then LuGre's σ0, σ1
        are unknown and only its steady state is reported); presliding_segments: the
        segments used for σ0, σ1; scan: every candidate plateau with its verdict;
        offset: the torque offset b [N m] removed before the LuGre fits (0 with one direction);
        parameters: model → parameter → :class:`ParameterReport`; warnings: for the user.
    """

    joint: str
    samples: FrictionSamples
    plateaus: list[Plateau]
    points: list[PlateauPoint]
    static: FitResult
    lugre_steady: FitResult
    presliding: FitResult | None
    presliding_segments: list[Presliding]
    scan: PlateauScan | None = None
    offset: float = 0.0
    parameters: dict[str, dict[str, ParameterReport]] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    method: str = "plateaus"
    temperature: object | None = None  # :class:`.temperature.TemperatureFit` where temp_ spans a range
    asymmetric: FitResult | None = None  # per-direction static model (--asymmetric, :mod:`.asymmetric`)

    @property
    def lugre(self) -> dict[str, float] | None:
        """LuGre parameters Fc, Fs, vs, sigma0, sigma1, sigma2 (SI); None without presliding data."""
        return None if self.presliding is None else _lugre_keys(self.lugre_steady.params, self.presliding.params)

    @property
    def lugre_stderr(self) -> dict[str, float] | None:
        return None if self.presliding is None else _lugre_keys(self.lugre_steady.stderr, self.presliding.stderr)


@dataclass(frozen=True)
class Identification:
    """The result of identifying every joint of a log; timings [s] by stage."""

    robot: str
    joints: dict[str, JointIdentification]
    timings: dict[str, float] = field(default_factory=dict)
    method: str = "plateaus"
    inertial: object | None = None  # trajectory mode's InertialReport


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
    offset = float(static.extra.get("offset", 0.0))
    if not both_directions(v):
        side = "positive" if v[0] > 0 else "negative"
        warnings.append(f"plateaus in the {side} direction only: the symmetric model is assumed "
                        f"(friction the same both ways) and no torque offset can be fitted")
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
    params = {"static": assess_static(static, v, f), "lugre": assess_lugre(steady, pre, v, f_c, hump_reason if not ok else "")}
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
    return JointIdentification(joint, s, plateaus, points, static, steady, pre, segs, scan=scan, offset=offset,
                               parameters=params, warnings=tuple(warnings), temperature=temp_fit)


def identify_log(log: Log, robot, pose: np.ndarray | None = None, workers: int = 1,
                 method: str = "auto", asymmetric: bool = False, load_coulomb: bool = False) -> Identification:
    """Identify every joint held in ``log`` against ``robot``'s rigid-body model.

    ``method``: "plateaus" (constant-velocity plateaus), "trajectory" (:mod:`.trajectory`:
    any motion, base inertial parameters identified with friction) or "auto" (plateaus for
    every joint that has enough of them over a wide enough speed range, else trajectory).
    ``asymmetric``: also fit the per-direction static model (plateau points, or in trajectory
    mode the friction samples of each direction). ``load_coulomb``: trajectory mode's
    load-dependent Coulomb term (:func:`.trajectory.identify_trajectory`; ignored by the
    plateau method).

    Raises LogError for a log that does not fit the model and FitError (naming joint and
    model) for a fit that fails or lacks data.
    """
    for name in log.joint_names:
        if name not in robot.joint_names:
            raise LogError(f"{log.source or 'log'}: joint '{name}' is not in the model {robot.path.name}")
    if method not in ("auto", "plateaus", "trajectory"):
        raise FitError(f"unknown method '{method}' (expected auto, plateaus or trajectory)")
    t0 = time.perf_counter()
    scans: dict[str, PlateauScan] = {}
    if method == "auto":  # the scans made for the decision are the plateau method's (one scan per joint)
        scans = {n: scan_plateaus(log.t, log.joints[n].q, log.joints[n].dq) for n in log.joint_names}
        method = "plateaus" if all(_enough_plateaus(sc) for sc in scans.values()) else "trajectory"
    if method == "trajectory":
        from bcfe_tools.identify.trajectory import identify_trajectory

        try:
            joints, report = identify_trajectory(log, robot, pose, asymmetric=asymmetric, load_coulomb=load_coulomb)
        except FitError as exc:
            raise FitError(f"{log.source}: {exc}" if log.source else str(exc)) from None
        t1 = time.perf_counter()
        joints = {n: plausible_friction(r, robot, log.source) for n, r in joints.items()}
        return Identification(robot=robot.name, joints=joints, timings={"fits": t1 - t0}, method="trajectory",
                              inertial=report)
    samples = friction_samples(log, robot, pose)
    t1 = time.perf_counter()
    names = [n for n in robot.joint_names if n in log.joints]
    try:
        results = _identify_all(names, samples, workers, scans)
    except FitError as exc:
        raise FitError(f"{log.source}: {exc}" if log.source else str(exc)) from None
    results = [plausible_friction(_sigma1_rule(r, robot, log, pose), robot, log.source) for r in results]
    if asymmetric:
        from bcfe_tools.identify.asymmetric import fit_asymmetric

        results = [fit_asymmetric(r) for r in results]
    t2 = time.perf_counter()
    return Identification(robot=robot.name, joints={r.joint: r for r in results},
                          timings={"friction_samples": t1 - t0, "fits": t2 - t1})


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


def _enough_plateaus(scan: PlateauScan) -> bool:
    """Auto mode's rule: at least MIN_POINTS accepted plateaus whose speeds span a factor 3."""
    from bcfe_tools.identify.fit_steady import MIN_POINTS
    from bcfe_tools.identify.identifiability import MIN_SPEED_SPAN

    plateaus = scan.plateaus
    if len(plateaus) < MIN_POINTS:
        return False
    av = np.abs([p.velocity for p in plateaus])
    return bool(av.max() >= MIN_SPEED_SPAN * av.min())


def _identify_job(job: tuple[str, FrictionSamples, PlateauScan | None]) -> JointIdentification:
    return identify_joint(*job)


def _identify_all(names: list[str], samples: dict, workers: int,
                  scans: dict[str, PlateauScan] | None = None) -> list[JointIdentification]:
    from bcfe_tools.parallel import parallel_map

    scans = scans or {}
    return parallel_map(_identify_job, [(n, samples[n], scans.get(n)) for n in names], workers=workers,
                        label="joint fit")


def _sigma1_rule(ji: JointIdentification, robot, log: Log, pose) -> JointIdentification:
    """Where the presliding data cannot resolve σ1 (estimate below twice its standard error,
    typical for slow ramps: σ1 ż is tiny), use the critical-damping rule of Åström and
    Canudas de Wit (2008), σ1 = 2 √(σ0 J) − σ2 (≥ 0), with J = M_jj from the model at the
    presliding pose; the result records which was used (``extra['sigma1_rule']``)."""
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
    extra = dict(pre.extra, sigma1_rule=1.0, sigma1_fitted=float(s1), inertia=J)
    pre = dataclasses.replace(pre, params=params, stderr=stderr, extra=extra)
    reports = dict(ji.parameters)
    if "lugre" in reports:
        lug = dict(reports["lugre"])
        lug["sigma1"] = ParameterReport(pre.params["sigma1"], float("nan"), False,
                                        "not resolved by the presliding data (estimate below 2 standard errors)",
                                        "critical-damping rule sigma1 = 2 sqrt(sigma0 J) - sigma2")
        reports["lugre"] = lug
    return dataclasses.replace(ji, presliding=pre, parameters=reports)


def residual_table(ident: Identification):
    """The residual samples (docs/architecture.md): one row per sample of every plateau."""
    import pandas as pd

    parts = []
    for name, ji in ident.joints.items():
        s = ji.samples
        for pid, p in enumerate(ji.plateaus):
            sl = slice(p.start, p.stop)
            dq = s.dq[sl]
            settling = np.zeros(p.stop - p.start, dtype=bool)
            settling[: p.steady - p.start] = True
            parts.append(pd.DataFrame({  # friction with the fitted torque offset removed
                "joint": name, "t": s.t[sl], "dq": dq, "friction": s.friction[sl] - ji.offset,
                "model_static": static_curve(ji.static.params, dq),
                "model_lugre": lugre_curve(ji.lugre_steady.params, dq),
                "plateau": pid, "settling": settling}))
            if ji.asymmetric is not None:  # fitted to the raw friction: its offset-free column
                from bcfe_tools.identify.asymmetric import asymmetric_curve

                parts[-1]["model_asymmetric"] = asymmetric_curve(ji.asymmetric.params, dq) - ji.offset
    if not parts:
        return pd.DataFrame(columns=["joint", "t", "dq", "friction", "model_static", "model_lugre",
                                     "plateau", "settling"])
    df = pd.concat(parts, ignore_index=True)
    df["joint"] = df["joint"].astype(str)
    df["plateau"] = df["plateau"].astype("int64")
    return df
