"""The controller config ``bcfe.toml`` as typed, validated models (pydantic v2, frozen).

:class:`ControllerConfig` carries everything the bounded NRIC controller needs, joint arrays
in model order; :class:`ConfigFile` is the TOML document as written (``[nominal]``,
``[limits]`` tables). Building either — from a file or in code — runs the same checks and
raises :class:`~bcfe_tools.errors.ConfigError` naming the key (and the file, while one is
read). Every key is documented in ``docs/config.md``.
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import BeforeValidator, Field, ValidationError, ValidationInfo, create_model, field_validator, model_validator

from bcfe_tools.config._validation import (
    FileModel,
    Integer,
    Number,
    String,
    Vector,
    describe,
    fail,
    nested,
    reraise,
)
from bcfe_tools.config._joints import joint_names
from bcfe_tools.errors import ConfigError, ModelError
from bcfe_tools.paths import bundled_robots, robot_file
from bcfe_tools.friction import MODELS, Params

SCHEMA_VERSION = 1

# ---- ranges of the numeric keys ----------------------------------------------------------
# One place for the admissible range of every numeric key (docs/config.md lists them). A key
# without an obvious physical range only has its sign here; add tighter ranges here.
RATE_HZ = {"ge": 100.0, "le": 20000.0}  # controller rate [Hz]: a 100 Hz .. 20 kHz loop
GAIN = {"ge": 0.0, "le": 1e7}           # gains ≥ 0 (1e300 only overflowed the tick)
POSITIVE = {"gt": 0.0, "le": 1e7}
GAMMA = {"ge": 1e-3, "le": 1e7}         # γ of eq. (3) [-]: 1/γ² ≤ 1e6 N m s/rad (a tiny γ overflowed K + 1/γ²)
VELOCITY = {"ge": 0.0, "le": 1e3}       # |q̇| breakpoints [rad/s]
TORQUE = {"ge": 0.0, "le": 1e7}         # bound values [N m]
TORQUE_LIMIT = {"ge": 1e-3, "le": 1e7}  # |τ| limits [N m]
#: Smallest plausible limits.torque as a share of the model's effort limit (check_against_robot).
MIN_TORQUE_LIMIT_SHARE = 0.01


class _ConfigModel(FileModel):
    _error: ClassVar = ConfigError

    def __eq__(self, other: object) -> bool:  # arrays inside: identity, like the frozen dataclasses before
        return self is other

    __hash__ = object.__hash__


class BoundTable(_ConfigModel):
    """Compensation bound f_i(|q̇|) of one joint (the λ law after eq. (10)).

    Attributes:
        velocity: |q̇| breakpoints [rad/s], shape (m,), strictly ascending, ≥ 0.
        value: bound at each breakpoint [N m], shape (m,), ≥ 0.

    Piecewise-linear between breakpoints, flat (first/last value) outside the table; a
    one-row table is the paper's constant bound. ``BoundTable(velocity, value)``.
    """

    velocity: Vector(**VELOCITY)
    value: Vector(**TORQUE)

    _positional: ClassVar = ("velocity", "value")

    @model_validator(mode="after")
    def _ascending(self) -> BoundTable:
        vel = self.velocity
        bad = np.nonzero(np.diff(vel) <= 0)[0]
        if bad.size:
            i = int(bad[0]) + 1
            raise fail("velocity", f"not strictly ascending at index {i} ({vel[i - 1]:g} then {vel[i]:g}); "
                       "expected ascending |q̇| values ≥ 0 [rad/s]")
        if len(self.value) != len(vel):
            raise fail("value", f"wrong length {len(self.value)} (expected {len(vel)} values [N m], as many as "
                       "'velocity')")
        return self

    @classmethod
    def constant(cls, c: float) -> BoundTable:
        """The constant bound f_i = c [N m]."""
        return cls(np.array([0.0]), np.array([float(c)]))

    def evaluate(self, abs_dq):
        """f_i at |q̇| ``abs_dq`` [rad/s] (scalar or array) -> [N m], same shape.

        A negative entry counts as its magnitude; a NaN speed (unknown) gives the table's
        smallest bound, the most conservative share for the real plant — never NaN.
        """
        a = np.abs(np.asarray(abs_dq, dtype=float))
        f = np.where(np.isnan(a), self.value.min(), np.interp(a, self.velocity, self.value))
        return f if f.ndim else f[()]


def paper_weights(n: int) -> np.ndarray:
    """The paper's weights w of the constant bound f = α w (Sec. V): 1 on the first three
    joints, 0.5 on the rest, (n,)."""
    return np.where(np.arange(n) < 3, 1.0, 0.5)


PAPER_WEIGHTS = tuple(float(w) for w in paper_weights(6))  # (1, 1, 1, .5, .5, .5) for a six-joint arm


def evaluate_bounds(tables: tuple[BoundTable, ...], abs_dq: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """f_i(|q̇_i|) for every joint: ``tables`` in joint order, ``abs_dq`` (n,) [rad/s] -> (n,) [N m]."""
    out = np.empty(len(tables)) if out is None else out
    for i, tab in enumerate(tables):
        x = abs(abs_dq[i])
        out[i] = tab.value.min() if x != x else np.interp(x, tab.velocity, tab.value)  # NaN: the smallest
    return out


def _lengths(model, fields: tuple[str, ...], info: ValidationInfo | None) -> None:
    """All vectors as long as the robot's joints (from the validation context) or as the first."""
    names = (info.context or {}).get("joint_names") if info is not None else None
    lengths = [len(getattr(model, k)) for k in fields]
    n = len(names) if names is not None else max(set(lengths), key=lengths.count)  # the odd one out is wrong
    for k, m in zip(fields, lengths):
        if m != n:
            who = f", one per joint: {', '.join(names)}" if names is not None else ", as many as the others"
            raise fail(k, f"wrong length {m} (expected {n}{who})")


