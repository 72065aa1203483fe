"""The controller config ``bcfe.toml``: load (validating every key), save, bundled defaults.

One file carries everything the bounded NRIC controller needs: the robot, the friction
feed-forward per joint, the compensation bound f_i(|q̇|) per joint (a piecewise-linear
table), the NRIC gains of eq. (3), the nominal controller gains of eq. (7) (joint space)
and eq. (8) (task space), the control rate and the torque limits. Every key is documented
in ``docs/config.md``. Loading raises :class:`~bcfe_tools.errors.ConfigError` naming the
file, the dotted key and what was expected.

    cfg = load_config("runs/<stamp>/fit-bound/bcfe.toml")
    f = cfg.bound["joint0"].evaluate(abs(dq0))     # [N m]
"""
from __future__ import annotations

import functools
import os
import tomllib
from collections.abc import Mapping
from pathlib import Path

from bcfe_tools.bounds import _check as ck
from bcfe_tools.bounds.schema import (
    _FRICTION_KEYS,
    _JOINT_SPEC,
    _TASK_SPEC,
    _TOP_KEYS,
    FRICTION_MODELS,
    SCHEMA_VERSION,
    SOURCE,
    BoundTable,
    ControllerConfig,
    FrictionParams,
    JointGains,
    NricGains,
    TaskGains,
    _bound_arrays,
    _check_joint_keys,
    _check_nric,
    _gain_vectors,
    evaluate_bounds,
)
from bcfe_tools.errors import ConfigError, ModelError
from bcfe_tools.friction import LugreParams, StaticParams
from bcfe_tools.paths import bundled_robots, data_dir

__all__ = ["BoundTable", "ControllerConfig", "FRICTION_MODELS", "JointGains", "NricGains", "SCHEMA_VERSION",
           "TaskGains", "config_from_dict", "config_to_dict", "default_config", "default_config_path",
           "evaluate_bounds", "load_config", "save_config"]


@functools.lru_cache(maxsize=8)
def _robot_joints(spec: str) -> tuple[str, ...]:
    from bcfe_tools.robot import load_robot

    return load_robot(spec).joint_names


def _resolve_robot(w: ck.Where, value, base_dir: Path | None) -> tuple[str, tuple[str, ...]]:
    name = ck.string(w, "robot", value)
    spec = name
    if name not in bundled_robots():
        p = Path(name).expanduser()
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        spec = str(p.resolve())
    try:
        return spec, _robot_joints(spec)
    except ModelError as exc:
        raise w.fail("robot", f"expected a bundled robot name ({', '.join(bundled_robots())}) or a model "
                     f"file path; {exc}") from None


def _friction(w: ck.Where, joint: str, d) -> FrictionParams:
    key = f"friction.{joint}"
    d = ck.table(w, key, d)
    if "model" not in d:
        raise w.fail(f"{key}.model", f"missing (expected one of: {', '.join(FRICTION_MODELS)})")
    model = ck.string(w, f"{key}.model", d["model"], FRICTION_MODELS)
    params = _FRICTION_KEYS[model]
    ck.check_keys(w, key, d, ("model",) + params)
    vals = {k: ck.number(w, f"{key}.{k}", d[k], low=0.0) for k in params}
    if model == "none":
        return None
    try:
        return StaticParams(**vals) if model == "static" else LugreParams(**vals)
    except ValueError as exc:
        raise w.fail(key, f"invalid {model} parameters: {exc}") from None


def config_from_dict(raw: Mapping, source: str | os.PathLike | None = None,
                     base_dir: Path | None = None) -> ControllerConfig:
    """Validate a parsed TOML document and build the config (``source`` names it in messages;
    a relative ``robot`` path is taken relative to ``base_dir``)."""
    token = SOURCE.set(None if source is None else str(source))
    try:
        return _from_dict(ck.Where(source), raw, base_dir)
    finally:
        SOURCE.reset(token)


