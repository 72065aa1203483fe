"""The output folder of `bcfe export`: the C library, the config compiled in as constants,
the same numbers as a run-time parameter block, and (``--target ros2``) the ros2_control
parameters YAML and the C++ wrapper (docs/deploy.md).

    bcfe_controller.h, bcfe_controller.c   the library (copied from the package)
    bcfe_params_<robot>.h                  the parameter block as a constant array
    bcfe_params_<robot>.bin                the same block, float64 little-endian
    export.json                            what was exported from which config
    bcfe_controller.hpp, bcfe_<robot>.yaml ros2 only: the C++ class and the ros2_control parameters

The folder is written like every bcfe output (:func:`bcfe_tools.runs.staged_output`):
checked before any work, built in a temporary folder and moved into place, never replacing
anything bcfe did not write.
"""
from __future__ import annotations

import hashlib
import json
import math
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bcfe_tools.errors import RunError

TARGETS = ("c", "ros2")
FF_VELOCITIES = ("nominal", "measured")


@dataclass(frozen=True)
class ExportResult:
    """What `bcfe export` wrote: ``out`` the folder, ``files`` its entries, ``robot`` the C
    identifier of the robot, ``n`` joints, ``block_length`` entries of the parameter block,
    ``has_model`` whether the library can compute the rigid-body terms itself, ``notes``."""

    out: Path
    files: tuple[str, ...]
    robot: str
    n: int
    block_length: int
    has_model: bool
    notes: tuple[str, ...]


def c_identifier(name: str) -> str:
    """A C identifier from a robot name ('indy7', 'my-arm.v2' → 'my_arm_v2')."""
    s = re.sub(r"[^0-9a-zA-Z_]", "_", name).lower().strip("_") or "robot"
    return f"r_{s}" if s[0].isdigit() else s


def resolve_source(folder: Path | None, config: str | None, root=None) -> Path:
    """The bcfe.toml to export: FIT_BOUND_DIR (a folder holding one), ``--config`` (a file, a
    folder holding one, or a bundled robot name for its default config), else the newest
    ``runs/*/fit-bound/bcfe.toml``. RunError naming what is missing."""
    from bcfe_tools.config.controller_file import default_config_path
    from bcfe_tools.paths import bundled_robots
    from bcfe_tools.runs import latest_stage

    if folder is not None and config is not None:
        raise RunError("give either FIT_BOUND_DIR or --config, not both")
    if folder is not None:
        p = Path(folder).expanduser()
        if not p.is_dir():
            raise RunError(f"{p}: not a folder (expected a `bcfe fit-bound` output holding bcfe.toml; "
                           "pass a config file with --config)")
        p = p / "bcfe.toml"
        if not p.is_file():
            raise RunError(f"{p}: not found (expected a `bcfe fit-bound` output folder)")
        return p
    if config is not None:
        p = Path(config).expanduser()
        if not p.exists() and config in bundled_robots():
            return default_config_path(config)
        if p.is_dir():
            p = p / "bcfe.toml"
        if not p.is_file():
            raise RunError(f"{p}: controller config not found (expected a bcfe.toml, a folder holding one, "
                           f"or a bundled robot name: {', '.join(bundled_robots())})")
        return p
    try:
        return latest_stage("fit-bound", root=root, required_file="bcfe.toml") / "bcfe.toml"
    except RunError as exc:
        raise RunError(f"{exc}; or export a bundled config with --config indy7") from None


def _c_comment(text: str) -> str:
    """``text`` safe inside a C block comment."""
    return text.replace("*/", "* /")


