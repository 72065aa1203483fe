"""`bcfe identify`: sweep the simulated robot (or read a recorded log) and fit the paper's
static friction model and LuGre to every joint (docs/identify.md)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.table import Table

from bcfe_cli._common import console, err_console
from bcfe_tools.parallel import default_workers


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
    warmup: float = typer.Option(0.0, "--warmup", min=0.0, max=3600.0,
                                 help="Simulated sweep: run the plateau series cold, then warm the motor up by this "
                                      "many seconds of fast oscillation and run it again hot (0: off) [s]."),
    seed: int = typer.Option(0, min=0, help="Seed of the simulated robot's sensor noise."),
    plant: Optional[str] = typer.Option(None, help="Plant profile of the simulated robot (bundled name or .toml; "
                                                  "default: the robot's bundled <robot>_default, else the generic "
                                                  "profile `bcfe init-robot` writes)."),
    robot: str = typer.Option("indy7", help="Robot model: bundled name (indy7, ur5, panda) or an MJCF/URDF file."),
    log: Optional[Path] = typer.Option(None, help="Fit a recorded log instead of sweeping: CSV, Parquet, or a ROS "
                                                  "bag (rosbag2 folder, .mcap, .db3, ROS 1 .bag) of JointState."),
    topic: Optional[str] = typer.Option(None, "--topic", help="The JointState topic of a ROS bag --log "
                                                              "(default /joint_states)."),
    units: str = typer.Option("auto", "--units", help="auto | rad | deg: units of a --log's q, dq (auto: judged "
                                                      "from the data; deg: converted to rad)."),
    pose: Optional[str] = typer.Option(None, help="Pose [rad] of every model joint, comma-separated: the sweep pose, "
                                                  "or where joints absent from --log are held (default 0)."),
    out: Optional[Path] = typer.Option(None, help="Output folder (default runs/<stamp>/identify): new, empty, or "
                                                  "a previous identify output with --overwrite."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace --out when it holds a previous identify output."),
    workers: Optional[int] = typer.Option(None, min=1, max=64, show_default=False,
                                          help="Processes for the sweeps and fits (joints are independent; default: "
                                               "$BCFE_WORKERS, else the CPUs this process may use, at most 8)."),
    as_json: bool = typer.Option(False, "--json", help="Print identification.json to stdout."),
    method: str = typer.Option("auto", "--method", help="auto | plateaus | trajectory: constant-velocity plateaus, "
                                                         "or τ − RNEA along any motion with the base inertial "
                                                         "parameters identified too (auto: plateaus where enough)."),
    rate: Optional[float] = typer.Option(None, "--rate", min=1e-6, help="Sample rate [Hz] of a --log without a 't' column."),
    control_rate: Optional[float] = typer.Option(
        None, "--control-rate", min=1e-6, help="Control (and log) rate [Hz] of the simulated sweep: the plant's step "
        "rate divided by a whole number (default: the plant's step rate, 4 kHz on the bundled Indy7)."),
    asymmetric: bool = typer.Option(False, "--asymmetric", help="Also fit the static model with its own parameters "
                                                                "per direction (for fit-bound --model asymmetric)."),
    load_coulomb: bool = typer.Option(False, "--load-coulomb", help="--method trajectory: also fit a load-dependent "
                                      "Coulomb term k sign(q̇)|τ_L| per joint (τ_L the link-side rigid-body "
                                      "torque); the static model is then the friction at zero load."),
    torque_constant: Optional[str] = typer.Option(
        None, "--torque-constant", help="For i_<joint> motor-current columns [A]: K_t [N m/A], one value for every "
        "joint or joint=value, each optionally :motor (default; × the model's gear ratio) or :joint."),
    explain: bool = typer.Option(False, "--explain", help="Also draw explain.png: the log with every candidate "
                                                          "segment coloured (used, rejected and why)."),
) -> None:
    """Identify joint friction: constant-velocity and presliding sweeps, then casadi/IPOPT fits
    of the paper's static model and LuGre. Writes log.parquet, identification.json,
    residuals.parquet and friction.png."""
    from bcfe_tools.identify.design import SweepDesign
    from bcfe_tools.identify.stage import run_identification
    from bcfe_tools.parallel import rich_progress

    pose_arr = None if pose is None else _parse_floats(pose, "--pose")
    wanted = None if joints is None else joints.split(",")
    show = err_console if as_json else console
    with rich_progress(console=show, width=40) as bar:
        res = run_identification(robot, log=log, joints=wanted, pose=pose_arr, plant=plant, seed=seed,
                                 design=SweepDesign(n_speeds=speeds, v_min=v_min, plateau_s=plateau_s, centres=centres,
                                                    warmup=warmup),
                                 method=method, asymmetric=asymmetric, load_coulomb=load_coulomb, rate=rate,
                                 control_rate=control_rate, torque_constant=torque_constant,
                                 topic=topic, units=units, out=out,
                                 workers=default_workers() if workers is None else workers,
                                 overwrite=overwrite, explain=explain,
                                 progress=lambda joint, label, done, total: bar(joint, done, total, label),
                                 status=show.status)
    _summary(show, res)
    if as_json:
        typer.echo(json.dumps(res.doc, indent=2))


_STYLE = {"info": "{joint}: {text}", "note": "note: {text}", "warning": "[yellow]warning:[/] {joint}: {text}",
          "not_identified": "[yellow]not identified:[/] {joint} {text}"}


def _summary(show, res) -> None:
    from rich.console import Console
    from rich.markup import escape

    doc = res.doc
    show = Console(file=show.file, width=max(show.width, 120), force_terminal=show.is_terminal,
                   no_color=show.no_color, highlight=False)
    table = Table(title=f"friction identified ({doc['source']}, robot {doc['robot']})", title_justify="left")
    cols = ("joint", "Fc", "Fv1", "Fv2", "rms", "Fc", "Fs", "vs", "σ0", "σ1", "σ2", "rms", "plateaus")
    for i, col in enumerate(cols):
        style = "cyan" if 1 <= i <= 4 else ("green" if 5 <= i <= 11 else None)
        table.add_column(col, justify="right" if i else "left", style=style, no_wrap=True)
    for name, j in doc["joints"].items():
        s, lg = j["static"], j["lugre"] or dict(j["lugre_steady"], sigma0=float("nan"), sigma1=float("nan"))
        rule = "*" if res.sigma1_from_rule(name) else ""
        table.add_row(name, f"{s['Fc']:.4g}", f"{s['Fv1']:.4g}", f"{s['Fv2']:.3g}", f"{j['static_rms']:.3g}",
                      f"{lg['Fc']:.4g}", f"{lg['Fs']:.4g}", f"{lg['vs']:.3g}", f"{lg['sigma0']:.3g}",
                      f"{lg['sigma1']:.3g}{rule}", f"{lg['sigma2']:.4g}", f"{j['lugre_rms']:.3g}", str(j["n_plateaus"]))
    show.print(table)
    show.print("[cyan]static (paper)[/]: Fc [N m], Fv1 [N m], Fv2 \\[rad/s]; [green]LuGre[/]: Fc, Fs [N m], vs \\[rad/s], "
               "σ0 [N m/rad], σ1, σ2 [N m s/rad]; rms over plateau means [N m]; * σ1 from the critical-damping "
               "rule (not resolved by the presliding data)")
    from bcfe_tools.friction import MODELS

    for m, model in MODELS.items():  # every other fitted model (asymmetric, models registered from outside bcfe)
        units = {p.name: p.unit for p in model.parameters}
        for name, j in doc["joints"].items():
            if m not in ("static", "lugre") and j.get(m):
                vals = ", ".join(f"{k} {v:.4g} [{units[k]}]" for k, v in j[m].items())
                show.print(escape(f"{m}: {name} {vals}; rms {j[f'{m}_rms']:.3g} [N m]"))
    for n in res.notices:
        fmt = _STYLE[n.kind] if n.joint is not None or n.kind == "note" else "[yellow]warning:[/] {text}"
        show.print(fmt.format(joint=n.joint, text=escape(n.text)))
    parts = ", ".join(f"{k} {v:.1f} s" for k, v in res.timings.items() if k in ("simulation", "fitting", "total"))
    show.print(f"wrote {res.out} ({parts})")