def _from_dict(w: ck.Where, raw: Mapping, base_dir: Path | None) -> ControllerConfig:
    ck.check_keys(w, "", raw, _TOP_KEYS, ("provenance",))
    version = ck.integer(w, "schema_version", raw["schema_version"])
    if version != SCHEMA_VERSION:
        raise w.fail("schema_version", f"unsupported version {version} (this bcfe reads version {SCHEMA_VERSION})")
    robot, names = _resolve_robot(w, raw["robot"], base_dir)
    n = len(names)
    rate = ck.number(w, "control_rate_hz", raw["control_rate_hz"], low=0.0, strict=True)
    sections = {s: ck.table(w, s, raw[s]) for s in ("friction", "bound")}
    for s, d in sections.items():
        _check_joint_keys(w, s, d, names, robot)
    friction = {j: _friction(w, j, sections["friction"][j]) for j in names}
    bound = {}
    for j in names:
        d = ck.table(w, f"bound.{j}", sections["bound"][j])
        ck.check_keys(w, f"bound.{j}", d, ("velocity", "value"))
        vel, val = _bound_arrays(w, f"bound.{j}", d["velocity"], d["value"])
        bound[j] = BoundTable(vel, val)
    nric_t = ck.table(w, "nric", raw["nric"])
    ck.check_keys(w, "nric", nric_t, ("K", "gamma", "Kp", "KI"))
    nric = NricGains(**_check_nric(w, nric_t, n, names))
    nominal = ck.table(w, "nominal", raw["nominal"])
    ck.check_keys(w, "nominal", nominal, ("joint_space", "task_space"))
    js = ck.table(w, "nominal.joint_space", nominal["joint_space"])
    ck.check_keys(w, "nominal.joint_space", js, tuple(_JOINT_SPEC))
    ts = ck.table(w, "nominal.task_space", nominal["task_space"])
    ck.check_keys(w, "nominal.task_space", ts, tuple(_TASK_SPEC))
    joint_gains = JointGains(**_gain_vectors(w, "nominal.joint_space", _JOINT_SPEC, js, n))
    task_gains = TaskGains(**_gain_vectors(w, "nominal.task_space", _TASK_SPEC, ts, 6))
    limits = ck.table(w, "limits", raw["limits"])
    ck.check_keys(w, "limits", limits, ("torque",))
    torque = ck.vector(w, "limits.torque", limits["torque"], n, low=0.0, strict=True, what=" [N m]")
    prov = dict(ck.table(w, "provenance", raw.get("provenance", {})))
    for k, v in prov.items():
        if not isinstance(v, (str, int, float, bool)):
            raise w.fail(f"provenance.{k}", "expected a string, number or boolean")
    return ControllerConfig(robot=robot, joint_names=names, control_rate_hz=rate, friction=friction,
                            bound=bound, nric=nric, joint_gains=joint_gains, task_gains=task_gains,
                            torque_limit=torque, schema_version=version, provenance=prov)


def _floats(a) -> list[float]:
    return [float(x) for x in a]


def config_to_dict(cfg: ControllerConfig) -> dict:
    """The TOML document of ``cfg`` (inverse of :func:`config_from_dict`)."""
    friction = {}
    for j in cfg.joint_names:
        p = cfg.friction[j]
        if p is None:
            friction[j] = {"model": "none"}
        else:
            friction[j] = {"model": "static" if isinstance(p, StaticParams) else "lugre", **p.as_dict()}
    doc = {
        "schema_version": int(cfg.schema_version),
        "robot": cfg.robot,
        "control_rate_hz": float(cfg.control_rate_hz),
        "friction": friction,
        "bound": {j: {"velocity": _floats(cfg.bound[j].velocity), "value": _floats(cfg.bound[j].value)}
                  for j in cfg.joint_names},
        "nric": {k: _floats(getattr(cfg.nric, k)) for k in ("K", "gamma", "Kp", "KI")},
        "nominal": {"joint_space": {k: _floats(getattr(cfg.joint_gains, k)) for k in _JOINT_SPEC},
                    "task_space": {k: _floats(getattr(cfg.task_gains, k)) for k in _TASK_SPEC}},
        "limits": {"torque": _floats(cfg.torque_limit)},
    }
    if cfg.provenance:
        doc["provenance"] = dict(cfg.provenance)
    return doc


def load_config(path: str | os.PathLike) -> ControllerConfig:
    """Read and validate a ``bcfe.toml``; ConfigError naming the file and key otherwise."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: controller config not found (expected a bcfe.toml file)")
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a UTF-8 text file (expected TOML)") from None
    return config_from_dict(raw, source=path, base_dir=path.parent)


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
    """``data/configs/<robot>_default.toml``; ConfigError listing the bundled ones otherwise."""
    path = data_dir() / "configs" / f"{robot}_default.toml"
    if not path.is_file():
        have = sorted(p.stem.removesuffix("_default") for p in (data_dir() / "configs").glob("*_default.toml"))
        raise ConfigError(f"{path}: no bundled default config for robot '{robot}' (bundled: {', '.join(have)})")
    return path


def default_config(robot: str = "indy7") -> ControllerConfig:
    """The bundled default config of a robot (``data/configs/<robot>_default.toml``)."""
    return load_config(default_config_path(robot))
