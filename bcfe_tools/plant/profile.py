"""Plant profiles: the ground truth of the simulated robot, read from a TOML file.

Only :mod:`bcfe_tools.plant` reads profiles; identification and control see measurements
only. Every key is documented in ``docs/plant.md``. Validation happens once, here: a
missing, unknown, mistyped or out-of-range key raises :class:`ProfileError` naming the
file and the key.
"""
from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path

from bcfe_tools.errors import ProfileError
from bcfe_tools.paths import data_dir, plant_profile_file

SCHEMA_VERSION = 1

# key -> (lower bound, strict?) ; None = any finite real
_JOINT_KEYS: dict[str, tuple[float | None, bool]] = {
    "Fc": (0.0, False), "Fs": (0.0, True), "vs": (0.0, True),
    "sigma0": (0.0, True), "sigma1": (0.0, False), "sigma2": (0.0, False),
    "load_coeff": (0.0, False),
    "ripple1": (0.0, False), "ripple1_phase": (None, False),
    "ripple2": (0.0, False), "ripple2_phase": (None, False),
    "temp_coeff_coulomb": (0.0, False), "temp_coeff_viscous": (0.0, False),
    "thermal_resistance": (0.0, False), "thermal_time_constant": (0.0, True),
    "copper_loss": (0.0, False),
}


@dataclass(frozen=True)
class JointTruth:
    """Ground-truth friction and thermal parameters of one joint (SI units).

    LuGre with Stribeck: Fc, Fs [N m] (Fs ≥ Fc), vs [rad/s], sigma0 [N m/rad],
    sigma1 [N m s/rad], sigma2 [N m s/rad]. Extra effects: load_coeff [-] (Coulomb grows by
    load_coeff·|τ_load|); ripple1, ripple2 [-] (relative amplitude at 1 and 2 cycles per
    output revolution) with phases [rad]; temp_coeff_coulomb, temp_coeff_viscous [1/K]
    (relative decrease per kelvin above the reference temperature); thermal_resistance
    [K/W], thermal_time_constant [s], copper_loss [W/(N m)²] (motor heating per τ²).
    """

    Fc: float
    Fs: float
    vs: float
    sigma0: float
    sigma1: float
    sigma2: float
    load_coeff: float
    ripple1: float
    ripple1_phase: float
    ripple2: float
    ripple2_phase: float
    temp_coeff_coulomb: float
    temp_coeff_viscous: float
    thermal_resistance: float
    thermal_time_constant: float
    copper_loss: float


@dataclass(frozen=True)
class Effects:
    """Switches of the effects the fitted models do not capture (each on by default)."""

    load_dependent_coulomb: bool = True
    ripple: bool = True
    thermal: bool = True


@dataclass(frozen=True)
class Sensors:
    """Sensor model: encoder_counts per motor revolution (joint resolution = 2π /
    (counts · gear ratio)) [-]; velocity_filter_hz: first-order filter on the differenced
    encoder [Hz]; torque_noise: current-loop noise σ as a fraction of the effort limit [-];
    latency_ticks: 0 or 1 control periods of measurement delay; temp_resolution [K]."""

    encoder_counts: int = 65536
    velocity_filter_hz: float = 200.0
    torque_noise: float = 0.003
    latency_ticks: int = 0
    temp_resolution: float = 0.1


@dataclass(frozen=True)
class Thermal:
    """ambient, initial and reference temperature [°C] (friction is nominal at reference)."""

    ambient: float = 25.0
    initial: float = 25.0
    reference: float = 25.0


@dataclass(frozen=True)
class PlateMaterial:
    """Contact of the plate with the tool: MuJoCo solref (timeconst [s], dampratio [-]),
    solimp (dmin, dmax, width [m]) and sliding friction coefficient [-]."""

    timeconst: float = 0.01
    dampratio: float = 1.0
    solimp: tuple[float, float, float] = (0.9, 0.95, 0.001)
    friction: float = 0.4


