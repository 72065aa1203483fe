"""Reading and writing ``bcfe.toml``: :func:`load_config`, :func:`save_config`, bundled defaults.

    cfg = load_config("runs/<stamp>/fit-bound/bcfe.toml")
    f = cfg.bound["joint0"].evaluate(abs(dq0))     # [N m]

Loading validates every key (:mod:`bcfe_tools.config.controller`) and raises
:class:`~bcfe_tools.errors.ConfigError` naming the file, the dotted key and what was
expected. The robot's joint names are read from its model file without building simulators.
"""
from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from bcfe_tools.config._validation import source
from bcfe_tools.config.controller import NO_FEEDFORWARD, ConfigFile, ControllerConfig
from bcfe_tools.errors import ConfigError
from bcfe_tools.paths import data_dir, is_plain_name
from bcfe_tools.reading import load_toml


def config_from_dict(raw: Mapping, source_name: str | os.PathLike | None = None,
                     base_dir: Path | None = None) -> ControllerConfig:
    """Validate a parsed TOML document and build the config (``source_name`` names it in
    messages; a relative ``robot`` path is taken relative to ``base_dir``)."""
    with source(source_name):
        if not isinstance(raw, Mapping):
            raise ConfigError(f"{source_name or '<config>'}: expected a TOML document")
        ctx = {"base_dir": base_dir}
        doc = ConfigFile.model_validate(dict(raw), context=ctx)  # the robot's validator adds joint_names
        return ControllerConfig(robot=ctx["robot"], joint_names=ctx["joint_names"], control_rate_hz=doc.control_rate_hz,
                                friction=doc.friction, bound=doc.bound, nric=doc.nric,
                                joint_gains=doc.nominal.joint_space, task_gains=doc.nominal.task_space,
                                torque_limit=doc.limits.torque, schema_version=doc.schema_version,
                                provenance=doc.provenance, temperature=doc.temperature, tcp=doc.tcp)


def _floats(a) -> list[float]:
    return [float(x) for x in a]


def config_to_dict(cfg: ControllerConfig) -> dict:
    """The TOML document of ``cfg`` (inverse of :func:`config_from_dict`)."""
    friction = {}
    for j in cfg.joint_names:
        p = cfg.friction[j]
        friction[j] = {"model": NO_FEEDFORWARD} if p is None else p.model.to_toml(p)
    doc = {
        "schema_version": int(cfg.schema_version),
        "robot": cfg.robot,
        **({"tcp": cfg.tcp} if cfg.tcp is not None else {}),
        "control_rate_hz": float(cfg.control_rate_hz),
        "friction": friction,
        "bound": {j: {"velocity": _floats(cfg.bound[j].velocity), "value": _floats(cfg.bound[j].value)}
                  for j in cfg.joint_names},
        "nric": {k: _floats(getattr(cfg.nric, k)) for k in ("K", "gamma", "Kp", "KI")},
        "nominal": {"joint_space": {k: _floats(getattr(cfg.joint_gains, k)) for k in ("kp", "kv")},
                    "task_space": {k: _floats(getattr(cfg.task_gains, k)) for k in ("M_d", "K_d", "B_d")}},
        "limits": {"torque": _floats(cfg.torque_limit)},
    }
    if cfg.temperature:
        doc["temperature"] = {j: {k: float(getattr(c, k)) for k in ("a_coulomb", "a_viscous", "t_ref")}
                              for j, c in cfg.temperature.items()}
    if cfg.provenance:
        doc["provenance"] = dict(cfg.provenance)
    return doc


def load_config(path: str | os.PathLike) -> ControllerConfig:
    """Read and validate a ``bcfe.toml``; ConfigError naming the file and key otherwise."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: controller config not found (expected a bcfe.toml file)")
    raw = load_toml(path, ConfigError, "a bcfe.toml controller config")
    return config_from_dict(raw, source_name=path, base_dir=path.parent)


def save_config(cfg: ControllerConfig, path: str | os.PathLike, header: str | None = None) -> Path:
    """Write ``cfg`` as TOML (atomically); ``header`` lines become leading ``#`` comments."""
    import tomli_w

    path = Path(path)
    text = tomli_w.dumps(config_to_dict(cfg))
    lines = [f"# {ln}".rstrip() for ln in (header or "").splitlines()]
    lines.append("# Every key is documented in docs/config.md.")
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text("\n".join(lines) + "\n" + text, encoding="utf-8")
    os.replace(tmp, path)
    return path


def default_config_path(robot: str = "indy7") -> Path:
    """``data/configs/<robot>_default.toml``; ConfigError listing the bundled ones otherwise
    (also for a ``robot`` that is not a plain name: a name never reaches outside data/)."""
    path = data_dir() / "configs" / f"{robot}_default.toml"
    if not is_plain_name(robot) or not path.is_file():
        have = sorted(p.stem.removesuffix("_default") for p in (data_dir() / "configs").glob("*_default.toml"))
        raise ConfigError(f"{path}: no bundled default config for robot '{robot}' (bundled: {', '.join(have)})")
    return path


def default_config(robot: str = "indy7") -> ControllerConfig:
    """The bundled default config of a robot (``data/configs/<robot>_default.toml``)."""
    return load_config(default_config_path(robot))