def _c_string(text: str) -> str:
    """A C string literal of ``text``."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _yaml_str(text: str) -> str:
    """A YAML (JSON) double-quoted scalar."""
    return json.dumps(text, ensure_ascii=False)


def _c_double(x: float) -> str:
    if math.isinf(x):
        return "HUGE_VAL" if x > 0 else "-HUGE_VAL"
    r = repr(float(x))
    return r if ("." in r or "e" in r or "n" in r) else r + ".0"


def params_header(ident: str, block: np.ndarray, joint_names, rate_hz: float, source: str, digest: str,
                  ff_velocity: str, has_model: bool) -> str:
    """The text of ``bcfe_params_<ident>.h``: the block as a constant array and its sizes."""
    up = ident.upper()
    n = len(joint_names)
    rows = []
    vals = [_c_double(v) for v in block]
    for i in range(0, len(vals), 6):
        rows.append("    " + ", ".join(vals[i:i + 6]) + ",")
    names = ", ".join(_c_string(j) for j in joint_names)
    model_note = ("the rigid-body model is included: bcfe_ctrl_step_*_model computes M, b, J, Jdq, p, R itself"
                  if has_model else "no rigid-body model (outside the library's scope): pass the terms in "
                  "with bcfe_ctrl_step_task / _joint and the hold gravity with bcfe_ctrl_set_hold")
    return f"""/*
 * bcfe_params_{ident}.h -- written by `bcfe export` from
 *   {_c_comment(source)}
 *   (sha256 {digest})
 * The controller config as the parameter block bcfe_params_load() reads (layout in
 * bcfe_controller.c); the same numbers are in bcfe_params_{ident}.bin for loading at run time.
 *
 *   bcfe_params p;  bcfe_ctrl c;
 *   bcfe_params_load(&p, bcfe_{ident}_params, BCFE_{up}_PARAMS_LENGTH, NULL);
 *   bcfe_ctrl_init(&c, &p);
 *
 * Joints in model order: {_c_comment(', '.join(joint_names))}.
 * Control rate {rate_hz:g} Hz (dt = {1.0 / rate_hz:.9g} s); feed-forward at the {ff_velocity} velocity;
 * {model_note}.
 */
#ifndef BCFE_PARAMS_{up}_H
#define BCFE_PARAMS_{up}_H

#include <math.h>

#include "bcfe_controller.h"

#if BCFE_MAX_JOINTS < {n}
#error "this robot has {n} joints: compile with -DBCFE_MAX_JOINTS={n} (or more)"
#endif
#if BCFE_MAX_BOUND_ROWS < {int(block[3])}
#error "its bound tables have up to {int(block[3])} rows: compile with -DBCFE_MAX_BOUND_ROWS={int(block[3])} (or more)"
#endif

#define BCFE_{up}_N_JOINTS {n}
#define BCFE_{up}_CONTROL_RATE_HZ {_c_double(rate_hz)}
#define BCFE_{up}_PARAMS_LENGTH {len(block)}

static const char *const bcfe_{ident}_joint_names[{n}] = {{{names}}};

static const double bcfe_{ident}_params[{len(block)}] = {{
{chr(10).join(rows)}
}};

