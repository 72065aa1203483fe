"""Bounded NRIC controller (library, usable in any 1–4 kHz loop); see docs/control.md.

    from bcfe_tools.control import BoundedNric, ConstantBound, FittedBound, TaskTarget
    ctrl = BoundedNric(robot, cfg, bound=FittedBound(), compensate=True, space="task", dt=1e-3)
    ctrl.reset(q, dq)
    tau = ctrl.step(t, q, dq, TaskTarget(p, R))

Modules: :mod:`.bound` (the bound f_i(|q̇|) the controller takes: fitted tables, α·w, zero,
none), :mod:`.split` (the λ law, eq. 10), :mod:`.feedforward` (τ̂_f), :mod:`.checks`,
:mod:`.targets` (targets and diagnostics), :mod:`.nric` (the controller), :mod:`._kernels`
(numba tick). The controller sees only measurements; it never imports :mod:`bcfe_tools.plant`.
"""
from bcfe_tools.control.bound import Bound, ConstantBound, FittedBound, NoBound, ZeroBound
from bcfe_tools.control.feedforward import friction_feedforward
from bcfe_tools.control.checks import ControlError
from bcfe_tools.control.nric import SPACES, BoundedNric
from bcfe_tools.control.split import Split, alpha_bound, split_compensation
from bcfe_tools.control.targets import Diagnostics, JointTarget, TaskTarget

__all__ = ["Bound", "BoundedNric", "ConstantBound", "ControlError", "Diagnostics", "FittedBound", "JointTarget",
           "NoBound", "SPACES", "Split", "TaskTarget", "ZeroBound", "alpha_bound", "friction_feedforward",
           "split_compensation"]