class NricGains(_ConfigModel):
    """NRIC auxiliary input, eq. (3): τ_a = (K + I/γ²)(ė + Kp e + KI ∫e); arrays (n,).

    K ≥ 0 [N m s/rad], γ ≥ 1e-3 [-], Kp > 0 [1/s], KI ≥ 0 [1/s²], and Kp² > 2 KI per joint.
    """

    K: Vector(**GAIN)
    gamma: Vector(**GAMMA)
    Kp: Vector(**POSITIVE)
    KI: Vector(**GAIN)

    @model_validator(mode="after")
    def _eq3(self, info: ValidationInfo) -> NricGains:
        _lengths(self, ("K", "gamma", "Kp", "KI"), info)
        bad = np.nonzero(~(self.Kp ** 2 > 2.0 * self.KI))[0]
        if bad.size:
            i = int(bad[0])
            names = (info.context or {}).get("joint_names")
            who = f"joint '{names[i]}'" if names else f"joint index {i}"
            kp, ki = self.Kp[i], self.KI[i]
            raise fail(("KI", i), f"eq. (3) needs Kp² > 2 KI; {who} has Kp = {kp:g}, KI = {ki:g} "
                       f"(Kp² = {kp * kp:g} ≤ 2 KI = {2 * ki:g})")
        return self


class JointGains(_ConfigModel):
    """Joint-space nominal controller, eq. (7): kp [1/s²], kv [1/s], arrays (n,), ≥ 0."""

    kp: Vector(**GAIN)
    kv: Vector(**GAIN)

    @model_validator(mode="after")
    def _same_length(self, info: ValidationInfo) -> JointGains:
        _lengths(self, ("kp", "kv"), info)
        return self


class TaskGains(_ConfigModel):
    """Task-space nominal controller, eq. (8): diagonals over (x, y, z, rx, ry, rz), arrays (6,).

    M_d > 0 [kg | kg m²], K_d ≥ 0 [N/m | N m/rad], B_d ≥ 0 [N s/m | N m s/rad].
    """

    M_d: Vector(6, **POSITIVE)
    K_d: Vector(6, **GAIN)
    B_d: Vector(6, **GAIN)


# ---- friction feed-forward entries ----------------------------------------------------------

def _entry_model(model) -> type[_ConfigModel]:
    """The ``[friction.<joint>]`` table of one friction model: ``model`` and its parameters,
    each with its range as a Field constraint (from the model's :class:`~bcfe_tools.friction.Parameter`)."""
    fields = {"model": (String, ...)}
    for p in model.parameters:
        fields[p.name] = (Number(**p.field_limits()), ...)
    return create_model(f"{model.name}_friction_entry", __base__=_ConfigModel, **fields)


NO_FEEDFORWARD = "none"  # ``model = "none"``: no feed-forward on that joint
_NONE_ENTRY = create_model("none_friction_entry", __base__=_ConfigModel, model=(String, ...))
_ENTRIES: dict[object, type[_ConfigModel]] = {}  # model -> its table's schema, made at its first use
FrictionParams = Params | None


