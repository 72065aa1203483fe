"""The compiled C library through ctypes: :class:`CLibrary` (the shared object) and
:class:`CController`, a :class:`~bcfe_tools.control.BoundedNric`-shaped object running the C
tick (``reset``, ``step``, ``fault``, ``live``), for the equivalence tests and benchmarks.

``rigid`` selects the library's entry point: ``model`` — the library computes the rigid-body
terms from the block's model (``bcfe_ctrl_step_*_model``); ``numba`` — the caller's terms
(``bcfe_ctrl_step_*``), here :func:`bcfe_tools.control._rigid.rigid_body` evaluated in Python at
``bcfe_ctrl_dynamics_state``, as a user's own dynamics library would give them.
"""
from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from bcfe_tools.control import _rigid
from bcfe_tools.control.checks import ControlError
from bcfe_tools.errors import ConfigError

_D, _P, _I, _S = ctypes.c_double, ctypes.c_void_p, ctypes.c_int, ctypes.c_size_t
SIGNALS = {"tau": 0, "tau_c": 1, "tau_a": 2, "to_real": 3, "to_nominal": 4, "bound": 5, "tau_ff": 6,
           "q_n": 7, "dq_n": 8}
HOLD = 7  # BCFE_HOLD
E_SAMPLING = -5


