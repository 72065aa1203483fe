"""What one closed-loop run records, and the run specification it came from."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class RunSpec:
    """One run: scenario name, controller mode, constant α (None: the config's f(q̇) for
    ``bounded``; unused otherwise) and whether the plant is the ideal (friction-free) one."""

    scenario: str
    mode: str
    alpha: float | None = None
    ideal: bool = False

    @property
    def label(self) -> str:
        """Short name used in tables, legends and file names, e.g. ``bounded-a15``."""
        if self.ideal:
            return "ideal"
        if self.mode == "bounded":
            return "bounded-fitted" if self.alpha is None else f"bounded-a{self.alpha:g}"
        return self.mode

    @property
    def key(self) -> str:
        """``<scenario>/<label>``: unique within a set of runs."""
        return f"{self.scenario}/{self.label}"


@dataclass(frozen=True)
class Trace:
    """Time histories of one run, sampled every control period; SI units, world frame.

    t (T,) [s]; q, dq (T, n) measured [rad], [rad/s]; tau (T, n) commanded [N m];
    p (T, 3) true TCP position [m]; R (T, 3, 3) true TCP rotation; p_des (T, 3) desired
    TCP position [m]; plate_force (T,) [N]; tau_a, to_real, bound (T, n) [N m] (the
    auxiliary input of eq. (3), its share sent to the real plant, eq. (10), and the bound
    f(q̇)); fault (T,) bool; wall_time_s [s] of the loop; warnings the controller raised.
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
    warnings: tuple[str, ...] = ()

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
        cols["fault"] = self.fault
        return pd.DataFrame(cols)
