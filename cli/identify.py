"""`bcfe identify`: sweep the simulated robot (or read a recorded log) and fit the paper's
static friction model and LuGre to every joint (docs/identify.md)."""
from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.table import Table

from bcfe_cli._common import console, err_console
from bcfe_tools.errors import LogError

METHODS = ("auto", "plateaus", "trajectory")


def _parse_floats(text: str, what: str) -> np.ndarray:
    try:
        return np.array([float(x) for x in text.replace(" ", "").split(",") if x != ""], dtype=float)
    except ValueError:
        raise typer.BadParameter(f"{what} must be comma-separated numbers in rad, e.g. 0,0,1.57; got '{text}'")


def identify(
    joints: Optional[str] = typer.Option(None, help="Comma-separated joint names to identify (default: all)."),
    speeds: int = typer.Option(12, min=2, max=40, help="Plateau speeds per direction (log-spaced)."),
    v_min: float = typer.Option(0.005, "--v-min", min=1e-4, max=1.0, help="Slowest plateau speed [rad/s]."),
    plateau_s: float = typer.Option(1.2, "--plateau-s", min=0.3, max=30.0, help="Full plateau duration at low speed [s]."),
    centres: int = typer.Option(3, min=1, max=12, help="Repeat the speed series about this many centres 2π/centres apart "
                                               "(gravity-free joints only; averages position-dependent friction)."),
    seed: int = typer.Option(0, min=0, help="Seed of the simulated robot's sensor noise."),
    plant: str = typer.Option("indy7_default", help="Plant profile of the simulated robot (bundled name or .toml)."),
    robot: str = typer.Option("indy7", help="Robot model: bundled name or an MJCF/URDF file."),
    log: Optional[Path] = typer.Option(None, help="Fit a recorded log (CSV or Parquet) instead of sweeping."),
    pose: Optional[str] = typer.Option(None, help="Pose [rad] of every model joint, comma-separated: the sweep pose, "
                                                  "or where joints absent from --log are held (default 0)."),
    out: Optional[Path] = typer.Option(None, help="Output folder (default runs/<stamp>/identify): new, empty, or "
                                                  "a previous identify output with --overwrite."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace --out when it holds a previous identify output."),
    workers: int = typer.Option(2, min=1, max=64, help="Processes for the sweeps and fits (joints are independent)."),
    as_json: bool = typer.Option(False, "--json", help="Print identification.json to stdout."),
    method: str = typer.Option("auto", "--method", help="auto | plateaus | trajectory: constant-velocity plateaus, "
                                                         "or τ − RNEA along any motion with the base inertial "
                                                         "parameters identified too (auto: plateaus where enough)."),
    rate: Optional[float] = typer.Option(None, "--rate", min=1e-6, help="Sample rate [Hz] of a --log without a 't' column."),
    explain: bool = typer.Option(False, "--explain", help="Also draw explain.png: the log with every candidate "
                                                          "segment coloured (used, rejected and why)."),
) -> None:
    """Identify joint friction: constant-velocity and presliding sweeps, then casadi/IPOPT fits
    of the paper's static model and LuGre. Writes log.parquet, identification.json,
    residuals.parquet and friction.png."""
    from bcfe_tools.identify.design import SweepDesign
    from bcfe_tools.identify.log import Log, read_log
    from bcfe_tools.identify.outputs import identification_dict, write_outputs
    from bcfe_tools.identify.pipeline import identify_log
    from bcfe_tools.parallel import rich_progress
    from bcfe_tools.robot import load_robot
    from bcfe_tools.runs import check_output, default_out, staged_output

    t_start = time.perf_counter()
    if method not in METHODS:
        raise typer.BadParameter(f"--method must be one of {', '.join(METHODS)}; got '{method}'")
    out_dir = check_output(out if out is not None else default_out("identify"), "identify", overwrite)
    rob = load_robot(robot)
    pose_arr = None
    if pose is not None:
        pose_arr = _parse_floats(pose, "--pose")
        if pose_arr.shape != (rob.n,):
            raise typer.BadParameter(f"--pose needs {rob.n} values (joints {', '.join(rob.joint_names)}), "
                                     f"got {pose_arr.size}")
    wanted = None
    if joints is not None:
        wanted = [j.strip() for j in joints.split(",") if j.strip()]
        for j in wanted:
            rob.joint_index(j)  # ModelError naming the known joints
    show = err_console if as_json else console
    timings: dict[str, float] = {}
    if log is not None:
        data = read_log(log, rob, rate=rate)
        if wanted is not None:
            missing = [j for j in wanted if j not in data.joints]
            if missing:
                raise LogError(f"{log}: --joints asks for {', '.join(missing)}, which the log does not hold "
                               f"(it holds {', '.join(data.joint_names)})")
        source, run_seed = "log", None
    else:
        if rate is not None:
            raise typer.BadParameter("--rate is for a --log without a 't' column")
        from bcfe_tools.identify.sweep import run_sweeps
        from bcfe_tools.plant import load_profile

        profile = load_profile(plant)
        design = SweepDesign(n_speeds=speeds, v_min=v_min, plateau_s=plateau_s, centres=centres)
        names = wanted if wanted is not None else list(rob.joint_names)
        names = [n for n in rob.joint_names if n in names]
        t0 = time.perf_counter()
        index = {n: i for i, n in enumerate(names)}
        with rich_progress(names, console=show, width=40) as bar:
            data = run_sweeps(rob, profile, names, design, seed, workers=workers, pose=pose_arr,
                              progress=lambda joint, label, done, total: bar(index[joint], done, total, label))
        timings["simulation"] = time.perf_counter() - t0
        source, run_seed = "sim", seed
    fit_log = data if wanted is None else Log(t=data.t, joints={j: data.joints[j] for j in wanted}, source=data.source)
    t0 = time.perf_counter()
    with show.status("fitting friction models (casadi/IPOPT)…"):
        ident = identify_log(fit_log, rob, pose_arr, workers=workers, method=method)
    timings["fitting"] = time.perf_counter() - t0
    extra = {"robot_model": str(rob.path), "plant_profile": plant if source == "sim" else None,
             "log_file": str(log) if log is not None else None}
    if source == "sim":
        extra["sweep"] = {j: data.sweep[j] for j in fit_log.joint_names if j in data.sweep}
    doc = identification_dict(ident, run_seed, source, extra, log=data)
    with staged_output(out_dir, "identify", overwrite) as tmp:
        write_outputs(tmp, ident, data, doc)
        if explain:
            from bcfe_tools.identify.explain import explain_figure

            explain_figure(ident, tmp / "explain.png")
        timings["total"] = time.perf_counter() - t_start
        doc["timings_s"].update(timings)
        (tmp / "identification.json").write_text(json.dumps(doc, indent=2) + "\n")
    _summary(show, doc, out_dir)
    if as_json:
        typer.echo(json.dumps(doc, indent=2))


def _num(x) -> str:
    return "nan" if x is None else f"{x:.4g}"


def _summary(show, doc: dict, out_dir: Path) -> None:
    from rich.console import Console

    show = Console(file=show.file, width=max(show.width, 120), force_terminal=show.is_terminal,
                   no_color=show.no_color, highlight=False)
    table = Table(title=f"friction identified ({doc['source']}, robot {doc['robot']})", title_justify="left")
    cols = ("joint", "Fc", "Fv1", "Fv2", "rms", "Fc", "Fs", "vs", "σ0", "σ1", "σ2", "rms", "plateaus")
    for i, col in enumerate(cols):
        style = "cyan" if 1 <= i <= 4 else ("green" if 5 <= i <= 11 else None)
        table.add_column(col, justify="right" if i else "left", style=style, no_wrap=True)
    for name, j in doc["joints"].items():
        s, lg = j["static"], j["lugre"] or dict(j["lugre_steady"], sigma0=float("nan"), sigma1=float("nan"))
        rule = "*" if j.get("sigma1_source", "").startswith("critical") else ""
        table.add_row(name, f"{s['Fc']:.4g}", f"{s['Fv1']:.4g}", f"{s['Fv2']:.3g}", f"{j['static_rms']:.3g}",
                      f"{lg['Fc']:.4g}", f"{lg['Fs']:.4g}", f"{lg['vs']:.3g}", f"{lg['sigma0']:.3g}",
                      f"{lg['sigma1']:.3g}{rule}", f"{lg['sigma2']:.4g}", f"{j['lugre_rms']:.3g}", str(j["n_plateaus"]))
    show.print(table)
    show.print("[cyan]static (paper)[/]: Fc [N m], Fv1 [N m], Fv2 \\[rad/s]; [green]LuGre[/]: Fc, Fs [N m], vs \\[rad/s], "
               "σ0 [N m/rad], σ1, σ2 [N m s/rad]; rms over plateau means [N m]; * σ1 from the critical-damping "
               "rule (not resolved by the presliding data)")
    for name, sw in (doc.get("sweep") or {}).items():
        if sw["gain"] > 1.0:
            show.print(f"{name}: slow probe plateaus stick-slipped, the damping check raised the sweep loop's gains "
                       f"x{sw['gain']:.3g} (Kd {sw['kd_base']:.3g} -> {sw['kd']:.3g} N m s/rad)")
        if not sw["damping_accepted"]:
            show.print(f"[yellow]warning:[/] {name}: the slow probe plateaus still stick-slip at the largest sweep "
                       f"gain (Kd {sw['kd']:.3g} N m s/rad); the Stribeck region may be unresolved")
    for note in (doc.get("log") or {}).get("notes", []):
        show.print(f"note: {note}")
    for w in (doc.get("log") or {}).get("warnings", []):
        show.print(f"[yellow]warning:[/] {w}")
    for name, j in doc["joints"].items():
        for w in j.get("warnings", []):
            show.print(f"[yellow]warning:[/] {name}: {w}")
        off = j.get("offset")
        if off:
            show.print(f"{name}: torque offset {off['value']:.4g} ± {off['stderr']:.2g} N m (fitted; removed from "
                       f"the friction)")
        for m, reps in (j.get("parameters") or {}).items():
            for k, r in reps.items():
                if not r["identified"] and not (k in ("sigma0", "sigma1") and j["lugre"] is None):
                    show.print(f"[yellow]not identified:[/] {name} {m}.{k} = {_num(r['value'])}: {r['reason']}"
                               + (f"; fallback: {r['fallback']}" if r["fallback"] else ""))
    t = doc["timings_s"]
    parts = ", ".join(f"{k} {v:.1f} s" for k, v in t.items() if k in ("simulation", "fitting", "total"))
    show.print(f"wrote {out_dir} ({parts})")
