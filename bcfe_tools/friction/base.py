"""The protocol every friction model implements, and its generic parts.

A model is one object (one module under :mod:`bcfe_tools.friction`) with

- ``name`` (the ``model = "..."`` of ``bcfe.toml``) and ``parameters``: named
  :class:`Parameter` objects with units and bounds, in a fixed order; ``flatten`` /
  ``unflatten`` turn a parameter set into a vector and back (for optimisers, in the spirit
  of MuJoCo ``sysid``'s parameter objects);
- ``steady_state(velocity, params, sign=None)``: the friction torque at constant velocity,
  written once for numpy arrays and casadi symbols (``params``: the model's parameter
  object, a mapping name → value, or a vector in ``parameters`` order, numeric or symbolic);
- ``kernel_code`` and ``kernel_params(params)``: its form for the numba tick
  (:mod:`bcfe_tools.friction.kernel` evaluates the same law on these numbers);
- ``to_toml`` / ``from_toml``: its ``[friction.<joint>]`` table;
- a dynamic law where it has one (LuGre's bristle state, :mod:`.lugre`).

The registry :data:`bcfe_tools.friction.MODELS` maps names to models; config,
identification, feed-forward and kernels read it.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

N_KERNEL_PARAMS = 6  # parameters per joint the tick reserves for any model
MIN_TEMPERATURE_FACTOR = 0.1  # [-] smallest factor a temperature law applies to a friction level


@dataclass(frozen=True)
class Parameter:
    """One named model parameter: ``unit`` (SI), admissible range ``lower``..``upper``
    (``lower`` excluded when ``lower_open``), and what it means."""

    name: str
    unit: str
    lower: float = 0.0
    upper: float = math.inf
    lower_open: bool = False
    doc: str = ""
    temperature: str = ""  # "coulomb" | "viscous": scaled by that temperature factor (:meth:`FrictionModel.at_temperature`)
    search: tuple[float, float] | None = None  # a steady-state fit's search range on the fit scale (:attr:`fit_scale`)
    above: str = ""  # fitted as that (earlier) parameter plus a difference ≥ 0 (LuGre's Fs ≥ Fc)
    steady_hold: float | None = None  # not in the steady-state law: a steady-state fit holds it at this value

    @property
    def fit_scale(self) -> str:
        """How a steady-state fit scales it, from its unit: "torque" (N m: × the data's largest
        |friction| f_max), "speed" (rad/s: log10, searched from ``search[0]`` × the slowest to
        ``search[1]`` × the fastest |q̇| of the data), "damping" (N m s/rad: × f_max / the
        fastest |q̇|); "" when it is not in the steady state (``steady_hold``) or has none of
        these units (a fit then refuses the model)."""
        if self.steady_hold is not None:
            return ""
        return {"N m": "torque", "rad/s": "speed", "N m s/rad": "damping"}.get(self.unit, "")

    @property
    def search_range(self) -> tuple[float, float]:
        """The fit's search range on its scale: ``search``, else (0, 10) for torques and
        dampings (× f_max, × f_max / |q̇|_max), (0.2, 20) for speeds (× |q̇|_min, × |q̇|_max)."""
        if self.search is not None:
            return self.search
        return (0.2, 20.0) if self.fit_scale == "speed" else (0.0, 10.0)

    def admits(self, x: float) -> bool:
        """True when ``x`` is a finite number inside the range (±inf and NaN never are)."""
        lo_ok = x > self.lower if self.lower_open else x >= self.lower
        return bool(math.isfinite(x) and lo_ok and x <= self.upper)

    def describe(self) -> str:
        """``Fv2 > 0 [rad/s]``-style text."""
        rel = ">" if self.lower_open else "≥"
        up = "" if math.isinf(self.upper) else f", ≤ {self.upper:g}"
        return f"{self.name} {rel} {self.lower:g}{up} [{self.unit}]"

    def field_limits(self) -> dict[str, float]:
        """The range as pydantic ``Field`` keywords."""
        out = {"gt" if self.lower_open else "ge": self.lower}
        if not math.isinf(self.upper):
            out["le"] = self.upper
        return out


class Params:
    """Base of the frozen parameter dataclasses: checks every value against its Parameter."""

    model_name: ClassVar[str]

    def __post_init__(self) -> None:
        model = MODELS_BY_PARAMS[type(self)]
        bad = [p for p in model.parameters if not p.admits(float(getattr(self, p.name)))]
        if bad:
            raise ValueError(f"{model.name} friction needs {', '.join(p.describe() for p in model.parameters)}; "
                             f"got {self}")

    @property
    def model(self) -> FrictionModel:
        """The model these parameters belong to."""
        return MODELS_BY_PARAMS[type(self)]

    def steady_state(self, velocity, sign=None):
        """Steady-state friction [N m] at ``velocity`` [rad/s] (numpy or casadi)."""
        return self.model.steady_state(velocity, self, sign)

    def as_dict(self) -> dict[str, float]:
        """name -> value [SI]."""
        return {f.name: float(getattr(self, f.name)) for f in fields(self)}


MODELS_BY_PARAMS: dict[type, FrictionModel] = {}


@dataclass(frozen=True)
class FrictionModel:
    """A friction model (see the module docstring). ``law(velocity, values, sign, ops)`` is the
    steady-state law on the parameter values in ``parameters`` order; ``kernel_code`` indexes
    the tick's dispatch (:mod:`.kernel`)."""

    name: str
    parameters: tuple[Parameter, ...]
    params_type: type
    law: Callable
    kernel_code: int
    doc: str = ""
    linear_basis: Callable | None = None  # (v, speed) -> the law's columns in its non-speed steady parameters (fit start)
    kernel: Callable | None = None  # kernel(p, v, s): the law on the tick's numbers, plain Python + math (:mod:`.kernel`)

    def __post_init__(self) -> None:
        names = tuple(f.name for f in fields(self.params_type))
        if names != self.names:
            raise TypeError(f"{self.name}: parameter names {self.names} differ from {self.params_type.__name__}'s {names}")
        if len(self.parameters) > N_KERNEL_PARAMS:
            raise TypeError(f"{self.name}: more than {N_KERNEL_PARAMS} parameters do not fit the tick's layout")
        MODELS_BY_PARAMS[self.params_type] = self

    @property
    def steady_parameters(self) -> tuple[Parameter, ...]:
        """The parameters of the steady-state law (the ones a steady-state fit determines)."""
        return tuple(p for p in self.parameters if p.steady_hold is None)

    @property
    def names(self) -> tuple[str, ...]:
        """Parameter names in order."""
        return tuple(p.name for p in self.parameters)

    def values(self, params) -> tuple:
        """The parameter values in order from a params object, a mapping or a vector (numeric or casadi)."""
        if isinstance(params, self.params_type):
            return tuple(getattr(params, k) for k in self.names)
        if isinstance(params, Mapping):
            return tuple(params[k] for k in self.names)
        return tuple(params[i] for i in range(len(self.parameters)))

    def steady_state(self, velocity, params, sign=None):
        """Friction torque [N m] at constant ``velocity`` [rad/s]; numpy or casadi.

        ``sign`` replaces sign(q̇) (a tanh-smoothed sign in the feed-forward, the measured
        direction in a fit)."""
        from bcfe_tools.friction._ops import backend

        vals = self.values(params)
        ops = backend(velocity, *vals, *(() if sign is None else (sign,)))
        return self.law(velocity, vals, ops.sign(velocity) if sign is None else sign, ops)

    def flatten(self, params) -> np.ndarray:
        """The parameter vector (len(parameters),) in order [SI]."""
        return np.array([float(x) for x in self.values(params)])

    def unflatten(self, vector: Sequence[float]):
        """The (validated) parameter object of a vector in ``parameters`` order."""
        return self.params_type(*map(float, vector))

    def at_temperature(self, params, a_coulomb: float, a_viscous: float, dT: float):
        """The parameters at a temperature ΔT = T − T_ref [K] from T_ref: every Coulomb-like
        parameter (``temperature="coulomb"``) × (1 + a_c ΔT), every viscous-like one × (1 + a_v ΔT)
        (factors kept ≥ ``MIN_TEMPERATURE_FACTOR``: a linear law extrapolated far must not zero
        a level), a_c, a_v [1/K] (:mod:`bcfe_tools.identify.temperature`)."""
        fc = max(1.0 + a_coulomb * dT, MIN_TEMPERATURE_FACTOR)
        fv = max(1.0 + a_viscous * dT, MIN_TEMPERATURE_FACTOR)
        vals = [float(x) * (fc if p.temperature == "coulomb" else fv if p.temperature == "viscous" else 1.0)
                for p, x in zip(self.parameters, self.values(params))]
        return self.unflatten(vals)

    def kernel_params(self, params) -> np.ndarray:
        """The (N_KERNEL_PARAMS,) numbers the tick's kernel reads (unused slots 1.0, a harmless divisor)."""
        out = np.ones(N_KERNEL_PARAMS)
        out[: len(self.parameters)] = self.flatten(params)
        return out

    def to_toml(self, params) -> dict[str, Any]:
        """The ``[friction.<joint>]`` table: ``model`` and every parameter."""
        return {"model": self.name, **{k: float(v) for k, v in zip(self.names, self.values(params))}}

    def from_toml(self, table: Mapping):
        """Parameters from a ``[friction.<joint>]`` table (keys already checked by the config)."""
        return self.params_type(**{k: float(table[k]) for k in self.names})
