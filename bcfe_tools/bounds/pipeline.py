"""`bcfe fit-bound` as a library call: identification folder -> bcfe.toml, plots, summary.

Stages: read identification (``identification.json``, ``residuals.parquet``) -> one bound per
joint (velocity-dependent fit, or the paper's constant α·w) -> config from the gains file ->
write everything into a staged output folder.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

from bcfe_tools.config import default_config_path, load_config, save_config
from bcfe_tools.bounds.fit import (
    BoundComparison,
    VelocityBound,
    achieved_coverage,
    compare_to_constant,
    fit_velocity_bound,
    paper_constant_bounds,
)
from bcfe_tools.bounds.demand import DemandParts, JointDemand, controller_bound, joint_demand, parts
from bcfe_tools.bounds.holdout import HeldOut, held_out_coverage
from bcfe_tools.bounds.near_rest import COMPENSATE, DEFAULT_DEFICIT, DEFICITS
from bcfe_tools.bounds.noise import NOISE_WINDOW_S
from bcfe_tools.bounds.pose import PoseTerm, pose_term, with_pose_term, workspace_gravity_load
from bcfe_tools.bounds.report import BinCoverage, bin_coverage, plot_joint
from bcfe_tools.bounds.residuals import read_identification, read_residuals
from bcfe_tools.config import BoundTable, ControllerConfig
from bcfe_tools.errors import ConfigError, RunError
from bcfe_tools.runs import changed_inputs, check_output, default_out, latest_stage, staged_output

METHOD = "order statistics (binomial), n_eff = n / tau_int (Sokal window), per log-spaced |dq| bin"


class JointBound(NamedTuple):
    """The outcome for one identified joint.

    Attributes:
        joint: name; table: the bound written to the config;
        fit: the velocity-dependent fit (None with ``--constant``);
        comparison: against the constant bounds on the fit's samples (None with --constant);
        coverage: in-sample coverage of ``table`` on the steady samples' demand
        (:mod:`.demand`); bins: per-bin coverage (None with --constant);
        parts: what the demand is made of (:class:`~bcfe_tools.bounds.demand.DemandParts`);
        breakaway_source: where the floor at rest came from (None with --constant);
        pose: the pose term added to the table (:mod:`.pose`; None with --constant or
        ``pose=False``).
    """

    joint: str
    table: BoundTable
    fit: VelocityBound | None
    comparison: BoundComparison | None
    coverage: float
    bins: list[BinCoverage] | None
    parts: DemandParts | None = None
    breakaway_source: str | None = None
    pose: PoseTerm | None = None


class FitBoundResult(NamedTuple):
    """What `bcfe fit-bound` produced: the config, per-joint outcomes, the files written."""

    config: ControllerConfig
    joints: dict[str, JointBound]
    kept_default: tuple[str, ...]
    out: Path
    files: tuple[str, ...]
    held_out: dict[str, HeldOut] | None = None
    notes: tuple[str, ...] = ()  # what the user must know about the config written (e.g. generic gains)


def parse_weights(text: str) -> tuple[float, ...]:
    """``"1,1,1,0.5,0.5,0.5"`` -> floats; RunError naming the option otherwise."""
    try:
        return tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise RunError(f"--weights '{text}': expected comma-separated numbers, e.g. 1,1,1,0.5,0.5,0.5") from None


MAX_BINS = 100  # log-spaced |q̇| bins over ~3 decades; more only costs time (10^6: > 10 min)
MAX_MARGIN = 100.0
MAX_CONSTANT = 1e4  # [N m], far above any joint's torque limit
MAX_NOISE_WINDOW_S = 1.0  # [s]: longer would average the plateau's own friction changes away


def check_options(coverage: float, margin: float, confidence: float, bins: int, slack: float,
                  constant: float | None, weights: tuple[float, ...], noise_window: float = NOISE_WINDOW_S,
                  deficit: str = DEFAULT_DEFICIT) -> None:
    """RunError naming the option (``--bins`` …) when a fit-bound option is out of its range."""
    def need(ok: bool, option: str, value, expected: str) -> None:
        if not ok:
            raise RunError(f"{option} {value}: expected {expected}")

    need(0 < coverage < 1, "--coverage", coverage, "a fraction in (0, 1), e.g. 0.99")
    need(0 < confidence < 1, "--confidence", confidence, "a fraction in (0, 1), e.g. 0.95")
    need(0 < margin <= MAX_MARGIN, "--margin", margin, f"a finite safety factor in (0, {MAX_MARGIN:g}], normally ≥ 1")
    need(isinstance(bins, int | np.integer) and 1 <= bins <= MAX_BINS, "--bins", bins, f"an integer in [1, {MAX_BINS}]")
    need(0 < slack <= 1, "--slack", slack, "a number in (0, 1]")
    need(0 <= noise_window <= MAX_NOISE_WINDOW_S, "--noise-window", noise_window,
         f"a window in [0, {MAX_NOISE_WINDOW_S:g}] s (0: bound the raw samples)")
    need(deficit in DEFICITS, "--deficit", deficit, f"one of {', '.join(DEFICITS)}")
    if constant is not None:
        need(0 <= constant <= MAX_CONSTANT, "--constant", constant, f"a finite α in [0, {MAX_CONSTANT:g}] N m")
    if weights is not None and constant is None:
        raise RunError("--weights are the w of the constant bound α·w: pass --constant α with them (the fitted "
                       "bound has no weights)")
    if weights is not None:  # None: sized to the arm later
        bad = [w for w in weights if not 0 <= w <= MAX_MARGIN]
        need(not bad, "--weights", ",".join(f"{w:g}" for w in weights), f"finite numbers in [0, {MAX_MARGIN:g}]")


def _gains_config(robot: str, gains: str | os.PathLike | None) -> tuple[ControllerConfig, str]:
    """(the config the gains and limits come from, where it came from: ``--gains PATH``,
    ``bundled default`` or ``generic``: `bcfe init-robot`'s gains for a robot without a
    bundled config)."""
    if gains is not None:
        p = Path(gains)
        return load_config(p / "bcfe.toml" if p.is_dir() else p), str(gains)
    try:
        return (load_config(default_config_path(Path(robot).stem if robot.endswith((".xml", ".urdf")) else robot)),
                "bundled default")
    except ConfigError as exc:
        from bcfe_tools.errors import ModelError
        from bcfe_tools.arm_defaults import config_for

        try:  # no bundled config: the generic one of `bcfe init-robot` (docs/robots.md)
            return load_config(config_for(robot)), "generic"
        except ModelError:
            raise ConfigError(f"{exc}; pass --gains <bcfe.toml> with the gains for this robot "
                              "(`bcfe init-robot MODEL` writes one)") from None


def _generic_gains_note(folder: Path, base: ControllerConfig) -> str:
    """What the user must know when the gains are the generic ones: they are not the robot's
    controller's, and for a log their rate is not the log's."""
    import json

    try:
        doc = json.loads((folder / "identification.json").read_text(encoding="utf-8-sig"))
    except (OSError, ValueError):
        doc = {}
    log = doc.get("log") if isinstance(doc, dict) else None
    dt = log.get("dt_median") if isinstance(log, dict) else None
    rate = (f"; the log was sampled at {1.0 / dt:.4g} Hz" if isinstance(dt, int | float) and dt > 0 else "")
    source = doc.get("source") if isinstance(doc, dict) else None
    return (f"gains, limits and the control rate are the generic ones of `bcfe init-robot` "
            f"({base.control_rate_hz:g} Hz, sized from the model's inertia), not this robot's controller"
            + (f" (identified from a log{rate})" if source == "log" else "")
            + ": pass --gains with your controller's bcfe.toml before running it on the robot")


def bounded(jd: JointDemand, deficit: str) -> np.ndarray:
    """The quantity the table bounds [N m]: the demand d against the tick's feed-forward when
    the table compensates the sign deficit, the residual r against the model with the exact
    sign when the deficit goes to the nominal plant (:mod:`.near_rest`); local means both."""
    return jd.demand if deficit == COMPENSATE else jd.steady.r


def fit_bounds(folder: str | os.PathLike | None = None, model: str = "static", coverage: float = 0.99,
               margin: float = 1.2, confidence: float = 0.95, bins: int = 6, slack: float = 0.7,
               constant: float | None = None,
               weights: tuple[float, ...] | None = None, gains: str | os.PathLike | None = None,
               out: str | os.PathLike | None = None, plots: bool = True,
               holdout: str | os.PathLike | None = None, overwrite: bool = False,
               noise_window: float = NOISE_WINDOW_S, deficit: str = DEFAULT_DEFICIT,
               pose: bool = True) -> FitBoundResult:
    """Fit the bounds of an identification run and write ``bcfe.toml`` (+ plots, ``bounds.json``).

    Args:
        folder: ``runs/<stamp>/identify`` (default: the newest with residuals.parquet).
        model: feed-forward model whose residuals are bounded (a key of :data:`bcfe_tools.friction.MODELS`).
        coverage, margin, confidence, bins, slack: see :func:`~bcfe_tools.bounds.fit.fit_velocity_bound`.
        constant: α of the paper's constant bound α·w instead of the fit; weights: w (None:
            sized to the arm, :func:`bcfe_tools.arm_defaults.default_weights`).
        gains: bcfe.toml to take gains and limits from (default data/configs/<robot>_default.toml).
        out: output folder (default ``runs/<stamp>/fit-bound`` beside ``folder``).
        holdout: another identify folder; the coverage of the new config on its samples is
            reported (:mod:`.holdout`).
        overwrite: replace ``out`` when it holds a previous fit-bound output (else RunError).
        noise_window: the bounded demand is its local mean over this window [s]
            (:mod:`.noise`: the torque reading's white noise is not friction); 0: raw samples.
        deficit: ``"compensate"``: the table also covers the feed-forward's sign deficit and the
            breakaway floor (:func:`~.demand.controller_bound`), so the real plant gets them;
            ``"nominal"``: the table is the fitted bound on the model's misfit alone, and
            what the smoothed sign withholds near rest goes to the nominal plant with the
            rest of the excess (docs/bounds.md, "Near rest").
        pose: add the pose term p_i to the fitted table, f = margin·g + p (:mod:`.pose`: the
            load-dependent Coulomb level at the joint's largest gravity load and the position
            ripple of a joint swept about one position, which the one-pose sweep cannot show).
    """
    check_options(coverage, margin, confidence, bins, slack, constant, weights, noise_window, deficit)
    folder = latest_stage("identify", required_file="residuals.parquet") if folder is None else Path(folder)
    if not folder.is_dir():
        raise RunError(f"{folder}: identification folder not found (expected the output folder of `bcfe identify`)")
    out = check_output(default_out("fit-bound", after=folder, overwrite=overwrite) if out is None else out,
                       "fit-bound", overwrite)
    changed = changed_inputs(folder, ("identification.json", "residuals.parquet"))
    if changed:
        raise RunError(f"{folder}: {' and '.join(changed)} changed since `bcfe identify` wrote {'them' if len(changed) > 1 else 'it'} "
                       "(sha256 in its marker differs); the bound and the feed-forward must come from the same "
                       "identification: run `bcfe identify` again")
    if holdout is not None:
        _check_holdout(folder, Path(holdout))
    ident = read_identification(folder)
    residuals = read_residuals(folder, model)
    base, gains_from = _gains_config(ident.robot, gains)
    notes = (_generic_gains_note(folder, base),) if gains_from == "generic" else ()
    names = base.joint_names
    for j in residuals:
        if j not in names:
            raise RunError(f"{folder}/residuals.parquet: joint '{j}' is not a joint of robot '{base.robot}' "
                           f"({', '.join(names)})")
    if weights is None and constant is not None:
        from bcfe_tools.robot import load_robot
        from bcfe_tools.arm_defaults import default_weights

        weights = default_weights(load_robot(base.robot))
    const = paper_constant_bounds(constant, weights, names) if constant is not None else None
    load_max = None
    if pose and const is None:
        from bcfe_tools.robot import load_robot

        load_max = dict(zip(names, workspace_gravity_load(load_robot(base.robot))))
    friction, bound, joints, demands = dict(base.friction), dict(base.bound), {}, {}
    for j, res in residuals.items():
        p = ident.params.get(j, {}).get(model)
        if p is None:
            raise RunError(f"{folder}/identification.json: joint '{j}' has no '{model}' fit (needed for --model {model})")
        i = names.index(j)
        for par in p.model.parameters:  # friction the drive cannot overcome is not a result (a unit slip)
            x = float(getattr(p, par.name))
            if par.temperature == "coulomb" and abs(x) > base.torque_limit[i]:
                raise RunError(f"{folder}/identification.json: joints.{j}.{model}.{par.name} = {x:g} N m exceeds the "
                               f"joint's torque limit {base.torque_limit[i]:g} N m; not a physical friction")
        friction[j] = p
        jd = joint_demand(res, p, f"{folder}/residuals.parquet", ident.offset.get(j, 0.0), noise_window=noise_window)
        demands[j] = jd
        a, x = np.abs(jd.steady.dq), np.abs(bounded(jd, deficit))
        if const is not None:
            table = const[j]
            joints[j] = JointBound(j, table, None, None, achieved_coverage(table, a, x), None, parts(jd, p), None)
        else:
            vb = fit_velocity_bound(jd.steady, coverage, confidence, margin, bins, slack)
            fs, fs_source = ident.breakaway.get(j, (None, "none (no LuGre fit)"))
            table = controller_bound(vb.table, p, fs, margin) if deficit == COMPENSATE else vb.table
            pt, dp = None, parts(jd, p)
            if load_max is not None:
                pt = pose_term(load_max[j], ident.pose_bias.get(j), float(getattr(p, "Fc", 0.0) or 0.0))
                table = with_pose_term(table, pt.value)
                dp = dp._replace(load_term=pt.load_term, ripple_term=pt.ripple_term)
            final = vb._replace(table=table)
            joints[j] = JointBound(j, table, vb, compare_to_constant(final, a, x), achieved_coverage(table, a, x),
                                   bin_coverage(final, table, a, x), dp, fs_source, pt)
        bound[j] = table
    if const is not None:  # the constant applies to every joint, identified or not
        bound = dict(const)
    temperature, t_notes = _temperature_coeffs(ident, residuals)
    kept = tuple(j for j in names if j not in residuals)
    prov = {"source": str(folder.resolve()), "model": model, "identify_seed": -1 if ident.seed is None else ident.seed,
            "gains_from": gains_from if gains_from != "generic" else
            f"generic (bcfe init-robot, {base.control_rate_hz:g} Hz): not this robot's controller"}
    if const is not None:
        prov.update(kind="constant", alpha=float(constant), weights=",".join(f"{w:g}" for w in weights))
    else:
        uncert = [j for j, jb in joints.items() if not jb.fit.certified]
        prov.update(kind="velocity", coverage=coverage, margin=margin, confidence=confidence, bins=bins, slack=slack,
                    noise_window_s=noise_window, deficit=deficit, method=METHOD, uncertified_joints=",".join(uncert),
                    pose_term="on" if load_max is not None else "off")
    prov["kept_from_gains_file"] = ",".join(kept)  # joints not identified: feed-forward (and fit bound) from the gains file
    if temperature or t_notes:
        prov["temperature_joints"] = ",".join(temperature)
        if t_notes:
            prov["temperature_notes"] = "; ".join(t_notes)
    cfg = base.replace(friction=friction, bound=bound, provenance=prov,
                       temperature={**{j: c for j, c in base.temperature.items() if j not in residuals}, **temperature})
    held = None
    if holdout is not None:
        bins_of = {j: [(b.lo, b.hi) for b in jb.bins] for j, jb in joints.items() if jb.bins}
        held = held_out_coverage(cfg, holdout, bins_of, noise_window, with_deficit=deficit == COMPENSATE)
        prov["holdout"] = str(Path(holdout).resolve())
        cfg = cfg.replace(provenance=prov)
    files = ["bcfe.toml", "bounds.json"]
    with staged_output(out, "fit-bound", overwrite) as tmp:
        save_config(cfg, tmp / "bcfe.toml", header=f"Written by `bcfe fit-bound` from {folder}\n"
                    + ("Bound: the paper's constant alpha * w." if const is not None else
                       f"Bound: velocity-dependent, {coverage:.1%} coverage per |dq| bin at {confidence:.0%} "
                       f"confidence, margin {margin:g}."))
        (tmp / "bounds.json").write_text(json.dumps(_summary(joints, prov, held), indent=2))
        if plots:
            for j, jb in joints.items():
                jd = demands[j]
                a, x = np.abs(jd.steady.dq), np.abs(bounded(jd, deficit))
                c = jb.comparison
                label = f"{jb.coverage:.2%} in-sample"
                plot_joint(tmp / f"bound_{j}.png", j, a, x, jb.table, None if c is None else c.constant, label,
                           per_bin_constant=None if c is None else c.constant_bins,
                           per_bin_label=None if c is None else f"{coverage:.0%} in every bin, ×{margin:g}",
                           v_floor=None if jb.fit is None else jb.fit.v_range[0] / 10,
                           excluded=(jd.settling_dq, np.abs(jd.settling_demand)),
                           pose_term=None if jb.pose is None else jb.pose.value)
                files.append(f"bound_{j}.png")
    return FitBoundResult(cfg, joints, kept, out, tuple(files), held, notes)


def _check_holdout(folder: Path, holdout: Path) -> None:
    """RunError when the held-out folder is the identification itself (the same folder, or
    the same residuals file): its coverage would be in-sample, not held-out."""
    mine, theirs = folder / "residuals.parquet", holdout / "residuals.parquet"
    same = holdout.resolve() == folder.resolve()
    if not same and mine.is_file() and theirs.is_file() and mine.stat().st_size == theirs.stat().st_size:
        same = mine.read_bytes() == theirs.read_bytes()
    if same:
        raise RunError(f"--holdout {holdout}: holds the same residuals as the identification {folder}; its coverage "
                       "would be in-sample, not held-out: give another `bcfe identify` folder")


def _temperature_coeffs(ident, residuals) -> tuple[dict, list[str]]:
    """``[temperature.<joint>]`` entries from identification.json's temperature fits: a
    coefficient not identified (standard error ≥ half its value) is written as 0 (no
    temperature dependence assumed for that part); a joint with neither identified gets no
    entry. Returns (joint → TemperatureCoeffs, notes for the provenance)."""
    from bcfe_tools.config import TemperatureCoeffs

    out, notes = {}, []
    for j in residuals:
        tf = ident.temperature.get(j)
        if tf is None:
            continue
        ac = float(tf["a_coulomb"]) if tf["a_coulomb_identified"] else 0.0
        av = float(tf["a_viscous"]) if tf["a_viscous_identified"] else 0.0
        if ac == 0.0 and av == 0.0:
            notes.append(f"{j}: temperature coefficients not identified, not exported")
            continue
        if max(abs(ac), abs(av)) > 0.05:
            notes.append(f"{j}: temperature coefficient beyond 0.05 1/K, not exported")
            continue
        out[j] = TemperatureCoeffs(a_coulomb=ac, a_viscous=av, t_ref=float(tf["t_ref"]))
        for part, ok in (("a_coulomb", tf["a_coulomb_identified"]), ("a_viscous", tf["a_viscous_identified"])):
            if not ok:
                notes.append(f"{j}: {part} not identified, written as 0")
    return out, notes


def _num(x: float) -> float | None:
    return None if (x is None or not math.isfinite(x)) else float(x)


def _summary(joints: dict[str, JointBound], prov: dict, held: dict[str, HeldOut] | None) -> dict:
    doc = {"provenance": prov, "joints": {}}
    if held is not None:
        doc["held_out"] = {j: {"n": h.n, "coverage": h.coverage, "worst_bin_coverage": _num(h.worst_bin),
                               "worst_bin": None if h.worst_edges is None else [_num(e) for e in h.worst_edges]}
                           for j, h in held.items()}
    for j, jb in joints.items():
        d = {"velocity": jb.table.velocity.tolist(), "value": jb.table.value.tolist(), "coverage": jb.coverage}
        if jb.parts is not None:
            d["demand_parts"] = {k: _num(v) for k, v in jb.parts._asdict().items()}
        if jb.breakaway_source is not None:
            d["breakaway_source"] = jb.breakaway_source
        if jb.pose is not None:
            d["pose_term"] = {k: (_num(v) if isinstance(v, float) else v) for k, v in jb.pose._asdict().items()}
        if jb.comparison is not None:
            c = jb.comparison
            d.update(certified=jb.fit.certified, **{k: v for k, v in c._asdict().items() if k != "coverage"},
                     v_range=list(jb.fit.v_range),
                     bins=[{"lo": b.lo, "hi": _num(b.hi), "n": b.n, "n_eff": b.n_eff, "quantile_ucb": b.quantile_ucb,
                            "certified": b.certified, "coverage": _num(b.coverage)} for b in jb.bins])
        doc["joints"][j] = d
    return doc