#endif /* BCFE_PARAMS_{up}_H */
"""


def _yaml_list(xs) -> str:
    return "[" + ", ".join(_yaml_num(x) for x in xs) + "]"


def _yaml_num(x) -> str:
    if isinstance(x, str):
        return x
    x = float(x)
    return ".inf" if x == math.inf else ("-.inf" if x == -math.inf else repr(x))


def ros2_yaml(ident: str, cfg, robot, ctrl, block: np.ndarray, ff_velocity: str) -> str:
    """ros2_control parameters: the controller manager's update rate, the controller's joints,
    interfaces, gains, feed-forward, bound tables, limits, and the parameter block."""
    from bcfe_tools.control import _kernels as kern

    P = ctrl.kernel_arrays().P
    lines = [
        f"# ros2_control parameters of the bcfe bounded NRIC controller for {robot.name}, written by `bcfe export`.",
        "# The controller loads `parameter_block` with bcfe_params_load() (bcfe_controller.hpp: bcfe::Controller);",
        "# the other keys state the same numbers for people (gains, feed-forward, bounds), SI units.",
        "controller_manager:",
        "  ros__parameters:",
        f"    update_rate: {int(round(cfg.control_rate_hz))}  # [Hz]",
        "    bcfe_controller:",
        "      type: bcfe/BoundedNricController",
        "",
        "bcfe_controller:",
        "  ros__parameters:",
        f"    joints: [{', '.join(map(_yaml_str, robot.joint_names))}]",
        "    command_interfaces: [effort]",
        "    state_interfaces: [position, velocity]",
        f"    tcp_frame: {_yaml_str(robot.tcp_frame)}",
        f"    control_rate_hz: {_yaml_num(cfg.control_rate_hz)}",
        f"    feedforward_velocity: {ff_velocity}",
        "    nric:  # eq. (3)",
        f"      K: {_yaml_list(cfg.nric.K)}  # [N m s/rad]",
        f"      gamma: {_yaml_list(cfg.nric.gamma)}",
        f"      Kp: {_yaml_list(cfg.nric.Kp)}  # [1/s]",
        f"      KI: {_yaml_list(cfg.nric.KI)}  # [1/s^2]",
        "    joint_space:  # eq. (7)",
        f"      kp: {_yaml_list(cfg.joint_gains.kp)}  # [1/s^2]",
        f"      kv: {_yaml_list(cfg.joint_gains.kv)}  # [1/s]",
        "    task_space:  # eq. (8), x y z rx ry rz",
        f"      M_d: {_yaml_list(cfg.task_gains.M_d)}",
        f"      K_d: {_yaml_list(cfg.task_gains.K_d)}",
        f"      B_d: {_yaml_list(cfg.task_gains.B_d)}",
        f"    torque_limit: {_yaml_list(P[kern.P_TORQUE_LIMIT])}  # [N m], min of config and model",
        "    friction:  # feed-forward per joint",
    ]
    for j in robot.joint_names:
        fp = cfg.friction[j]
        if fp is None:
            lines.append(f"      {_yaml_str(j)}: {{model: none}}")
        else:
            kv = ", ".join(f"{k}: {_yaml_num(v)}" for k, v in fp.as_dict().items())
            lines.append(f"      {_yaml_str(j)}: {{model: {fp.model.name}, {kv}}}")
    lines.append("    bound:  # f_i(|dq|): velocity [rad/s] -> value [N m], piecewise linear, flat outside")
    for j in robot.joint_names:
        b = cfg.bound[j]
        lines.append(f"      {_yaml_str(j)}: {{velocity: {_yaml_list(b.velocity)}, value: {_yaml_list(b.value)}}}")
    if cfg.temperature:
        lines.append("    temperature:  # the feed-forward's temperature law (bcfe::Controller::set_temperature)")
        for j, c in cfg.temperature.items():
            lines.append(f"      {_yaml_str(j)}: {{a_coulomb: {_yaml_num(c.a_coulomb)}, "
                         f"a_viscous: {_yaml_num(c.a_viscous)}, t_ref: {_yaml_num(c.t_ref)}}}")
    lines.append(f"    parameter_block: {_yaml_list(block)}")
    return "\n".join(lines) + "\n"


def c_friction_codes() -> set[int]:
    """The friction kernel codes the C library evaluates: its header's ``BCFE_FRICTION_*`` enum."""
    header = (Path(__file__).parent / "c" / "bcfe_controller.h").read_text()
    return {int(m.group(1)) for m in re.finditer(r"BCFE_FRICTION_[A-Z_]+ = (\d+)", header)}