def friction_model_names() -> tuple[str, ...]:
    """The ``model`` values a ``[friction.<joint>]`` table takes: every registered friction
    model (:data:`bcfe_tools.friction.MODELS`, read at each call: models registered later
    count) and ``"none"``."""
    return (*MODELS, NO_FEEDFORWARD)


def _entry(name: str) -> type[_ConfigModel]:
    if name == NO_FEEDFORWARD:
        return _NONE_ENTRY
    model = MODELS[name]
    if model not in _ENTRIES:
        _ENTRIES[model] = _entry_model(model)
    return _ENTRIES[model]


def _friction_entry(v: Any) -> FrictionParams:
    """A ``[friction.<joint>]`` table -> the model's parameters (None for ``model = "none"``)."""
    if v is None or isinstance(v, Params):
        return v
    if not isinstance(v, dict):
        raise fail((), f"expected a table, got {describe(v)}")
    if "model" not in v:
        raise fail("model", f"missing (expected one of: {', '.join(friction_model_names())})")
    name = v["model"]
    if not isinstance(name, str) or name not in friction_model_names():
        raise fail("model", f"unknown value {name!r} (expected one of: {', '.join(friction_model_names())})")
    try:
        with nested():
            e = _entry(name).model_validate(v)
    except ValidationError as exc:
        raise reraise(exc) from None
    if name == NO_FEEDFORWARD:
        return None
    try:
        return MODELS[name].from_toml(e.model_dump())
    except ValueError as exc:
        raise fail((), f"invalid {name} parameters: {exc}") from None


FrictionEntry = Annotated[Any, BeforeValidator(_friction_entry)]


class TemperatureCoeffs(_ConfigModel):
    """``[temperature.<joint>]``: the friction feed-forward's temperature law of one joint
    (from ``bcfe identify``'s temperature fit, :mod:`bcfe_tools.identify.temperature`):
    Coulomb-like parameters × (1 + a_coulomb (T − t_ref)), viscous-like × (1 + a_viscous (T − t_ref)).

    Attributes: a_coulomb, a_viscous [1/K] (|a| ≤ 0.05); t_ref [°C], the temperature the
    ``[friction.<joint>]`` parameters hold at (−40 … 150).
    """

    a_coulomb: Number(ge=-0.05, le=0.05)
    a_viscous: Number(ge=-0.05, le=0.05)
    t_ref: Number(ge=-40.0, le=150.0)


def _temperature_joints(robot: str, names: tuple[str, ...], d: Mapping) -> None:
    for j in d:
        if j not in names:
            raise fail(("temperature", j), f"joint not in robot '{robot}' (joints: {', '.join(names)})")


def _provenance(v: Any) -> Any:
    if not isinstance(v, (str, int, float, bool)):
        raise fail((), "expected a string, number or boolean")
    return v


def resolve_robot(value: str, base_dir: Path | None = None) -> tuple[str, tuple[str, ...]]:
    """(spec, joint names) of a bundled robot name or a model path (relative to ``base_dir``);
    the names come from the file's XML (:mod:`._joints`), no simulator is built."""
    expected = f"expected a bundled robot name ({', '.join(bundled_robots())}) or a model file path"
    if value in bundled_robots():
        spec, path = value, robot_file(value)
    else:
        path = Path(value).expanduser()
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        spec = str(path.resolve())
        if not path.is_file():
            raise fail((), f"{expected}; {path}: robot model not found")
    try:
        return spec, joint_names(str(path))
    except ModelError as exc:
        raise fail((), f"{expected}; {exc}") from None


def _joint_tables(robot: str, names: tuple[str, ...], sections: dict[str, Mapping]) -> None:
    """Each section holds one table per joint of the robot, and no other."""
    for section, d in sections.items():
        for j in d:
            if j not in names:
                raise fail((section, j), f"joint not in robot '{robot}' (joints: {', '.join(names)})")
        for j in names:
            if j not in d:
                raise fail((section, j), f"missing (expected one [{section}.<joint>] table per joint of robot "
                           f"'{robot}': {', '.join(names)})")


