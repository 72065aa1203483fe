"""The simulated sweep's tick loop, one phase at a time (:class:`SweepTicks`): the damping
check's probes and the plateaus under the PID of :class:`.tuning.PlateauLoop`, the moves and
holds under PD + gravity, the presliding ramp on the released joint.

``loop="compiled"`` runs each phase in blocks of :data:`BLOCK_TICKS` ticks, one compiled call
each (:func:`._sweep_loop.run_ticks`: the law, the plant's step kernel, the recording);
Python touches the loop once per block (progress, a new block of plant noise). It needs the
plant's compiled step (:meth:`Plant.compiled_access`) and a model the numba rigid-body terms
represent; otherwise, and with ``loop="python"``, the Python loop runs: the reference the
tests compare the compiled loop with, bit for bit (tests/test_identify_sweep_loop.py).
"""
from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from bcfe_tools.identify import _sweep_loop as sl

PID, PD, RELEASE = sl.PID, sl.PD, sl.RELEASE
#: ticks of one compiled block at most (progress is reported between blocks)
BLOCK_TICKS = 500
LOOPS = ("compiled", "python")


class Record(NamedTuple):
    """Preallocated rows of the logged signals: t (T,) [s]; q, dq, tau, temp (T, n) [rad,
    rad/s, N m, °C] — the plant's measurement after each tick's step."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    temp: np.ndarray

    @classmethod
    def empty(cls, rows: int, n: int) -> "Record":
        return cls(np.empty(rows), *(np.empty((rows, n)) for _ in range(4)))


class SweepTicks:
    """The tick loop of one joint's sweep on ``plant`` under ``loop`` (a
    :class:`.tuning.PlateauLoop` of joint ``loop.k``: its gains and integral are used).

    Args:
        gravity: the model's g(q) (q [rad] (n,) → [N m] (n,)) of the Python loop; a
            :class:`._sweep_loop.Gravity` also lets the compiled loop run.
        mode: ``compiled`` or ``python`` (ValueError otherwise).
    """

    def __init__(self, plant, loop, gravity: Callable, mode: str = "compiled") -> None:
        if mode not in LOOPS:
            raise ValueError(f"loop must be 'compiled' or 'python', got {mode!r}")
        self.plant, self.loop, self.gravity = plant, loop, gravity
        self.compiled = mode == "compiled" and isinstance(gravity, sl.Gravity) and plant.compiled_access() is not None
        self._tau = np.zeros(plant.n)
        self._meas = np.empty((1, 4, plant.n))
        self._none = np.zeros(1)

    def run(self, mode: int, m, q_ref: np.ndarray, qref: np.ndarray, rec: Record, row0: int = 0,
            dqref: np.ndarray | None = None, ddqref: np.ndarray | None = None, ramp: np.ndarray | None = None,
            aux: np.ndarray | None = None, on_block: Callable[[int], None] | None = None):
        """Run one phase of ``qref.shape[0]`` ticks from measurement ``m`` → the last measurement.

        mode PID: joint k follows qref, dqref, ddqref [rad, rad/s, rad/s²] under the loop's
        PID (its integral carried on in ``self.loop``), |τ_k − g_k| [N m] of tick j into
        ``aux[row0 + j]`` (if given); PD: joint k follows qref under PD + gravity; RELEASE:
        PD + gravity with τ_k = g_k + ramp[j] [N m] (qref only sets the length). q_ref (n,)
        [rad]: the other joints' hold positions, updated in place as the Python loop does.
        Tick j's measurement goes into row row0 + j of ``rec``. ``on_block(j)`` is called
        before tick j for j = 0, BLOCK_TICKS, 2 BLOCK_TICKS, … (progress).
        """
        steps = qref.shape[0]
        if self.compiled:
            return self._compiled(mode, m, q_ref, qref, dqref, ddqref, ramp, rec, row0, aux, on_block, steps)
        return self._python(mode, m, q_ref, qref, dqref, ddqref, ramp, rec, row0, aux, on_block, steps)

    def _python(self, mode, m, q_ref, qref, dqref, ddqref, ramp, rec, row0, aux, on_block, steps):
        loop, grav, step = self.loop, self.gravity, self.plant.step
        k, kp, kd, dt = loop.k, loop.kp, loop.kd, self.plant.dt
        T, Q, DQ, TAU, TEMP = rec
        for j in range(steps):
            if on_block is not None and j % BLOCK_TICKS == 0:
                on_block(j)
            if mode == PID:
                q_ref[k] = qref[j]
                tau = loop.torque(m, q_ref, dqref[j], ddqref[j], dt)
                if aux is not None:
                    aux[row0 + j] = abs(tau[k] - grav(m.q)[k])
            else:
                if mode == PD:
                    q_ref[k] = qref[j]
                tau = grav(m.q) + kp * (q_ref - m.q) - kd * m.dq
                if mode == RELEASE:
                    tau[k] = grav(m.q)[k] + ramp[j]
            m = step(tau)
            r = row0 + j
            T[r], Q[r], DQ[r], TAU[r], TEMP[r] = m.t, m.q, m.dq, m.tau, m.temp
        return m

    def _compiled(self, mode, m, q_ref, qref, dqref, ddqref, ramp, rec, row0, aux, on_block, steps):
        from bcfe_tools.plant.plant import Measurement

        plant, loop = self.plant, self.loop
        meas = self._meas
        meas[0, 0], meas[0, 1], meas[0, 2], meas[0, 3] = m.q, m.dq, m.tau, m.temp
        none = self._none
        dqref = none if dqref is None else dqref
        ddqref = none if ddqref is None else ddqref
        ramp = none if ramp is None else ramp
        aux_arr = np.empty(row0 + steps) if aux is None else aux
        LS = np.array([loop.integ, loop.prev_dir], dtype=float)
        j = 0
        while j < steps:
            if on_block is not None and j % BLOCK_TICKS == 0:
                on_block(j)
            room = plant.noise_room()
            acc = plant.compiled_access()
            j1 = min(steps, (j // BLOCK_TICKS + 1) * BLOCK_TICKS, j + room)
            PST = plant.counters()
            j, status = sl.run_ticks(j, j1, mode, loop.k, qref, dqref, ddqref, ramp, q_ref, loop.kp, loop.kd,
                                     float(loop.ki), float(loop.jk), LS, *self.gravity.scratch(), self._tau,
                                     acc.P, acc.F, acc.S, acc.noise, acc.delay, meas, acc.MJ, PST,
                                     row0, *rec, aux_arr)
            plant.set_counters(PST)
            if status == sl.BAD_COMMAND:
                names = [nm for nm, u in zip(plant.robot.joint_names, self._tau) if not np.isfinite(u)]
                raise ValueError(f"non-finite torque command for {', '.join(names)} at t = {plant.t - plant.dt:g} s "
                                 "(applied as 0 N m)")
        loop.integ, loop.prev_dir = float(LS[sl.LS_INTEG]), float(LS[sl.LS_DIR])
        return Measurement(plant.t, meas[0, 0].copy(), meas[0, 1].copy(), meas[0, 2].copy(), meas[0, 3].copy())
