"""`bcfe identify` as a library call: :func:`run_identification` → :class:`IdentifyResult`.

    from bcfe_tools.identify.stage import run_identification
    res = run_identification("indy7", joints=["joint3"], design=SweepDesign(n_speeds=6), seed=1)
    res.out, res.doc["joints"]["joint3"]["static"], res.notices

The steps (docs/identify.md): load the robot, check the options, get the data (the
simulated sweeps of the chosen joints, or a recorded log, of which the chosen joints are
fitted), identify, assemble ``identification.json`` (provenance, timings) and write every
output into the run folder (staged: nothing half-written). What the user should be told is
returned as structured :class:`Notice` entries; the CLI only prints them.
"""
from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from bcfe_tools.config.controller import RATE_HZ
from bcfe_tools.errors import LogError, RunError
from bcfe_tools.identify.design import SweepDesign
from bcfe_tools.identify.log import Log
from bcfe_tools.identify.pipeline import Identification

METHODS = ("auto", "plateaus", "trajectory")

SweepProgress = Callable[[str, str, int, int], None]  # (joint, label, ticks done, ticks total)
Status = Callable[[str], contextlib.AbstractContextManager]  # e.g. rich's console.status


class Notice(NamedTuple):
    """Something the user should read with the result.

    kind: ``info`` (e.g. the sweep raised its gains), ``note`` (a log conversion made),
    ``warning`` (the result is less certain than it looks), ``not_identified`` (a parameter
    the data do not determine, with its fallback). joint: the joint concerned, or None.
    """

    kind: str
    joint: str | None
    text: str


@dataclass(frozen=True)
class IdentifyResult:
    """What `bcfe identify` produced.

    out: the run folder written; doc: the content of its ``identification.json``;
    identification: the fits; log: the data fitted (every joint sampled); source: ``sim``
    or ``log``; notices: what to tell the user, in order; timings: wall time [s] by stage.
    """

    out: Path
    doc: dict
    identification: Identification = field(repr=False)
    log: Log = field(repr=False)
    source: str
    notices: tuple[Notice, ...] = ()
    timings: dict = field(default_factory=dict)

    def sigma1_from_rule(self, joint: str) -> bool:
        """True when ``joint``'s LuGre σ1 is the critical-damping rule's, not a fit (the
        presliding data did not resolve it)."""
        pre = self.identification.joints[joint].presliding
        return bool(pre is not None and pre.sigma1_rule)


def _chosen_joints(robot, joints: Sequence[str] | None) -> list[str] | None:
    if joints is None:
        return None
    wanted = [j.strip() for j in joints if j.strip()]
    if not wanted:
        raise RunError(f"--joints {','.join(joints)!r}: no joint name given (joints of {robot.name}: "
                       f"{', '.join(robot.joint_names)})")
    for j in wanted:
        robot.joint_index(j)  # ModelError naming the known joints
    return wanted


UNLIMITED_POSE = 1e3  # [rad] largest |--pose| of a joint without a range (multi-turn)


def _pose(robot, pose) -> np.ndarray | None:
    if pose is None:
        return None
    p = np.asarray(pose, dtype=float).reshape(-1)
    if p.shape != (robot.n,):
        raise RunError(f"--pose needs {robot.n} values (joints {', '.join(robot.joint_names)}), got {p.size}")
    lo = np.where(np.isfinite(robot.lower), robot.lower, -UNLIMITED_POSE)
    hi = np.where(np.isfinite(robot.upper), robot.upper, UNLIMITED_POSE)
    bad = np.flatnonzero(~((p >= lo) & (p <= hi)))  # NaN too
    if bad.size:
        i = int(bad[0])
        raise RunError(f"--pose: joint '{robot.joint_names[i]}' at {p[i]:g} rad is outside its range "
                       f"[{lo[i]:g}, {hi[i]:g}] rad ({robot.path.name})")
    return p


#: Sample rate [Hz] a log (``--rate``) can have: 1 Hz … 1 MHz.
LOG_RATE_HZ = (1.0, 1e6)


