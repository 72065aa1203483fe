"""From a log to fitted friction models: the identification pipeline, data only.

    log → friction samples (τ − RNEA) → plateaus → plateau points → static and LuGre
    steady-state fits → presliding segments → σ0, σ1 fit → :class:`JointIdentification`
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from bcfe_tools.errors import FitError, LogError
from bcfe_tools.identify.fit_presliding import fit_presliding
from bcfe_tools.identify.fit_steady import fit_lugre_steady, fit_static, lugre_curve, static_curve
from bcfe_tools.identify.log import Log
from bcfe_tools.identify.nlp import FitResult
from bcfe_tools.identify.samples import FrictionSamples, PlateauPoint, friction_samples, plateau_point
from bcfe_tools.identify.segments import Plateau, Presliding, find_plateaus, find_presliding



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
        segments used for σ0, σ1.
    """

    joint: str
    samples: FrictionSamples
    plateaus: list[Plateau]
    points: list[PlateauPoint]
    static: FitResult
    lugre_steady: FitResult
    presliding: FitResult | None
    presliding_segments: list[Presliding]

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


def identify_joint(joint: str, s: FrictionSamples) -> JointIdentification:
    """Detect segments and fit both models for one joint's friction samples."""
    plateaus = find_plateaus(s.t, s.q, s.dq)
    if not plateaus:
        raise FitError(f"joint '{joint}': no constant-velocity plateau found in the log "
                       f"(hold the joint at several constant speeds in both directions)")
    points = [plateau_point(s.friction[p.steady:p.stop], p.velocity) for p in plateaus]
    v = np.array([p.velocity for p in points])
    f = np.array([p.friction for p in points])
    static = fit_static(v, f, joint)
    steady = fit_lugre_steady(v, f, joint)
    # breakaway estimate: mean |friction| of the slowest plateaus, one per direction
    order = np.argsort(np.abs(v))
    slow = [np.abs(f[i]) for i in order[: max(2, len(order) // 6)]]
    breakaway = float(np.mean(slow))
    segs = find_presliding(s.t, s.dq, s.friction, breakaway, exclude=plateaus)
    pre = fit_presliding([(s.t[a.start:a.stop], s.q[a.start:a.stop], s.friction[a.start:a.stop]) for a in segs],
                         steady.params, joint) if segs else None
    return JointIdentification(joint, s, plateaus, points, static, steady, pre, segs)


def identify_log(log: Log, robot, pose: np.ndarray | None = None, workers: int = 1) -> Identification:
    """Identify every joint held in ``log`` against ``robot``'s rigid-body model.

    Raises LogError for a log that does not fit the model and FitError (naming joint and
    model) for a fit that fails or lacks data.
    """
    for name in log.joint_names:
        if name not in robot.joint_names:
            raise LogError(f"{log.source or 'log'}: joint '{name}' is not in the model {robot.path.name}")
    t0 = time.perf_counter()
    samples = friction_samples(log, robot, pose)
    t1 = time.perf_counter()
    names = [n for n in robot.joint_names if n in log.joints]
    try:
        results = _identify_all(names, samples, workers)
    except FitError as exc:
        raise FitError(f"{log.source}: {exc}" if log.source else str(exc)) from None
    results = [_sigma1_rule(r, robot, log, pose) for r in results]
    t2 = time.perf_counter()
    return Identification(robot=robot.name, joints={r.joint: r for r in results},
                          timings={"friction_samples": t1 - t0, "fits": t2 - t1})


def _identify_all(names: list[str], samples: dict, workers: int) -> list[JointIdentification]:
    if workers > 1 and len(names) > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=min(workers, len(names)), mp_context=mp.get_context("fork")) as pool:
            results = list(pool.map(identify_joint, names, [samples[n] for n in names]))
    else:
        results = [identify_joint(n, samples[n]) for n in names]
    return results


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
    return dataclasses.replace(ji, presliding=dataclasses.replace(pre, params=params, stderr=stderr, extra=extra))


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
            parts.append(pd.DataFrame({
                "joint": name, "t": s.t[sl], "dq": dq, "friction": s.friction[sl],
                "model_static": static_curve(ji.static.params, dq),
                "model_lugre": lugre_curve(ji.lugre_steady.params, dq),
                "plateau": pid, "settling": settling}))
    if not parts:
        return pd.DataFrame(columns=["joint", "t", "dq", "friction", "model_static", "model_lugre",
                                     "plateau", "settling"])
    df = pd.concat(parts, ignore_index=True)
    df["joint"] = df["joint"].astype(str)
    df["plateau"] = df["plateau"].astype("int64")
    return df