def export(folder: Path | None = None, config: str | None = None, target: str = "c", out: Path | None = None,
           overwrite: bool = False, ff_velocity: str = "nominal", root=None) -> ExportResult:
    """Write the export folder (module docstring) for a config → :class:`ExportResult`.

    Raises:
        RunError: bad target, no config, an output folder bcfe may not write.
        ConfigError: the config (or its robot) is invalid, or cannot be exported.
    """
    from bcfe_tools.config import load_config
    from bcfe_tools.control import BoundedNric, FittedBound
    from bcfe_tools.export.block import pack_block
    from bcfe_tools.export.build import source_dir
    from bcfe_tools.robot import load_robot
    from bcfe_tools.runs import check_output, default_out, staged_output

    if target not in TARGETS:
        raise RunError(f"--target '{target}' unknown (expected one of: {', '.join(TARGETS)})")
    if ff_velocity not in FF_VELOCITIES:
        raise RunError(f"--ff-velocity '{ff_velocity}' unknown (expected one of: {', '.join(FF_VELOCITIES)})")
    src = resolve_source(folder, config, root)
    out = check_output(default_out("export", after=src.parent, root=root, overwrite=overwrite) if out is None else out,
                       "export", overwrite)
    cfg = load_config(src)
    c_codes = c_friction_codes()
    for j, fp in cfg.friction.items():
        if fp is not None and fp.model.kernel_code not in c_codes:
            raise RunError(f"{src}: friction.{j}: model '{fp.model.name}' (kernel code {fp.model.kernel_code}) has no "
                           "case in the C library's bcfe_friction_ff (bcfe_controller.c/.h): the exported controller "
                           "could not apply it; add its law there (docs/architecture.md) or export another model")
    robot = load_robot(cfg.robot, tcp=cfg.tcp)
    ctrl = BoundedNric(robot, cfg, bound=FittedBound(), compensate=True, space="task" if robot.n >= 6 else "joint",
                       ff_velocity=ff_velocity)
    block = pack_block(ctrl)
    has_model = bool(block[4])
    notes = []
    if not has_model:
        notes.append("the robot's model is outside the library's rigid-body scope (revolute joints only): the "
                     "caller passes M, b, J, Jdq, p, R in and the hold gravity with bcfe_ctrl_set_hold")
    if robot.n < 6:
        notes.append(f"{robot.n} joints: joint space only (bcfe_ctrl_step_joint*; eq. (8) needs 6 joints)")
    if cfg.temperature:
        notes.append(f"{', '.join(cfg.temperature)}: the feed-forward follows the motor temperature through "
                     "bcfe_ctrl_set_temperature (without it, it holds at each joint's t_ref)")
    ident = c_identifier(robot.name)
    raw = src.read_bytes()
    digest = hashlib.sha256(raw).hexdigest()
    lib_dir = source_dir()
    with staged_output(out, "export", overwrite, root=root) as tmp:
        for f in ("bcfe_controller.h", "bcfe_controller.c"):
            shutil.copyfile(lib_dir / f, tmp / f)
        (tmp / f"bcfe_params_{ident}.h").write_text(
            params_header(ident, block, robot.joint_names, float(cfg.control_rate_hz), str(src.resolve()), digest,
                          ff_velocity, has_model), encoding="utf-8")
        (tmp / f"bcfe_params_{ident}.bin").write_bytes(block.astype("<f8").tobytes())
        if target == "ros2":
            shutil.copyfile(lib_dir / "bcfe_controller.hpp", tmp / "bcfe_controller.hpp")
            (tmp / f"bcfe_{ident}.yaml").write_text(ros2_yaml(ident, cfg, robot, ctrl, block, ff_velocity),
                                                    encoding="utf-8")
        files = sorted(p.name for p in tmp.iterdir() if not p.name.startswith("."))
        manifest = {"target": target, "robot": robot.name, "identifier": ident, "config": str(src.resolve()),
                    "config_sha256": digest, "joint_names": list(robot.joint_names), "tcp_frame": robot.tcp_frame,
                    "control_rate_hz": float(cfg.control_rate_hz), "ff_velocity": ff_velocity,
                    "block_length": int(block.size), "has_model": has_model,
                    "spaces": ["task", "joint"] if robot.n >= 6 else ["joint"], "files": files, "notes": notes}
        (tmp / "export.json").write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    return ExportResult(out, tuple(sorted([*files, "export.json"])), ident, robot.n, int(block.size), has_model,
                        tuple(notes))