def _check_rate(option: str, value: float | None, lo: float, hi: float) -> None:
    """RunError naming ``option`` unless ``value`` (None: not given) is in [lo, hi] Hz."""
    if value is not None and not (np.isfinite(value) and lo <= value <= hi):
        raise RunError(f"{option} must be in {lo:g} … {hi:g} Hz, got {value:g}")


def notices(doc: dict) -> list[Notice]:
    """The notices of an ``identification.json`` document, in the order a reader needs them:
    sweep gain changes, log notes and warnings, then per joint its warnings, fitted torque
    offset and parameters not identified."""
    out: list[Notice] = []
    if doc.get("method_reason"):
        out.append(Notice("note", None, f"method {doc['method']}: {doc['method_reason']}"))
    for name in doc.get("still_joints") or []:
        out.append(Notice("info", name, "does not move in the log: not identified (its logged position is in the "
                                        "rigid-body model of the other joints)"))
    for name, sw in (doc.get("sweep") or {}).items():
        if sw["gain"] > 1.0:
            out.append(Notice("info", name, f"slow probe plateaus stick-slipped, the damping check raised the sweep "
                                            f"loop's gains x{sw['gain']:.3g} (Kd {sw['kd_base']:.3g} -> "
                                            f"{sw['kd']:.3g} N m s/rad)"))
        if not sw["damping_accepted"]:
            out.append(Notice("warning", name, f"the slow probe plateaus still stick-slip at the largest sweep gain "
                                               f"(Kd {sw['kd']:.3g} N m s/rad); the Stribeck region may be unresolved"))
    out += [Notice("note", None, n) for n in (doc.get("log") or {}).get("notes", [])]
    out += [Notice("warning", None, w) for w in (doc.get("log") or {}).get("warnings", [])]
    from bcfe_tools.identify.identifiability import FV2_UPPER

    linear: dict[str, float] = {}  # joint → viscous slope where Fv2 ran to its upper bound
    for name, j in doc["joints"].items():
        out += [Notice("warning", name, w) for w in j.get("warnings", [])]
        off = j.get("offset")
        if off:
            out.append(Notice("info", name, f"torque offset {off['value']:.4g} ± {off['stderr']:.2g} N m (fitted; "
                                            "removed from the friction)"))
        st = (j.get("parameters") or {}).get("static") or {}
        slope_only = all(k in st and not st[k]["identified"] and st[k]["reason"].startswith(FV2_UPPER)
                         for k in ("Fv1", "Fv2"))
        if slope_only:
            linear[name] = j["static"]["Fv1"] / j["static"]["Fv2"]
        for m, reps in (j.get("parameters") or {}).items():
            for k, r in reps.items():
                if slope_only and m == "static" and k in ("Fv1", "Fv2"):
                    continue  # said once for every such joint below
                if not r["identified"] and not (k in ("sigma0", "sigma1") and j["lugre"] is None):
                    value = "nan" if r["value"] is None else f"{r['value']:.4g}"
                    out.append(Notice("not_identified", name, f"{m}.{k} = {value}: {r['reason']}"
                                      + (f"; fallback: {r['fallback']}" if r["fallback"] else "")))
    if linear:
        slopes = ", ".join(f"{n} {v:.4g}" for n, v in linear.items())
        out.append(Notice("note", None, f"static model, {', '.join(linear)}: the viscous part is linear over the "
                                        f"data's speeds (Fv2 at its upper bound), so only the slope Fv1/Fv2 is "
                                        f"determined: {slopes} N m s/rad; Fv1 and Fv2 themselves are not identified "
                                        f"(flagged in identification.json; the curve is right within the data's "
                                        f"speeds)"))
    return out