@dataclass(frozen=True)
class Profile:
    """A validated plant profile. ``joints`` maps joint name → :class:`JointTruth`, in the
    file's order; ``source`` is the file it came from (for messages)."""

    source: str
    robot: str
    dt: float
    substeps: int
    joints: dict[str, JointTruth]
    effects: Effects
    sensors: Sensors
    thermal: Thermal
    plate: PlateMaterial

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.joints)

    def with_effects(self, **switches: bool) -> "Profile":
        """A copy with some effects switched, e.g. ``with_effects(ripple=False)``."""
        return dataclasses.replace(self, effects=dataclasses.replace(self.effects, **switches))

    def with_sensors(self, **fields) -> "Profile":
        """A copy with some sensor fields changed, e.g. ``with_sensors(latency_ticks=1)``."""
        return dataclasses.replace(self, sensors=dataclasses.replace(self.sensors, **fields))

    def with_joint(self, name: str, **fields: float) -> "Profile":
        """A copy with some ground-truth parameters of one joint changed."""
        if name not in self.joints:
            raise ProfileError(f"{self.source}: no joint '{name}' (joints: {', '.join(self.joints)})")
        unknown = sorted(set(fields) - set(_JOINT_KEYS))
        if unknown:
            raise ProfileError(f"{self.source}: unknown key 'joints.{name}.{unknown[0]}'")
        for key, value in fields.items():
            lower, strict = _JOINT_KEYS[key]
            _real(self.source, f"joints.{name}.{key}", value, lower, strict)
        joints = dict(self.joints)
        joints[name] = dataclasses.replace(joints[name], **{k: float(v) for k, v in fields.items()})
        if joints[name].Fs < joints[name].Fc:
            raise ProfileError(f"{self.source}: key 'joints.{name}.Fs' must be ≥ Fc")
        return dataclasses.replace(self, joints=joints)


def bundled_profiles() -> list[str]:
    """Names of the bundled plant profiles (``data/plants/*.toml``)."""
    return sorted(p.stem for p in (data_dir() / "plants").glob("*.toml"))