def _friction_beyond_limits(friction: Mapping, names: tuple[str, ...], limit: np.ndarray,
                            what: str = "limits.torque", speeds: np.ndarray | None = None) -> tuple[tuple, str] | None:
    """(key, message) of the first joint whose friction exceeds its ``limit`` [N m], else None:
    a Coulomb-like level (``Fc``, ``Fs``, ``Fc_pos``, ``Fc_neg``: friction at any speed), or
    — where ``speeds`` gives the joint's velocity limit [rad/s] — the steady-state friction
    at ±that speed (a viscous amplitude such as ``Fv1`` is reached only far above ``Fv2``, so
    it is bounded through the curve, not by itself). Friction the drive cannot overcome is
    not physical: ``Fc = 1e300``, a unit slip."""
    for i, j in enumerate(names):
        p = friction.get(j)
        if p is None:
            continue
        for par in p.model.parameters:
            x = float(getattr(p, par.name))
            if par.temperature == "coulomb" and abs(x) > limit[i]:
                return (("friction", j, par.name), f"{par.name} = {x:g} N m exceeds the joint's torque limit ({what}) "
                        f"{limit[i]:g} N m: friction the drive cannot overcome is not physical (a unit slip?)")
        if speeds is not None and np.isfinite(speeds[i]):
            f = float(np.max(np.abs(p.steady_state(np.array([speeds[i], -speeds[i]])))))
            if not f <= limit[i]:
                return (("friction", j), f"{p.model.name} friction of {f:g} N m at the velocity limit "
                        f"{speeds[i]:g} rad/s exceeds the joint's torque limit ({what}) {limit[i]:g} N m: not physical")
    return None


def _friction_within_limits(friction: Mapping, names: tuple[str, ...], limit: np.ndarray) -> None:
    bad = _friction_beyond_limits(friction, names, limit)
    if bad is not None:
        raise fail(*bad)


def check_against_robot(cfg, robot) -> None:
    """ConfigError unless ``cfg``'s magnitudes are plausible for ``robot``'s model: each
    ``limits.torque`` at least :data:`MIN_TORQUE_LIMIT_SHARE` of the joint's effort limit (a
    smaller one saturates every command: ``1e-300`` ran and tracked nothing), and each
    joint's friction (its Coulomb-like levels, and the curve at the velocity limit) at most
    the effort limit (docs/reliability.md)."""
    eff = np.asarray(robot.effort_limit, dtype=float)
    for i, j in enumerate(cfg.joint_names):
        if np.isfinite(eff[i]) and cfg.torque_limit[i] < MIN_TORQUE_LIMIT_SHARE * eff[i]:
            raise ConfigError(f"key 'limits.torque[{i}]': {cfg.torque_limit[i]:g} N m on joint '{j}' is below "
                              f"{MIN_TORQUE_LIMIT_SHARE:.0%} of its effort limit {eff[i]:g} N m ({robot.path.name}); "
                              "every command would saturate")
    bad = _friction_beyond_limits(cfg.friction, cfg.joint_names, eff, f"effort limit ({robot.path.name})",
                                  np.asarray(robot.velocity_limit, dtype=float))
    if bad is not None:
        key, msg = bad
        raise ConfigError(f"key '{'.'.join(key)}': {msg}")


