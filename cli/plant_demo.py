"""`bcfe plant-demo`: a few seconds of the simulated plant under a gravity-compensating PD."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import typer
from rich.table import Table

from bcfe_cli._common import console


def plant_demo(
    seconds: float = typer.Option(3.0, "--seconds", min=0.01, max=600.0, help="Simulated time, in s."),
    robot: str = typer.Option("indy7", "--robot", help="Bundled robot name or MJCF/URDF path."),
    profile: str | None = typer.Option(None, "--profile", help="Bundled plant profile name or .toml path "
                                       "(default: the robot's <robot>_default, else the generic `bcfe init-robot` one)."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of the sensor noise."),
    ideal: bool = typer.Option(False, "--ideal", help="No friction, perfect sensors (the ideal plant)."),
    push: float = typer.Option(0.0, "--push", min=0.0, max=1000.0, help="Downward push at the TCP during the second half, in N."),
    plot: Path | None = typer.Option(None, "--plot", help="Write a PNG of tracking, friction and torque here."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace the --plot file if it exists."),
) -> None:
    """Run the simulated robot for a few seconds (PD on measured q around a slow sine, with
    gravity compensation) and print what its friction and sensors did."""
    from bcfe_tools.plant import load_profile
    from bcfe_tools.plant.demo import plot_demo, run_demo
    from bcfe_tools.robot import load_robot
    from bcfe_tools.runs import check_file_output

    if plot is not None:
        plot = check_file_output(plot, overwrite)  # before the simulation, not after it
    rob = load_robot(robot)
    from bcfe_tools.arm_defaults import profile_for

    prof = load_profile(profile_for(robot, profile))
    run = run_demo(rob, prof, seconds=seconds, seed=seed, ideal=ideal, push_force=push)
    table = Table(title=f"plant-demo: {rob.name}, profile {Path(prof.source).stem}"
                  f"{' (ideal)' if ideal else ''}, {run.t[-1]:g} s, seed {seed}")
    for col in ("joint", "rms error (mrad)", "max |friction| (N m)", "tau range (N m)", "temp end (°C)"):
        table.add_column(col, justify="right")
    for j, name in enumerate(run.joint_names):
        table.add_row(name, f"{1e3 * run.rms_error[j]:.3f}", f"{abs(run.friction[:, j]).max():.2f}",
                      f"{run.tau[:, j].min():.1f} … {run.tau[:, j].max():.1f}", f"{run.temp[-1, j]:.1f}")
    console.print(table)
    console.print(f"real-time factor (plant + PD + pinocchio gravity): {run.real_time_factor:.1f}")
    if plot is not None:
        plot.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{plot.name}.", suffix=".png", dir=plot.parent)
        os.close(fd)
        try:
            plot_demo(run, Path(tmp))
            os.replace(tmp, plot)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        console.print(f"figure: {plot}")