def _real(src: str, key: str, value, lower: float | None = None, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ProfileError(f"{src}: key '{key}' must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ProfileError(f"{src}: key '{key}' must be finite, got {value!r}")
    if lower is not None and (x <= lower if strict else x < lower):
        raise ProfileError(f"{src}: key '{key}' must be {'>' if strict else '≥'} {lower:g}, got {x:g}")
    return x


def _table(src: str, doc: dict, key: str, required: bool = True) -> dict:
    if key not in doc:
        if required:
            raise ProfileError(f"{src}: missing table [{key}]")
        return {}
    if not isinstance(doc[key], dict):
        raise ProfileError(f"{src}: '{key}' must be a table [{key}]")
    return doc[key]


def _no_unknown(src: str, table: dict, allowed, where: str) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ProfileError(f"{src}: unknown key '{where}{unknown[0]}' (allowed: {', '.join(allowed)})")


def _dataclass_from(src: str, cls, table: dict, prefix: str):
    fields = {f.name: f for f in dataclasses.fields(cls)}
    _no_unknown(src, table, fields, prefix)
    values = {}
    for name, value in table.items():
        default = fields[name].default
        key = f"{prefix}{name}"
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ProfileError(f"{src}: key '{key}' must be true or false, got {value!r}")
            values[name] = value
        elif isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ProfileError(f"{src}: key '{key}' must be a non-negative integer, got {value!r}")
            values[name] = value
        elif isinstance(default, tuple):
            if not isinstance(value, list) or len(value) != len(default):
                raise ProfileError(f"{src}: key '{key}' must be a list of {len(default)} numbers, got {value!r}")
            values[name] = tuple(_real(src, f"{key}[{k}]", v, 0.0) for k, v in enumerate(value))
        else:
            values[name] = _real(src, key, value, 0.0)
    return cls(**values)


def _parse(src: str, doc: dict) -> Profile:
    _no_unknown(src, doc, ("schema_version", "robot", "dt", "substeps", "effects", "sensors",
                           "thermal", "plate", "joints"), "")
    for key in ("schema_version", "robot", "dt", "joints"):
        if key not in doc:
            raise ProfileError(f"{src}: missing key '{key}'")
    if doc["schema_version"] != SCHEMA_VERSION:
        raise ProfileError(f"{src}: key 'schema_version' must be {SCHEMA_VERSION}, got {doc['schema_version']!r}")
    if not isinstance(doc["robot"], str) or not doc["robot"]:
        raise ProfileError(f"{src}: key 'robot' must be a robot name (string), got {doc['robot']!r}")
    dt = _real(src, "dt", doc["dt"], 0.0, strict=True)
    substeps = doc.get("substeps", 1)
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ProfileError(f"{src}: key 'substeps' must be an integer ≥ 1, got {substeps!r}")
    effects = _dataclass_from(src, Effects, _table(src, doc, "effects", False), "effects.")
    sensors = _dataclass_from(src, Sensors, _table(src, doc, "sensors", False), "sensors.")
    if sensors.latency_ticks not in (0, 1):
        raise ProfileError(f"{src}: key 'sensors.latency_ticks' must be 0 or 1, got {sensors.latency_ticks}")
    if sensors.velocity_filter_hz <= 0:
        raise ProfileError(f"{src}: key 'sensors.velocity_filter_hz' must be > 0, got {sensors.velocity_filter_hz:g}")
    if sensors.encoder_counts < 1:
        raise ProfileError(f"{src}: key 'sensors.encoder_counts' must be ≥ 1, got {sensors.encoder_counts}")
    thermal_t = _table(src, doc, "thermal", False)
    _no_unknown(src, thermal_t, ("ambient", "initial", "reference"), "thermal.")
    thermal = Thermal(**{k: _real(src, f"thermal.{k}", v, -273.15) for k, v in thermal_t.items()})
    plate = _dataclass_from(src, PlateMaterial, _table(src, doc, "plate", False), "plate.")
    if plate.timeconst <= 0:
        raise ProfileError(f"{src}: key 'plate.timeconst' must be > 0, got {plate.timeconst:g}")
    joints_t = _table(src, doc, "joints")
    if not joints_t:
        raise ProfileError(f"{src}: table [joints] is empty (expected one [joints.<name>] per joint)")
    joints = {}
    for name, jt in joints_t.items():
        if not isinstance(jt, dict):
            raise ProfileError(f"{src}: 'joints.{name}' must be a table [joints.{name}]")
        _no_unknown(src, jt, _JOINT_KEYS, f"joints.{name}.")
        values = {}
        for key, (lower, strict) in _JOINT_KEYS.items():
            if key not in jt:
                raise ProfileError(f"{src}: missing key 'joints.{name}.{key}'")
            values[key] = _real(src, f"joints.{name}.{key}", jt[key], lower, strict)
        if values["Fs"] < values["Fc"]:
            raise ProfileError(f"{src}: key 'joints.{name}.Fs' must be ≥ Fc ({values['Fc']:g}), got {values['Fs']:g}")
        if values["ripple1"] + values["ripple2"] >= 1.0:
            raise ProfileError(f"{src}: keys 'joints.{name}.ripple1' + 'ripple2' must be < 1")
        joints[name] = JointTruth(**values)
    return Profile(source=src, robot=doc["robot"], dt=dt, substeps=substeps, joints=joints,
                   effects=effects, sensors=sensors, thermal=thermal, plate=plate)


def load_profile(name_or_path: str | os.PathLike) -> Profile:
    """Load and validate a plant profile: a bundled name (``"indy7_default"``) or a .toml path.

    Raises:
        ProfileError: missing or unparsable file, missing/unknown/invalid key; the message
            names the file and the key.
    """
    text = str(name_or_path)
    if text in bundled_profiles():
        path = plant_profile_file(text)
    else:
        path = Path(text).expanduser()
        if not path.is_file():
            raise ProfileError(
                f"{path}: plant profile not found (give a bundled name: "
                f"{', '.join(bundled_profiles())}, or a path to a .toml file)"
            )
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ProfileError(f"{path}: not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ProfileError(f"{path}: cannot read the plant profile: {exc}") from None
    return _parse(str(path), doc)
