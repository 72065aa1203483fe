"""D12/D13: non-finite, absurd measurements and absurd targets latch the fault and hold, in
every mode (compensation off included), in task and joint space."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_tools.config import default_config
from bcfe_tools.control import BoundedNric, FittedBound, JointTarget, NoBound, TaskTarget, ZeroBound

Q0 = np.array([0.0, -0.3, -1.5, 0.0, -1.3, 0.0])
MODES = {"none": dict(bound=ZeroBound(), compensate=False), "ff": dict(bound=ZeroBound()),
         "bounded": dict(bound=FittedBound()), "nric": dict(bound=NoBound())}
pytestmark = pytest.mark.filterwarnings("ignore:.*rings at the Nyquist")  # the bundled gains' joint5 note


@pytest.fixture(scope="module")
def ctrls(robot):
    cfg = default_config("indy7")
    return {(m, s): BoundedNric(robot, cfg, space=s, **kw) for m, kw in MODES.items() for s in ("task", "joint")}


def _target(rb, space, p=None, v=None, q=None, dq=None):
    if space == "task":
        p0, R = rb.tcp_pose(Q0)
        return TaskTarget(p0 if p is None else p, np.ascontiguousarray(R), v, None)
    return JointTarget(Q0.copy() if q is None else q, dq, None)


def _latches(ctrl, q, dq, target, rb) -> None:
    ctrl.reset(Q0)
    tau = ctrl.step(0.0, q, dq, target)  # no exception (was ZeroDivisionError from numba)
    assert ctrl.fault and ctrl.fault_reason
    assert np.all(np.isfinite(tau))
    lim = ctrl.torque_limit
    np.testing.assert_allclose(tau, np.clip(rb.gravity(Q0), -lim, lim), atol=1e-9)  # hold at the last good q
    assert np.array_equal(ctrl.step(0.001, Q0, np.zeros(6), _target(rb, ctrl.space)), tau)  # latched


@pytest.mark.parametrize("space", ["task", "joint"])
@pytest.mark.parametrize("mode", list(MODES))
@pytest.mark.parametrize("bad", ["nan q", "inf q", "nan dq", "q 1e200", "dq 1e300"])
def test_bad_measurement_latches_fault(ctrls, rb, mode, space, bad):
    """D12/D13: NaN/inf or finite absurd q, q̇ latch the fault and give the hold torque, in every mode."""
    q, dq = Q0.copy(), np.zeros(6)
    {"nan q": lambda: q.__setitem__(2, np.nan), "inf q": lambda: q.__setitem__(0, np.inf),
     "nan dq": lambda: dq.__setitem__(1, np.nan), "q 1e200": lambda: q.__setitem__(3, 1e200),
     "dq 1e300": lambda: dq.__setitem__(4, 1e300)}[bad]()
    _latches(ctrls[mode, space], q, dq, _target(rb, space), rb)


@pytest.mark.parametrize("space", ["task", "joint"])
@pytest.mark.parametrize("mode", list(MODES))
@pytest.mark.parametrize("bad", ["position 1e300", "velocity inf"])
def test_absurd_target_latches_fault(ctrls, rb, mode, space, bad):
    """D13: a target at 1e300 or with an infinite velocity latches the fault instead of saturating every joint."""
    if bad == "position 1e300":
        tgt = _target(rb, space, p=np.full(3, 1e300), q=np.full(6, 1e300))
    else:
        tgt = _target(rb, space, v=np.full(6, np.inf), dq=np.full(6, np.inf))
    _latches(ctrls[mode, space], Q0.copy(), np.zeros(6), tgt, rb)


@pytest.mark.parametrize("mode", list(MODES))
def test_plausible_inputs_latch_nothing(ctrls, rb, mode):
    """Inside the joint range and the velocity limit, and a reachable target: no fault."""
    ctrl = ctrls[mode, "task"]
    ctrl.reset(Q0)
    tau = ctrl.step(0.0, Q0 + 0.01, np.full(6, 0.5), _target(rb, "task"))
    assert not ctrl.fault and ctrl.fault_reason is None and np.all(np.isfinite(tau))
