"""The value types of the controller config (``bcfe.toml``), each checked at construction.

:mod:`bcfe_tools.bounds.config` reads and writes them; see that module and ``docs/config.md``.
Construction raises :class:`~bcfe_tools.errors.ConfigError` naming the dotted key; while a
file is being loaded the message also names the file (:data:`SOURCE`).
"""
from __future__ import annotations

import contextvars
import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from bcfe_tools.bounds import _check as ck
from bcfe_tools.friction import LugreParams, StaticParams

SCHEMA_VERSION = 1
FRICTION_MODELS = ("static", "lugre", "none")
_FRICTION_KEYS = {"static": ("Fc", "Fv1", "Fv2"),
                  "lugre": ("Fc", "Fs", "vs", "sigma0", "sigma1", "sigma2"),
                  "none": ()}
_TOP_KEYS = ("schema_version", "robot", "control_rate_hz", "friction", "bound", "nric", "nominal", "limits")
SOURCE: contextvars.ContextVar[str | None] = contextvars.ContextVar("bcfe_config_source", default=None)


def _w() -> ck.Where:
    return ck.Where(SOURCE.get())


def _bound_arrays(w: ck.Where, key: str, velocity, value) -> tuple[np.ndarray, np.ndarray]:
    vel = ck.vector(w, f"{key}.velocity", velocity, None, low=0.0, what=" [rad/s]")
    bad = np.nonzero(np.diff(vel) <= 0)[0]
    if bad.size:
        i = int(bad[0]) + 1
        raise w.fail(f"{key}.velocity", f"not strictly ascending at index {i} "
                     f"({vel[i - 1]:g} then {vel[i]:g}); expected ascending |q̇| values ≥ 0 [rad/s]")
    val = ck.vector(w, f"{key}.value", value, len(vel), low=0.0,
                    what=f" [N m], as many as '{key}.velocity'")
    return vel, val


@dataclass(frozen=True, eq=False)
class BoundTable:
    """Compensation bound f_i(|q̇|) of one joint (the λ law after eq. (10)).

    Attributes:
        velocity: |q̇| breakpoints [rad/s], shape (m,), strictly ascending, ≥ 0.
        value: bound at each breakpoint [N m], shape (m,), ≥ 0.

    Piecewise-linear between breakpoints, flat (first/last value) outside the table; a
    one-row table is the paper's constant bound.
    """

    velocity: np.ndarray
    value: np.ndarray

    def __post_init__(self) -> None:
        vel, val = _bound_arrays(_w(), "bound", self.velocity, self.value)
        object.__setattr__(self, "velocity", vel)
        object.__setattr__(self, "value", val)

    @classmethod
    def constant(cls, c: float) -> BoundTable:
        """The constant bound f_i = c [N m]."""
        return cls(np.array([0.0]), np.array([float(c)]))

    def evaluate(self, abs_dq):
        """f_i at |q̇| ``abs_dq`` [rad/s] (scalar or array) -> [N m], same shape."""
        return np.interp(abs_dq, self.velocity, self.value)


