"""What one closed-loop run records, and the run specification it came from."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bcfe_tools.control.bound import Bound, ConstantBound, FittedBound, NoBound, ZeroBound
from bcfe_tools.errors import RunError

#: The run families of ``bcfe run --mode``: the nominal controller alone, feed-forward with
#: the estimator (bound 0), a bounded run (α·w or the config's f(q̇)), plain NRIC (no bound).
MODES = ("none", "ff", "bounded", "nric")


@dataclass(frozen=True)
class RunSpec:
    """One run: scenario name, run name (unique within the scenario), the controller's bound
    and compensate flag (``BoundedNric(bound=..., compensate=...)``), and whether the plant is
    the ideal (friction-free, perfect sensors) one. Build the usual ones with
    :func:`none_run`, :func:`ff_run`, :func:`bounded_run`, :func:`fitted_run`,
    :func:`nric_run` and :func:`ideal_run`."""

    scenario: str
    name: str
    bound: Bound
    compensate: bool = True
    ideal: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.bound, Bound):
            raise RunError(f"run {self.scenario}/{self.name}: bound must be a bcfe_tools.control bound, "
                           f"got {self.bound!r}")

    @property
    def label(self) -> str:
        """Short name used in tables, legends and file names, e.g. ``bounded-a15``."""
        return "ideal" if self.ideal else self.name

    @property
    def key(self) -> str:
        """``<scenario>/<label>``: unique within a set of runs."""
        return f"{self.scenario}/{self.label}"

    @property
    def mode(self) -> str:
        """The run's family in :data:`MODES`, from its bound and compensate flag."""
        if not self.compensate:
            return "none"
        if isinstance(self.bound, ZeroBound):
            return "ff"
        if isinstance(self.bound, NoBound):
            return "nric"
        return "bounded"

    @property
    def alpha(self) -> float | None:
        """The constant bound scale α [N m] (0 for a zero bound), None for the others."""
        if not self.compensate:
            return None
        if isinstance(self.bound, ConstantBound):
            return float(self.bound.alpha)
        return 0.0 if isinstance(self.bound, ZeroBound) else None

    @property
    def bound_kind(self) -> str:
        """What bounds the compensation: none (no compensation), zero, constant alpha*w,
        config f(dq) or unbounded."""
        return self.bound.kind if self.compensate else "none"


def none_run(scenario: str) -> RunSpec:
    """The nominal controller alone on the measured state (no feed-forward, no compensation)."""
    return RunSpec(scenario, "none", ZeroBound(), compensate=False)


def ff_run(scenario: str) -> RunSpec:
    """Feed-forward with the estimator only: bound 0, Λ = I."""
    return RunSpec(scenario, "ff", ZeroBound())


def bounded_run(scenario: str, alpha: float) -> RunSpec:
    """The paper's constant bound α·w [N m], named ``bounded-a<α>``."""
    return RunSpec(scenario, f"bounded-a{float(alpha):g}", ConstantBound(float(alpha)))


def fitted_run(scenario: str) -> RunSpec:
    """The config's fitted bound f_i(|q̇|), named ``bounded-fitted``."""
    return RunSpec(scenario, "bounded-fitted", FittedBound())


def nric_run(scenario: str) -> RunSpec:
    """Plain NRIC: no bound, Λ = 0."""
    return RunSpec(scenario, "nric", NoBound())


def ideal_run(scenario: str) -> RunSpec:
    """The ideal motion: the nominal controller on the friction-free plant with perfect
    sensors; with no disturbance every run family reduces to it."""
    return RunSpec(scenario, "ideal", ZeroBound(), compensate=False, ideal=True)


@dataclass(frozen=True)
class Trace:
    """Time histories of one run, sampled every control period; SI units, world frame.

    t (T,) [s]; q, dq (T, n) measured [rad], [rad/s]; tau (T, n) commanded [N m];
    p (T, 3) true TCP position [m]; R (T, 3, 3) true TCP rotation; p_des (T, 3) desired
    TCP position [m]; plate_force (T,) [N]; tau_a, to_real, bound (T, n) [N m] (the
    auxiliary input of eq. (3), its share sent to the real plant, eq. (10), and the bound
    f(q̇)); fault (T,) bool; wall_time_s [s] of the loop and cpu_time_s [s], the CPU time
    this thread spent in it (the cost without other jobs' share of the machine); warnings the controller raised;
    sim_warnings: MuJoCo's instability warnings over the run ({name: count}, e.g. BADQACC);
    port_power (T, 3) [W] or None (no plate, no push): the power the plate (all, its
    tangential part) and the push delivered to the robot over the step ending at t[k]
    (:meth:`bcfe_tools.plant.Plant.port_power`, ground truth; row 0 is 0).
    """

    spec: RunSpec
    joint_names: tuple[str, ...]
    seed: int
    t: np.ndarray = field(repr=False)
    q: np.ndarray = field(repr=False)
    dq: np.ndarray = field(repr=False)
    tau: np.ndarray = field(repr=False)
    p: np.ndarray = field(repr=False)
    R: np.ndarray = field(repr=False)
    p_des: np.ndarray = field(repr=False)
    plate_force: np.ndarray = field(repr=False)
    tau_a: np.ndarray = field(repr=False)
    to_real: np.ndarray = field(repr=False)
    bound: np.ndarray = field(repr=False)
    fault: np.ndarray = field(repr=False)
    wall_time_s: float = 0.0
    cpu_time_s: float = 0.0
    warnings: tuple[str, ...] = ()
    sim_warnings: dict = field(default_factory=dict)
    port_power: np.ndarray | None = field(default=None, repr=False)

    @property
    def dt(self) -> float:
        """Sample period [s]."""
        return float(self.t[1] - self.t[0]) if len(self.t) > 1 else 0.0

    def to_frame(self):
        """A pandas DataFrame with one column per named signal (joints by name)."""
        import pandas as pd

        cols = {"t": self.t}
        for i, j in enumerate(self.joint_names):
            for name, arr in (("q", self.q), ("dq", self.dq), ("tau", self.tau), ("tau_a", self.tau_a),
                              ("to_real", self.to_real), ("bound", self.bound)):
                cols[f"{name}_{j}"] = arr[:, i]
        for k, ax in enumerate("xyz"):
            cols[f"p_{ax}"] = self.p[:, k]
            cols[f"p_des_{ax}"] = self.p_des[:, k]
        cols["plate_force"] = self.plate_force
        if self.port_power is not None:
            for k, name in enumerate(("plate", "plate_tangential", "push")):
                cols[f"port_power_{name}"] = self.port_power[:, k]
        cols["fault"] = self.fault
        return pd.DataFrame(cols)
