"""Plant profiles: the ground truth of the simulated robot, read from a TOML file.

Only :mod:`bcfe_tools.plant` uses profiles; identification and control see measurements
only. Every key is documented in ``docs/plant.md``. The models below validate every key
(ranges as ``Field`` constraints); a missing, unknown, mistyped or out-of-range key raises
:class:`~bcfe_tools.errors.ProfileError` naming the file and the key.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Annotated, ClassVar, Literal

from pydantic import Field, PrivateAttr, field_validator, model_validator

from bcfe_tools.config._validation import Boolean, FileModel, Integer, Number, String, fail, source
from bcfe_tools.errors import ProfileError
from bcfe_tools.paths import data_dir, plant_profile_file
from bcfe_tools.reading import load_toml

SCHEMA_VERSION = 1
# Sane ranges of the numeric keys (docs/plant.md): wide enough for any real geared arm,
# narrow enough that an absurd value (1e300, 1e-300) is refused instead of hanging the
# simulation, making it non-finite or silently ignoring the effect.
_CELSIUS = {"ge": -50.0, "le": 200.0}  # [°C]
_TORQUE = {"le": 1e4}  # [N m]
_PHASE = {"ge": -2 * math.pi, "le": 2 * math.pi}  # [rad]
_PER_K = {"ge": 0.0, "le": 0.05}  # [1/K]


class _ProfileModel(FileModel):
    _error: ClassVar = ProfileError


class JointTruth(_ProfileModel):
    """Ground-truth friction and thermal parameters of one joint (SI units).

    LuGre with Stribeck: Fc, Fs [N m] (Fs ≥ Fc), vs [rad/s], sigma0 [N m/rad],
    sigma1 [N m s/rad], sigma2 [N m s/rad]. Extra effects: load_coeff [-] (Coulomb grows by
    load_coeff·|τ_load|); ripple1, ripple2 [-] (relative amplitude at 1 and 2 cycles per
    output revolution, ripple1 + ripple2 < 1) with phases [rad]; temp_coeff_coulomb,
    temp_coeff_viscous [1/K] (relative decrease per kelvin above the reference temperature);
    thermal_resistance [K/W], thermal_time_constant [s], copper_loss [W/(N m)²] (motor
    heating per τ²).
    """

    Fc: Number(ge=0.0, **_TORQUE)
    Fs: Number(gt=0.0, **_TORQUE)
    vs: Number(ge=1e-4, le=10.0)
    sigma0: Number(gt=0.0, le=1e8)
    sigma1: Number(ge=0.0, le=1e6)
    sigma2: Number(ge=0.0, le=1e5)
    load_coeff: Number(ge=0.0, le=1.0)
    ripple1: Number(ge=0.0)
    ripple1_phase: Number(**_PHASE)
    ripple2: Number(ge=0.0)
    ripple2_phase: Number(**_PHASE)
    temp_coeff_coulomb: Number(**_PER_K)
    temp_coeff_viscous: Number(**_PER_K)
    thermal_resistance: Number(ge=0.0, le=100.0)
    thermal_time_constant: Number(ge=0.1, le=1e6)
    copper_loss: Number(ge=0.0, le=1.0)

    @model_validator(mode="after")
    def _consistent(self) -> JointTruth:
        if self.Fs < self.Fc:
            raise fail("Fs", f"must be ≥ Fc ({self.Fc:g}), got {self.Fs:g}")
        if self.ripple1 + self.ripple2 >= 1.0:
            raise fail("ripple1", f"ripple1 + ripple2 must be < 1, got {self.ripple1:g} + {self.ripple2:g}")
        return self


class Effects(_ProfileModel):
    """Switches of the effects the fitted models do not capture (each on by default)."""

    load_dependent_coulomb: Boolean = True
    ripple: Boolean = True
    thermal: Boolean = True


#: Longest measurement delay a profile may ask for [control ticks].
MAX_LATENCY_TICKS = 1000


class Sensors(_ProfileModel):
    """Sensor model: encoder_counts per motor revolution (joint resolution = 2π /
    (counts · gear ratio)) [-]; encoder_noise: Gaussian jitter σ added to the true position
    before quantisation [counts]; velocity_filter_hz: first-order filter on the differenced
    encoder [Hz]; torque_noise: noise σ of the torque reading as a fraction of the effort
    limit [-]; latency_ticks: control periods of measurement delay (0 … 1000);
    temp_resolution [K]."""

    encoder_counts: Annotated[Integer, Field(ge=1, le=2**32)] = 65536
    encoder_noise: Number(ge=0.0, le=100.0) = 0.5
    velocity_filter_hz: Number(gt=0.0, le=1e5) = 200.0
    torque_noise: Number(ge=0.0, le=1.0) = 0.003
    latency_ticks: Annotated[Integer, Field(ge=0, le=MAX_LATENCY_TICKS)] = 1
    temp_resolution: Number(ge=0.0, le=10.0) = 0.1


class Drive(_ProfileModel):
    """The drive between command and joint: torque_noise: current-loop ripple on the
    APPLIED torque, σ per plant step (profile ``dt``) as a fraction of the effort limit [-]
    (held over a control period of m steps with σ/√m: the same low-frequency power);
    friction_scale: every joint's friction level (Fc, Fs, σ2, load_coeff) × this factor
    [-] (a cold, worn or run-in joint against the identified model), 0 < S ≤ 10."""

    torque_noise: Number(ge=0.0, le=1.0) = 0.001
    friction_scale: Number(gt=0.0, le=10.0) = 1.0


class Thermal(_ProfileModel):
    """ambient, initial and reference temperature [°C] (friction is nominal at reference)."""

    ambient: Number(**_CELSIUS) = 25.0
    initial: Number(**_CELSIUS) = 25.0
    reference: Number(**_CELSIUS) = 25.0


class PlateMaterial(_ProfileModel):
    """Contact of the plate with the tool: MuJoCo solref (timeconst [s], dampratio [-]),
    solimp (dmin, dmax, width [m]) and sliding friction coefficient [-]."""

    timeconst: Number(gt=0.0, le=1.0) = 0.01
    dampratio: Number(ge=0.0, le=10.0) = 1.0
    solimp: Annotated[tuple[Number(ge=0.0, lt=1.0), Number(ge=0.0, lt=1.0), Number(ge=0.0, le=1.0)],
                      Field()] = (0.9, 0.95, 0.001)
    friction: Number(ge=0.0, le=10.0) = 0.4

    @field_validator("solimp", mode="before")
    @classmethod
    def _three(cls, v):
        if not isinstance(v, (list, tuple)) or len(v) != 3:
            raise fail((), f"expected a list of 3 numbers, got {v!r}")
        return tuple(v)


class Profile(_ProfileModel):
    """A validated plant profile. ``joints`` maps joint name → :class:`JointTruth`, in the
    file's order; ``source`` is the file it came from (for messages)."""

    schema_version: Literal[1]
    robot: Annotated[String, Field(min_length=1)]
    dt: Number(ge=1e-5, le=0.01)  # [s]; 0.1 s made MuJoCo diverge, 1e-9 s never finished
    substeps: Annotated[Integer, Field(ge=1, le=100)] = 1
    effects: Effects = Effects()
    sensors: Sensors = Sensors()
    drive: Drive = Drive()
    thermal: Thermal = Thermal()
    plate: PlateMaterial = PlateMaterial()
    joints: dict[str, JointTruth]
    _source: str = PrivateAttr(default="<profile>")

    @field_validator("schema_version", mode="before")
    @classmethod
    def _version(cls, v):
        if v != SCHEMA_VERSION or isinstance(v, bool):
            raise fail((), f"must be {SCHEMA_VERSION}, got {v!r}")
        return v

    @field_validator("joints")
    @classmethod
    def _some(cls, v: dict) -> dict:
        if not v:
            raise fail((), "table [joints] is empty (expected one [joints.<name>] per joint)")
        return v

    @property
    def source(self) -> str:
        """The file this profile was read from."""
        return self._source

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.joints)

    def replace(self, **changes) -> Profile:
        """A validated copy with some top-level fields changed, e.g. ``replace(substeps=4)``."""
        return self._copy(lambda d: d.update(changes))

    def _copy(self, edit) -> Profile:
        d = {k: getattr(self, k) for k in type(self).model_fields}
        edit(d)
        with source(self._source):
            out = type(self).model_validate(d)
        out._source = self._source
        return out

    def with_effects(self, **switches: bool) -> Profile:
        """A copy with some effects switched, e.g. ``with_effects(ripple=False)``."""
        return self.replace(effects={**self.effects.model_dump(), **switches})

    def with_sensors(self, **fields) -> Profile:
        """A copy with some sensor fields changed, e.g. ``with_sensors(latency_ticks=3)``."""
        return self.replace(sensors={**self.sensors.model_dump(), **fields})

    def with_drive(self, **fields) -> Profile:
        """A copy with some drive fields changed, e.g. ``with_drive(friction_scale=1.5)``."""
        return self.replace(drive={**self.drive.model_dump(), **fields})

    def with_thermal(self, **fields) -> Profile:
        """A copy with some temperatures changed [°C], e.g. ``with_thermal(initial=5.0)``."""
        return self.replace(thermal={**self.thermal.model_dump(), **fields})

    def with_joint(self, name: str, **fields: float) -> Profile:
        """A copy with some ground-truth parameters of one joint changed."""
        if name not in self.joints:
            raise ProfileError(f"{self._source}: no joint '{name}' (joints: {', '.join(self.joints)})")
        joints = dict(self.joints)
        joints[name] = {**joints[name].model_dump(), **fields}
        return self.replace(joints=joints)


def bundled_profiles() -> list[str]:
    """Names of the bundled plant profiles (``data/plants/*.toml``)."""
    return sorted(p.stem for p in (data_dir() / "plants").glob("*.toml"))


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
    doc = load_toml(path, ProfileError, "a plant profile (TOML)")
    with source(str(path)):
        prof = Profile.model_validate(doc)
    prof._source = str(path)
    return prof
