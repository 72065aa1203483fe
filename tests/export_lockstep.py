"""Test helpers of the exported C library: compile it once (:func:`c_library`), build
configs whose feed-forward uses every registered friction model (:func:`every_model_config`),
and :class:`Lockstep`, a controller that runs the numba tick
(:class:`~bcfe_tools.control.BoundedNric`) and the C tick side by side on the same
measurements, sends the C torque to the plant and records how far the two ever differ
(torque and every live diagnostic, per tick)."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_tools.control import BoundedNric
from bcfe_tools.export.binding import SIGNALS, CController, CLibrary
from bcfe_tools.export.block import pack_block
from bcfe_tools.export.build import compile_shared, find_compiler
from bcfe_tools.friction import MODELS

NO_CC = "no C compiler on this machine (cc, gcc, clang or $CC): the exported C library cannot be built here"
TOL = 1e-9  # [N m] per-tick agreement of the C and the numba tick


def c_library(folder) -> CLibrary:
    """The library compiled with the strict flags into ``folder`` (skips without a compiler)."""
    if find_compiler() is None:
        pytest.skip(NO_CC)
    return CLibrary(compile_shared(folder / "libbcfe_controller.so"))


# generic parameter values of a friction model, by unit: a registered model with another unit
# fails here by name (add its unit), so every model of the registry is covered
_BY_UNIT = {"N m": 1.0, "rad/s": 0.3, "N m s/rad": 0.4, "N m/rad": 1e4}


def model_params(model, level: float):
    """Parameters of ``model`` for a joint with friction level ``level`` [N m]: the k-th
    parameter of a unit gets (1 + k/2) × its unit's value (× level for torques)."""
    seen: dict[str, int] = {}
    vals = []
    for p in model.parameters:
        if p.unit not in _BY_UNIT:
            pytest.fail(f"friction model '{model.name}': parameter {p.name} [{p.unit}] has no test value; "
                        "add its unit to tests/export_lockstep._BY_UNIT")
        k = seen.get(p.unit, 0)
        seen[p.unit] = k + 1
        vals.append(_BY_UNIT[p.unit] * (1.0 + 0.5 * k) * (level if p.unit == "N m" else 1.0))
    return model.unflatten(vals)


def every_model_config(cfg):
    """``cfg`` with joint i's feed-forward the i-th of (every registered model, none), cycling,
    at the level of the joint's own feed-forward (its first parameter, else 2 N m)."""
    choices = [*MODELS.values(), None]
    fr = {}
    for i, j in enumerate(cfg.joint_names):
        old = cfg.friction[j]
        level = 0.5 * float(old.model.flatten(old)[0]) if old is not None else 2.0
        m = choices[i % len(choices)]
        fr[j] = None if m is None else model_params(m, max(level, 0.5))
    return cfg.replace(friction=fr)


def _diff(a, b) -> float:
    """max |a − b| with equal entries (also equal infinities: an unbounded f) 0 and a NaN on
    either side +inf."""
    with np.errstate(invalid="ignore"):
        d = np.where(a == b, 0.0, np.abs(a - b))
    return float(np.max(np.where(np.isnan(d), np.inf, d)))


class Lockstep:
    """BoundedNric and the C tick on the same inputs; the C torque drives the plant.

    ``rigid``: the C entry point (``numba``: rigid-body terms passed in, ``model``: computed
    by the library). ``inject``: tick index → function (q, dq) → (q, dq) applied before both
    see the measurement (fault injection)."""

    def __init__(self, lib, rigid, robot, cfg, inject=None, block=None, **kw):
        self.ref = BoundedNric(robot, cfg, **kw)
        own = pack_block(self.ref)
        if block is not None:  # an exported block: the same numbers as this controller's, bit for bit
            np.testing.assert_array_equal(block, own)
        self.c = CController(lib, own if block is None else block, kw.get("space", "task"), rigid=rigid,
                             RB=self.ref.kernel_arrays().RB, joint_names=robot.joint_names)
        self.inject = inject or {}
        self.ticks = 0
        self.max_diff = 0.0         # [N m | rad | rad/s] over the torque and the live signals
        self.identical = 0          # ticks whose torque is bit-identical
        self.fault_mismatch = []    # ticks where the fault flags differ
        self.reasons = []           # (tick, python reason, C reason text)
        self._ref_live = {k: self.ref.live(k) for k in SIGNALS}
        self._c_live = {k: self.c.live(k) for k in SIGNALS}

    def reset(self, q, dq=None):
        self.ref.reset(q, dq)
        self.c.reset(q, dq)

    def step(self, t, q, dq, target):
        f = self.inject.get(self.ticks)
        if f is not None:
            q, dq = f(q.copy(), dq.copy())
        was = self.ref.fault
        a = self.ref.step(t, q, dq, target)
        b = self.c.step(t, q, dq, target)
        d = _diff(a, b)
        for k, v in self._ref_live.items():
            d = max(d, _diff(v, self._c_live[k]))
        self.max_diff = max(self.max_diff, d)
        self.identical += bool(np.array_equal(a, b))
        if self.ref.fault != self.c.fault:
            self.fault_mismatch.append(self.ticks)
        if self.ref.fault and not was:
            self.reasons.append((self.ticks, self.ref.fault_reason, self.c.code))
        self.ticks += 1
        return b

    @property
    def fault(self):
        return self.c.fault

    def live(self, name):
        return self.c.live(name)

    def set_temperature(self, temp):
        self.ref.set_temperature(temp)
        self.c.set_temperature(temp)


def factory(lib, rigid, made: list, **extra):
    """A ``simulate(controller=...)`` factory that keeps every Lockstep it builds in ``made``."""
    def make(robot, cfg, **kw):
        ls = Lockstep(lib, rigid, robot, cfg, **extra, **kw)
        made.append(ls)
        return ls
    return make


def joint_loop(ls, robot, prof, rate, seconds, q0, amp=0.15):
    """Joint-space tracking of q0 + amp sin(2π t + i) [rad] on the plant, the lockstep's torque
    in the loop; → the torques (ticks, n)."""
    from bcfe_tools.control import JointTarget
    from bcfe_tools.plant import Plant

    plant = Plant(robot, prof, seed=3, rate_hz=rate)
    m = plant.reset(q0)
    ls.reset(m.q, m.dq)
    w = 2 * np.pi
    ph = np.arange(robot.n)
    taus = []
    for _ in range(int(seconds * rate)):
        t = m.t
        tgt = JointTarget(q0 + amp * np.sin(w * t + ph), amp * w * np.cos(w * t + ph),
                          -amp * w * w * np.sin(w * t + ph))
        tau = ls.step(t, m.q, m.dq, tgt)
        taus.append(tau)
        m = plant.step(tau)
    return np.array(taus)