class ControllerConfig(_ConfigModel):
    """Everything the bounded NRIC controller needs; joint arrays in model order.

    Attributes:
        robot: bundled robot name or model path; joint_names: (n,) from that model.
        control_rate_hz: controller rate [Hz] (100 ≤ rate ≤ 20000).
        friction: joint -> feed-forward parameters (None: no feed-forward on that joint).
        bound: joint -> compensation bound table f_i(|q̇|) [N m].
        nric: eq. (3) gains; joint_gains: eq. (7); task_gains: eq. (8).
        torque_limit: |τ| limit per joint [N m], shape (n,), > 0.
        schema_version: file format version (1).
        provenance: free scalar notes (where the bound came from, coverage, ...).
        temperature: joint -> :class:`TemperatureCoeffs` for the joints whose feed-forward
            follows the motor temperature (optional; others use their parameters as given).
        tcp: the TCP frame of the model (a link or site; None: the model's default,
            :mod:`bcfe_tools.robots.tcp`); `bcfe run --tcp` overrides it.
    """

    _rename: ClassVar = {"joint_gains": ("nominal", "joint_space"), "task_gains": ("nominal", "task_space"),
                         "torque_limit": ("limits", "torque")}

    robot: String
    joint_names: tuple[String, ...]
    control_rate_hz: Number(**RATE_HZ)
    friction: Mapping[str, FrictionEntry]
    bound: Mapping[str, BoundTable]
    nric: NricGains
    joint_gains: JointGains
    task_gains: TaskGains
    torque_limit: Vector(**TORQUE_LIMIT)
    schema_version: Integer = SCHEMA_VERSION
    provenance: Mapping[str, Annotated[Any, BeforeValidator(_provenance)]] = Field(default_factory=dict)
    temperature: Mapping[str, TemperatureCoeffs] = Field(default_factory=dict)
    tcp: String | None = None

    @model_validator(mode="after")
    def _per_joint(self) -> ControllerConfig:
        names, n = self.joint_names, len(self.joint_names)
        _joint_tables(self.robot, names, {"friction": self.friction, "bound": self.bound})
        _temperature_joints(self.robot, names, self.temperature)
        object.__setattr__(self, "temperature", MappingProxyType({j: self.temperature[j] for j in names
                                                                  if j in self.temperature}))
        for section in ("friction", "bound"):
            d = getattr(self, section)
            object.__setattr__(self, section, MappingProxyType({j: d[j] for j in names}))
        for prefix, g in ((("nric",), self.nric), (("nominal", "joint_space"), self.joint_gains)):
            for k in type(g).model_fields:
                a = getattr(g, k)
                if len(a) != n:
                    raise fail(prefix + (k,), f"wrong length {len(a)} (expected {n}, one per joint: {', '.join(names)})")
        if len(self.torque_limit) != n:
            raise fail(("limits", "torque"), f"wrong length {len(self.torque_limit)} (expected {n} values [N m])")
        _friction_within_limits(self.friction, names, self.torque_limit)
        object.__setattr__(self, "provenance", MappingProxyType(dict(self.provenance)))
        return self

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_names)

    def bound_tables(self) -> tuple[BoundTable, ...]:
        """The bound tables in joint order (for :func:`evaluate_bounds`)."""
        return tuple(self.bound[j] for j in self.joint_names)

    def bound_values(self, abs_dq: np.ndarray) -> np.ndarray:
        """f_i(|q̇_i|) for all joints, ``abs_dq`` (n,) [rad/s] -> (n,) [N m]."""
        return evaluate_bounds(self.bound_tables(), abs_dq)

    def replace(self, **changes) -> ControllerConfig:
        """A copy with some fields replaced (validated again)."""
        return type(self)(**{**{k: getattr(self, k) for k in type(self).model_fields}, **changes})


class _Nominal(_ConfigModel):
    joint_space: JointGains
    task_space: TaskGains


class _Limits(_ConfigModel):
    torque: Vector(**TORQUE_LIMIT)

    @model_validator(mode="after")
    def _per_joint(self, info: ValidationInfo) -> _Limits:
        names = (info.context or {}).get("joint_names")
        if names is not None and len(self.torque) != len(names):
            raise fail("torque", f"wrong length {len(self.torque)} (expected {len(names)} values [N m])")
        return self


class ConfigFile(_ConfigModel):
    """The ``bcfe.toml`` document as written; validate with ``context={"joint_names": ...}``."""

    schema_version: Integer
    robot: String
    control_rate_hz: Number(**RATE_HZ)
    friction: dict[str, FrictionEntry]
    bound: dict[str, BoundTable]
    nric: NricGains
    nominal: _Nominal
    limits: _Limits
    provenance: dict[str, Annotated[Any, BeforeValidator(_provenance)]] = Field(default_factory=dict)
    temperature: dict[str, TemperatureCoeffs] = Field(default_factory=dict)
    tcp: String | None = None

    @field_validator("schema_version")
    @classmethod
    def _version(cls, v: int) -> int:
        if v != SCHEMA_VERSION:
            raise fail((), f"unsupported version {v} (this bcfe reads version {SCHEMA_VERSION})")
        return v

    @field_validator("robot")
    @classmethod
    def _robot(cls, v: str, info: ValidationInfo) -> str:
        """Resolve the model (relative to the context's ``base_dir``) and put its resolved
        spec and joint names into the context: the joint tables and arrays after it use them."""
        ctx = info.context if info.context is not None else {}
        spec, names = resolve_robot(v, ctx.get("base_dir"))
        ctx["robot"], ctx["joint_names"] = spec, names
        return v

    @model_validator(mode="after")
    def _per_joint(self, info: ValidationInfo) -> ConfigFile:
        """Per-joint tables: exactly the robot's joints (from the validation context)."""
        names = (info.context or {}).get("joint_names")
        if names is not None:
            _joint_tables(self.robot, names, {"friction": self.friction, "bound": self.bound})
            _temperature_joints(self.robot, names, self.temperature)
        return self
