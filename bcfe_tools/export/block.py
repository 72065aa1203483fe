"""The flat parameter block of the C library (``bcfe_params_load`` in
``c/bcfe_controller.c``, whose comment gives the same layout): float64 numbers packed from a
:class:`~bcfe_tools.control.BoundedNric`'s own kernel arrays, so the C tick and the numba
tick compute with the same numbers.

    header (11)       magic, version, n, m, has_model, compensate, ff_velocity,
                      dt [s], sign_width [rad/s], manipulability threshold, μ²_max
    joints (17 × n)   K + 1/γ², Kp, KI, torque limit, 6 friction parameters, k_p, k_v,
                      friction model code, bound table rows, q low, q high [rad], |q̇| max [rad/s]
    bounds (2n × m)   breakpoints |q̇| [rad/s] (n rows), then values f [N m] (n rows)
    task (18)         M_d, K_d, B_d (eq. 8)
    temperature (10 n) per joint: has a law (0/1), a_coulomb, a_viscous [1/K], t_ref [°C],
                      each friction parameter's kind (6: 0 kept, 1 Coulomb-like, 2 viscous-like)
    model (30 n + 16) per joint: parent, placement rotation (9) and translation (3), axis (3),
                      mass, COM (3), inertia (9), armature; then the TCP frame's joint, its
                      placement (9 + 3) and gravity (3)   (only with has_model = 1)
"""
from __future__ import annotations

import numpy as np

from bcfe_tools.control import _kernels as kern
from bcfe_tools.control import _rigid
from bcfe_tools.errors import ConfigError

MAGIC = 1111705157.0  # BCFE_BLOCK_MAGIC
VERSION = 1.0         # BCFE_BLOCK_VERSION
HEADER = 11
#: the block's joint rows, in its order, as rows of the kernel's P array
JOINT_ROWS = (kern.P_AUX_GAIN, kern.P_NRIC_KP, kern.P_NRIC_KI, kern.P_TORQUE_LIMIT,
              *range(kern.P_FRICTION, kern.P_FRICTION + 6), kern.P_JOINT_KP, kern.P_JOINT_KV,
              kern.P_FRICTION_CODE, kern.P_BOUND_ROWS, kern.P_LIMITS, kern.P_LIMITS + 1, kern.P_LIMITS + 2)
BODY = 30   # _rigid columns C_PARENT .. C_ARMATURE
FRAME = 16  # _rigid columns G_FRAME_PARENT .. G_GRAVITY + 2
#: ff_velocity codes the library evaluates (the kernel's SC_FF_NOMINAL): measured, nominal
FF_CODES = {"measured": 0, "nominal": 1}

assert (_rigid.C_PARENT, _rigid.C_RPL, _rigid.C_TPL, _rigid.C_AXIS, _rigid.C_MASS, _rigid.C_LEVER,
        _rigid.C_INERTIA, _rigid.C_ARMATURE) == (0, 1, 10, 13, 16, 17, 20, 29), "block layout vs _rigid"
assert (_rigid.G_FRAME_PARENT, _rigid.G_RPL, _rigid.G_TPL, _rigid.G_GRAVITY) == (0, 1, 10, 13), "block layout vs _rigid"


TEMP = 10  # per joint
_KIND = {"coulomb": 1.0, "viscous": 2.0}


def block_length(n: int, m: int, has_model: bool) -> int:
    """Entries of a block for n joints, m bound rows (bcfe_block_length)."""
    return HEADER + len(JOINT_ROWS) * n + 2 * n * m + 18 + TEMP * n + ((BODY * n + FRAME) if has_model else 0)


def temperature_rows(cfg, joint_names) -> np.ndarray:
    """(n, TEMP): the config's ``[temperature.<joint>]`` law per joint (zeros without one)."""
    out = np.zeros((len(joint_names), TEMP))
    for i, j in enumerate(joint_names):
        c, fp = cfg.temperature.get(j), cfg.friction[j]
        if c is None or fp is None:
            continue
        out[i, :4] = 1.0, c.a_coulomb, c.a_viscous, c.t_ref
        for k, p in enumerate(fp.model.parameters):
            out[i, 4 + k] = _KIND.get(p.temperature, 0.0)
    return out


def pack_block(ctrl) -> np.ndarray:
    """The parameter block (float64, 1-D) of a :class:`~bcfe_tools.control.BoundedNric`.

    Raises:
        ConfigError: the controller takes the feed-forward at the reference velocity (the
            library evaluates it at the measured or the nominal one).
    """
    P, B, G, RB = ctrl.kernel_arrays()
    n, m = ctrl.n, B.shape[1]
    sc = G[kern.G_SCALARS]
    ff = int(sc[kern.SC_FF_NOMINAL])
    if ff not in FF_CODES.values():
        raise ConfigError("bcfe export: ff_velocity 'reference' is not in the C library (it needs J⁻¹ v_d); "
                          f"use one of: {', '.join(FF_CODES)}")
    header = [MAGIC, VERSION, n, m, 0.0 if RB is None else 1.0, sc[kern.SC_COMPENSATE], ff, sc[kern.SC_DT],
              sc[kern.SC_SIGN_WIDTH], sc[kern.SC_MANIP_THRESHOLD], sc[kern.SC_MU2_MAX]]
    parts = [np.asarray(header, float), P[list(JOINT_ROWS)].ravel(), B.ravel(),
             G[[kern.G_MD, kern.G_KD, kern.G_BD]].ravel(), temperature_rows(ctrl.cfg, ctrl.robot.joint_names).ravel()]
    if RB is not None:
        parts += [RB[:n, :BODY].ravel(), RB[n, :FRAME]]
    block = np.ascontiguousarray(np.concatenate(parts), dtype=np.float64)
    assert block.size == block_length(n, m, RB is not None)
    return block