class CLibrary:
    """A compiled ``bcfe_controller.c`` (:func:`bcfe_tools.export.build.compile_shared`)."""

    def __init__(self, path: str | Path) -> None:
        lib = ctypes.CDLL(str(path))
        sig = {
            "bcfe_block_length": (_S, [_I, _I, _I]),
            "bcfe_params_load": (_I, [_P, _P, _S, _P]),
            "bcfe_ctrl_init": (_I, [_P, _P]),
            "bcfe_ctrl_reset": (_I, [_P, _P, _P]),
            "bcfe_ctrl_dynamics_state": (None, [_P, _P, _P, _P, _P]),
            "bcfe_ctrl_step_task": (_I, [_P, _P, _D, _P, _P, _P, _P]),
            "bcfe_ctrl_step_joint": (_I, [_P, _P, _D, _P, _P, _P, _P]),
            "bcfe_ctrl_step_task_model": (_I, [_P, _D, _P, _P, _P, _P]),
            "bcfe_ctrl_step_joint_model": (_I, [_P, _D, _P, _P, _P, _P]),
            "bcfe_ctrl_signal": (_P, [_P, _I]),
            "bcfe_ctrl_fault": (_I, [_P]),
            "bcfe_ctrl_set_hold": (None, [_P, _P]),
            "bcfe_ctrl_set_temperature": (None, [_P, _P]),
            "bcfe_ctrl_hold_state": (_P, [_P]),
            "bcfe_rigid_terms": (None, [_P, _P, _P, _I, _P, _P]),
            "bcfe_friction_ff": (_D, [_I, _P, _D, _D]),
            "bcfe_strerror": (ctypes.c_char_p, [_I]),
            "bcfe_sizeof_ctrl": (_S, []), "bcfe_sizeof_params": (_S, []), "bcfe_sizeof_rigid": (_S, []),
            "bcfe_max_joints": (_I, []), "bcfe_max_bound_rows": (_I, []),
        }
        for name, (res, args) in sig.items():
            f = getattr(lib, name)
            f.restype, f.argtypes = res, args
        self.lib, self.path = lib, Path(path)
        self.max_joints = lib.bcfe_max_joints()
        self.max_bound_rows = lib.bcfe_max_bound_rows()
        nm = self.max_joints
        #: offsets (in doubles) of bcfe_rigid's fields
        self.rigid_offsets = {"M": 0, "b": nm * nm, "J": nm * nm + nm, "Jdq": nm * nm + 7 * nm,
                              "p": nm * nm + 7 * nm + 6, "R": nm * nm + 7 * nm + 9}
        self.rigid_size = nm * nm + 7 * nm + 18
        assert lib.bcfe_sizeof_rigid() == 8 * self.rigid_size

    def strerror(self, code: int) -> str:
        return self.lib.bcfe_strerror(int(code)).decode()

    def buffer(self, nbytes: int) -> np.ndarray:
        """Zeroed, 8-byte aligned memory for a struct of ``nbytes``."""
        return np.zeros(-(-nbytes // 8), dtype=np.float64)

    def load_params(self, block: np.ndarray) -> np.ndarray:
        """A bcfe_params struct (as a buffer) from a parameter block; ConfigError naming the
        rejected entry otherwise."""
        block = np.ascontiguousarray(block, dtype=np.float64)
        params = self.buffer(self.lib.bcfe_sizeof_params())
        bad = _S(0)
        code = self.lib.bcfe_params_load(params.ctypes.data, block.ctypes.data, block.size, ctypes.addressof(bad))
        if code != 0:
            raise ConfigError(f"C library: parameter block rejected at entry {bad.value} (of {block.size})")
        return params

    def rigid_view(self, buf: np.ndarray, n: int) -> tuple[np.ndarray, ...]:
        """Views M (n, n), b (n,), J (6, n), J̇q̇ (6,), p (3,), R (3, 3) of a bcfe_rigid buffer."""
        o = self.rigid_offsets
        return (buf[o["M"]:o["M"] + n * n].reshape(n, n), buf[o["b"]:o["b"] + n],
                buf[o["J"]:o["J"] + 6 * n].reshape(6, n), buf[o["Jdq"]:o["Jdq"] + 6], buf[o["p"]:o["p"] + 3],
                buf[o["R"]:o["R"] + 9].reshape(3, 3))

    def rigid_terms(self, block: np.ndarray, q, dq, frame: bool = True) -> tuple[np.ndarray, ...]:
        """bcfe_rigid_terms at q [rad], q̇ [rad/s] → copies of (M, b, J, J̇q̇, p, R)."""
        params = self.load_params(block)
        n = int(block[2])
        q = np.ascontiguousarray(q, dtype=np.float64)
        dq = np.ascontiguousarray(dq, dtype=np.float64)
        out = self.buffer(8 * self.rigid_size)
        work = self.buffer(8 * 46 * self.max_joints)
        self.lib.bcfe_rigid_terms(params.ctypes.data, q.ctypes.data, dq.ctypes.data, int(frame), out.ctypes.data,
                                  work.ctypes.data)
        return tuple(a.copy() for a in self.rigid_view(out, n))

    def friction_ff(self, code: int, par, v: float, width: float) -> float:
        par = np.ascontiguousarray(par, dtype=np.float64)
        return self.lib.bcfe_friction_ff(int(code), par.ctypes.data, float(v), float(width))


class CController:
    """The C tick with :class:`~bcfe_tools.control.BoundedNric`'s interface (the parts the
    scenario loop uses). ``block`` from :func:`bcfe_tools.export.block.pack_block`; ``space``
    ``task`` or ``joint``; ``rigid`` ``model`` or ``numba`` (module docstring); ``RB`` the
    controller's rigid-body array for ``numba`` (its ``kernel_arrays().RB``)."""

    def __init__(self, lib: CLibrary, block: np.ndarray, space: str = "task", rigid: str = "model",
                 RB: np.ndarray | None = None, joint_names: tuple[str, ...] | None = None) -> None:
        if rigid not in ("model", "numba") or (rigid == "numba" and RB is None):
            raise ConfigError("CController: rigid must be 'model', or 'numba' with the RB array")
        self.lib, self.space, self.rigid = lib, space, rigid
        self.n = n = int(block[2])
        self.joint_names = joint_names or tuple(f"joint{i}" for i in range(n))
        self.block = np.ascontiguousarray(block, dtype=np.float64)
        params = lib.load_params(self.block)
        self._ctrl = lib.buffer(lib.lib.bcfe_sizeof_ctrl())
        code = lib.lib.bcfe_ctrl_init(self._ctrl.ctypes.data, params.ctypes.data)
        if code != 0:
            raise ConfigError(f"C library: init failed: {lib.strerror(code)}")
        nm = lib.max_joints
        self._c = self._ctrl.ctypes.data
        self._rb = lib.buffer(8 * lib.rigid_size)
        self._rbp = self._rb.ctypes.data
        self._views = lib.rigid_view(self._rb, n)
        self._rigid_arrays = None if RB is None else np.array(RB, dtype=np.float64)
        self._target = np.zeros(24 if space == "task" else 3 * nm)
        self._tp = self._target.ctypes.data
        self._q, self._dq, self._tau = np.zeros(n), np.zeros(n), np.zeros(n)
        self._qp, self._dqp, self._taup = self._q.ctypes.data, self._dq.ctypes.data, self._tau.ctypes.data
        self._live = {k: self._signal(v) for k, v in SIGNALS.items()}
        self._qn, self._dqn = self._live["q_n"], self._live["dq_n"]
        self._compensate = bool(self.block[5])
        self.code = 0
        L = self.block[11 + 14 * n:11 + 17 * n].reshape(3, n)  # plausibility limits (describe())
        self._L = L.copy()
        lb = lib.lib
        rigid_body = _rigid.rigid_body
        if space == "task":
            step_model, step_rb = lb.bcfe_ctrl_step_task_model, lb.bcfe_ctrl_step_task
        elif space == "joint":
            step_model, step_rb = lb.bcfe_ctrl_step_joint_model, lb.bcfe_ctrl_step_joint
        else:
            raise ConfigError(f"CController: space '{space}' unknown (task or joint)")
        c, tp, qp, dqp, taup, rbp = self._c, self._tp, self._qp, self._dqp, self._taup, self._rbp
        M, b, J, Jdq, p, R = self._views
        frame = space == "task"
        if rigid == "model":
            def tick(t):
                return step_model(c, t, qp, dqp, tp, taup)
        else:
            RBa = self._rigid_arrays

            def tick(t):
                qs, vs = (self._qn, self._dqn) if self._compensate else (self._q, self._dq)
                rigid_body(RBa, qs, vs, frame, M, b, J, Jdq, p, R)
                return step_rb(c, rbp, t, qp, dqp, tp, taup)
        self._tick = tick

    def _signal(self, which: int) -> np.ndarray:
        ptr = self.lib.lib.bcfe_ctrl_signal(self._c, which)
        v = np.ctypeslib.as_array(ctypes.cast(ptr, ctypes.POINTER(_D)), shape=(self.n,))
        v.flags.writeable = False
        return v

    def reset(self, q, dq=None) -> None:
        q = np.ascontiguousarray(q, dtype=np.float64)
        dq = np.zeros(self.n) if dq is None else np.ascontiguousarray(dq, dtype=np.float64)
        code = self.lib.lib.bcfe_ctrl_reset(self._c, q.ctypes.data, dq.ctypes.data)
        if code == E_SAMPLING:
            raise ConfigError(f"C library reset: {self.lib.strerror(code)}")
        if code != 0:
            raise ControlError(f"C library reset: {self.lib.strerror(code)}")

    def _set_target(self, target) -> None:
        g = self._target
        if self.space == "task":
            pd, Rd, vd, ad = target
            g[0:3], g[3:12] = pd, np.asarray(Rd).ravel()
            g[12:18] = 0.0 if vd is None else vd
            g[18:24] = 0.0 if ad is None else ad
        else:
            qd, dqd, ddqd = target
            nm, n = self.lib.max_joints, self.n
            g[:n] = qd
            g[nm:nm + n] = 0.0 if dqd is None else dqd
            g[2 * nm:2 * nm + n] = 0.0 if ddqd is None else ddqd

    def step(self, t: float, q, dq, target) -> np.ndarray:
        """One C tick → τ [N m] (n,), a copy (the hold command after a fault)."""
        self._q[:] = q
        self._dq[:] = dq
        self._set_target(target)
        self.code = self._tick(float(t))
        if self.code < 0:
            raise ControlError(f"C library step: {self.lib.strerror(self.code)}")
        return self._tau.copy()

    def set_temperature(self, temp) -> None:
        """bcfe_ctrl_set_temperature: the feed-forward at motor temperatures ``temp`` [°C] (n,), None: t_ref."""
        if temp is None:
            self.lib.lib.bcfe_ctrl_set_temperature(self._c, None)
            return
        t = np.ascontiguousarray(temp, dtype=np.float64)
        self.lib.lib.bcfe_ctrl_set_temperature(self._c, t.ctypes.data)

    @property
    def fault(self) -> bool:
        return self.lib.lib.bcfe_ctrl_fault(self._c) != 0

    @property
    def fault_reason(self) -> str | None:
        code = self.lib.lib.bcfe_ctrl_fault(self._c)
        return None if code == 0 else self.lib.strerror(code)

    def live(self, name: str) -> np.ndarray:
        if name not in self._live:
            raise KeyError(f"no live quantity '{name}' (expected one of: {', '.join(self._live)})")
        return self._live[name]

    @property
    def torque_limit(self) -> np.ndarray:
        n = self.n
        return self.block[11 + 3 * n:11 + 4 * n].copy()


__all__ = ["CController", "CLibrary"]