def evaluate_bounds(tables: tuple[BoundTable, ...], abs_dq: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """f_i(|q̇_i|) for every joint: ``tables`` in joint order, ``abs_dq`` (n,) [rad/s] -> (n,) [N m]."""
    out = np.empty(len(tables)) if out is None else out
    for i, tab in enumerate(tables):
        out[i] = np.interp(abs_dq[i], tab.velocity, tab.value)
    return out


def _gain_vectors(w: ck.Where, prefix: str, spec: dict[str, tuple[float, bool]], values: Mapping,
                  n: int | None) -> dict[str, np.ndarray]:
    """Check each gain vector (length ``n``, or equal to the first one's) against its lower bound."""
    out: dict[str, np.ndarray] = {}
    for k, (low, strict) in spec.items():
        m = n if n is not None else (len(next(iter(out.values()))) if out else None)
        out[k] = ck.vector(w, f"{prefix}.{k}", values[k], m, low=low, strict=strict)
    return out


_NRIC_SPEC = {"K": (0.0, False), "gamma": (0.0, True), "Kp": (0.0, True), "KI": (0.0, False)}
_JOINT_SPEC = {"kp": (0.0, False), "kv": (0.0, False)}
_TASK_SPEC = {"M_d": (0.0, True), "K_d": (0.0, False), "B_d": (0.0, False)}


def _check_nric(w: ck.Where, g: Mapping, n: int | None, names: tuple[str, ...] | None = None) -> dict:
    v = _gain_vectors(w, "nric", _NRIC_SPEC, g, n)
    bad = np.nonzero(~(v["Kp"] ** 2 > 2.0 * v["KI"]))[0]
    if bad.size:
        i = int(bad[0])
        who = f"joint '{names[i]}'" if names else f"joint index {i}"
        kp, ki = v["Kp"][i], v["KI"][i]
        raise w.fail(f"nric.KI[{i}]", f"eq. (3) needs Kp² > 2 KI; {who} has Kp = {kp:g}, KI = {ki:g} "
                     f"(Kp² = {kp * kp:g} ≤ 2 KI = {2 * ki:g})")
    return v


@dataclass(frozen=True, eq=False)
class NricGains:
    """NRIC auxiliary input, eq. (3): τ_a = (K + I/γ²)(ė + Kp e + KI ∫e); arrays (n,).

    K ≥ 0 [N m s/rad], γ > 0 [-], Kp > 0 [1/s], KI ≥ 0 [1/s²], and Kp² > 2 KI per joint.
    """

    K: np.ndarray
    gamma: np.ndarray
    Kp: np.ndarray
    KI: np.ndarray

    def __post_init__(self) -> None:
        for k, a in _check_nric(_w(), dataclasses.asdict(self), None).items():
            object.__setattr__(self, k, a)


@dataclass(frozen=True, eq=False)
class JointGains:
    """Joint-space nominal controller, eq. (7): kp [1/s²], kv [1/s], arrays (n,), ≥ 0."""

    kp: np.ndarray
    kv: np.ndarray

    def __post_init__(self) -> None:
        for k, a in _gain_vectors(_w(), "nominal.joint_space", _JOINT_SPEC, dataclasses.asdict(self), None).items():
            object.__setattr__(self, k, a)


@dataclass(frozen=True, eq=False)
class TaskGains:
    """Task-space nominal controller, eq. (8): diagonals over (x, y, z, rx, ry, rz), arrays (6,).

    M_d > 0 [kg | kg m²], K_d ≥ 0 [N/m | N m/rad], B_d ≥ 0 [N s/m | N m s/rad].
    """

    M_d: np.ndarray
    K_d: np.ndarray
    B_d: np.ndarray

    def __post_init__(self) -> None:
        for k, a in _gain_vectors(_w(), "nominal.task_space", _TASK_SPEC, dataclasses.asdict(self), 6).items():
            object.__setattr__(self, k, a)


FrictionParams = StaticParams | LugreParams | None


def _check_joint_keys(w: ck.Where, section: str, d: Mapping, names: tuple[str, ...], robot: str) -> None:
    for j in d:
        if j not in names:
            raise w.fail(f"{section}.{j}", f"joint not in robot '{robot}' (joints: {', '.join(names)})")
    for j in names:
        if j not in d:
            raise w.fail(f"{section}.{j}", f"missing (expected one [{section}.<joint>] table per joint of "
                         f"robot '{robot}': {', '.join(names)})")


@dataclass(frozen=True, eq=False)
class ControllerConfig:
    """Everything the bounded NRIC controller needs; joint arrays in model order.

    Attributes:
        robot: bundled robot name or model path; joint_names: (n,) from that model.
        control_rate_hz: controller rate [Hz] (> 0).
        friction: joint -> feed-forward parameters (None: no feed-forward on that joint).
        bound: joint -> compensation bound table f_i(|q̇|) [N m].
        nric: eq. (3) gains; joint_gains: eq. (7); task_gains: eq. (8).
        torque_limit: |τ| limit per joint [N m], shape (n,), > 0.
        schema_version: file format version (1).
        provenance: free scalar notes (where the bound came from, coverage, ...).
    """

    robot: str
    joint_names: tuple[str, ...]
    control_rate_hz: float
    friction: Mapping[str, FrictionParams]
    bound: Mapping[str, BoundTable]
    nric: NricGains
    joint_gains: JointGains
    task_gains: TaskGains
    torque_limit: np.ndarray
    schema_version: int = SCHEMA_VERSION
    provenance: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        w, names, n = _w(), tuple(self.joint_names), len(self.joint_names)
        object.__setattr__(self, "joint_names", names)
        ck.number(w, "control_rate_hz", self.control_rate_hz, low=0.0, strict=True)
        for section, d in (("friction", self.friction), ("bound", self.bound)):
            _check_joint_keys(w, section, d, names, self.robot)
            object.__setattr__(self, section, MappingProxyType({j: d[j] for j in names}))
        for prefix, g in (("nric", self.nric), ("nominal.joint_space", self.joint_gains)):
            for k, a in dataclasses.asdict(g).items():
                if len(a) != n:
                    raise w.fail(f"{prefix}.{k}", f"wrong length {len(a)} (expected {n}, one per joint: {', '.join(names)})")
        object.__setattr__(self, "torque_limit", ck.vector(w, "limits.torque", self.torque_limit, n, low=0.0, strict=True))
        object.__setattr__(self, "provenance", MappingProxyType(dict(self.provenance)))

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
        return dataclasses.replace(self, **changes)