def parse_torque_constants(text: str | None, rob) -> dict[str, tuple[float, str]] | None:
    """'0.1', '0.1:joint' or 'joint0=0.1:motor,joint1=12:joint' → joint → (K_t [N m/A], side);
    a constant without a joint name holds for every joint; the side defaults to motor."""
    if text is None:
        return None
    out = {}
    for part in [p.strip() for p in str(text).split(",") if p.strip()]:
        name, _, val = part.rpartition("=")
        val, _, side = val.partition(":")
        side = side or "motor"
        try:
            kt = float(val)
        except ValueError:
            raise RunError(f"--torque-constant: '{part}' is not [joint=]value[:motor|:joint]") from None
        if side not in ("motor", "joint") or not (np.isfinite(kt) and kt > 0):
            raise RunError(f"--torque-constant: '{part}' needs a positive value and :motor or :joint")
        for j in ([name] if name else rob.joint_names):
            rob.joint_index(j)  # ModelError naming the known joints
            out[j] = (kt, side)
    return out


def run_identification(robot: str = "indy7", *, log: str | Path | None = None, joints: Sequence[str] | None = None,
                       pose=None, plant: str | None = None, design: SweepDesign | None = None, seed: int = 0,
                       method: str = "auto", asymmetric: bool = False, load_coulomb: bool = False,
                       rate: float | None = None,
                       control_rate: float | None = None, torque_constant: str | None = None,
                       topic: str | None = None, units: str = "auto", workers: int = 2,
                       out: str | Path | None = None, overwrite: bool = False, explain: bool = False, root=None,
                       progress: SweepProgress | None = None, status: Status | None = None) -> IdentifyResult:
    """Identify joint friction and write the identify run folder (what `bcfe identify` does).

    Args:
        robot: bundled name or MJCF/URDF path.
        log: a recorded log (CSV, Parquet or a ROS bag) to fit instead of sweeping the
            simulated robot.
        joints: joint names to identify (default: all; of a log, those it holds that move).
            Every logged joint's state goes into the rigid-body model, identified or not.
        pose: (n,) [rad] the sweep pose, or where joints absent from the log are held.
        topic: a ROS bag's JointState topic (default ``/joint_states``).
        units: a log's position units: ``auto`` (judged from the data), ``rad`` or ``deg``.
        plant: plant profile of the simulated robot (bundled name or .toml); None: the robot's
            bundled ``<robot>_default``, else the generic profile of ``bcfe init-robot``.
        design: the sweep protocol (default :class:`SweepDesign()`); seed: sensor-noise seed.
        method: ``auto``, ``plateaus`` or ``trajectory`` (:func:`~.pipeline.identify_log`).
        asymmetric: also fit the per-direction static model (``fit-bound --model asymmetric``).
        load_coulomb: with ``method="trajectory"`` only: a load-dependent Coulomb term
            (:func:`~.trajectory.identify_trajectory`; the static model at zero load).
        rate: sample rate [Hz] of a log without a ``t`` column.
        control_rate: the simulated sweep's control (and log) rate [Hz]: the plant steps a
            whole number of its ``dt`` per period (ConfigError otherwise); None: the plant's
            own step rate (4 kHz on the bundled Indy7 profiles).
        torque_constant: for ``i_<joint>`` current columns, "K_t" or "joint=K_t[:motor|:joint],…"
            [N m/A] (:func:`parse_torque_constants`).
        workers: processes for the sweeps and fits (≥ 1).
        out: the output folder (default ``runs/<stamp>/identify`` under ``root``): new, empty,
            or a previous identify output with ``overwrite``.
        explain: also draw ``explain.png`` (every candidate segment and its verdict).
        progress: sweep progress (joint, label, ticks done, ticks total), in this process.
        status: a context-manager factory wrapped around the fits (e.g. a spinner).

    Raises:
        BcfeError subclasses naming the bad option, file, column or joint; nothing is
        written then.
    """
    from bcfe_tools.identify.outputs import identification_dict, write_outputs
    from bcfe_tools.identify.pipeline import identify_log
    from bcfe_tools.robot import load_robot
    from bcfe_tools.runs import check_output, default_out, staged_output

    t_start = time.perf_counter()
    if method not in METHODS:
        raise RunError(f"--method must be one of {', '.join(METHODS)}; got '{method}'")
    if load_coulomb and method != "trajectory":
        raise RunError(f"--load-coulomb is for --method trajectory (got --method {method}): the plateau sweeps "
                       "hold the load constant")
    if not (isinstance(workers, int) and workers >= 1):
        raise RunError(f"--workers must be >= 1, got {workers}")
    _check_rate("--control-rate", control_rate, RATE_HZ["ge"], RATE_HZ["le"])
    _check_rate("--rate", rate, *LOG_RATE_HZ)
    out_dir = check_output(out if out is not None else default_out("identify", root=root), "identify", overwrite)
    rob = load_robot(robot)
    pose_arr = _pose(rob, pose)
    wanted = _chosen_joints(rob, joints)
    timings: dict[str, float] = {}
    if log is not None:
        from bcfe_tools.identify.log import read_log

        if control_rate is not None:
            raise RunError("--control-rate is for the simulated sweep; a --log is fitted at its own sample rate "
                           "(its 't' column, or --rate)")
        data = read_log(log, rob, rate=rate, torque_constant=parse_torque_constants(torque_constant, rob),
                        topic=topic, units_given=units)
        if wanted is not None:
            missing = [j for j in wanted if j not in data.joints]
            if missing:
                raise LogError(f"{log}: --joints asks for {', '.join(missing)}, which the log does not hold "
                               f"(it holds {', '.join(data.joint_names)})")
        source, run_seed = "log", None
    else:
        if rate is not None:
            raise RunError("--rate is for a --log without a 't' column (the simulated sweep's rate is --control-rate)")
        if topic is not None or units != "auto":
            raise RunError("--topic and --units are for a --log (the simulated sweep's units are SI)")
        from bcfe_tools.identify.sweep import run_sweeps
        from bcfe_tools.plant import load_profile

        from bcfe_tools.arm_defaults import profile_for

        plant = profile_for(robot, plant)
        profile = load_profile(plant)
        names = [n for n in rob.joint_names if wanted is None or n in wanted]
        t0 = time.perf_counter()
        data = run_sweeps(rob, profile, names, design or SweepDesign(), seed, workers=workers, pose=pose_arr,
                          progress=progress, rate_hz=control_rate)
        timings["simulation"] = time.perf_counter() - t0
        source, run_seed = "sim", seed
    t0 = time.perf_counter()
    with (status or (lambda _text: contextlib.nullcontext()))("fitting friction models (casadi/IPOPT)…"):
        ident = identify_log(data, rob, pose_arr, workers=workers, method=method, asymmetric=asymmetric,
                             load_coulomb=load_coulomb, joints=wanted)
    timings["fitting"] = time.perf_counter() - t0
    extra = {"robot_model": str(rob.path), "plant_profile": plant if source == "sim" else None,
             "log_file": str(log) if log is not None else None}
    if pose_arr is not None:  # the --pose the sweep ran at (or the log's absent joints were held at)
        extra["pose"] = [float(x) for x in pose_arr]
    if source == "sim":
        extra["sweep"] = {j: data.sweep[j] for j in ident.joints if j in data.sweep}
    doc = identification_dict(ident, run_seed, source, extra, log=data)
    from bcfe_tools.paths import bundled_robots

    if rob.name not in bundled_robots():  # fit-bound and run reload the model from here
        doc["robot"] = str(rob.path)
    with staged_output(out_dir, "identify", overwrite) as tmp:
        write_outputs(tmp, ident, data, doc)
        if explain:
            from bcfe_tools.identify.explain import explain_figure

            explain_figure(ident, tmp / "explain.png")
        timings["total"] = time.perf_counter() - t_start
        doc["timings_s"].update(timings)
        (tmp / "identification.json").write_text(json.dumps(doc, indent=2) + "\n")
    return IdentifyResult(out_dir, doc, ident, data, source, tuple(notices(doc)), dict(doc["timings_s"]))
