"""Compiled reads of the plant's ground truth from MuJoCo's C structs: the TCP pose after
``mj_kinematics``, the plate's normal force and the port power, each from a numba kernel that
calls MuJoCo's C functions by address (as :func:`._kernels.plant_step` calls ``mj_step``).

The contact list is read from ``mjData`` directly: ``ncon``, the ``contact`` pointer and, per
``mjContact``, ``pos``, ``frame``, ``geom1`` and ``geom2``. Their byte offsets are measured on
the loaded MuJoCo build (:func:`layout`, from the Python binding's own views of the same
structs and MuJoCo's introspection tables) and checked on a scratch model with four contacts;
a build where any of them disagrees gets no layout and the plant reads contacts through the
Python binding instead (:meth:`~bcfe_tools.plant.Plant.port_power` and ``plate_force``
stay correct, only slower).

Layout array ``CL`` (int64, CL_LEN): the addresses of ``mj_kinematics``, ``mj_contactForce``,
``mj_jac``, ``mj_jacSite``, then the byte offsets CL_NCON (int ``ncon`` in mjData), CL_CONTACT
(the ``mjContact*`` in mjData), the size of one mjContact, and within it ``pos`` (3 mjtNum),
``frame`` (9 mjtNum, rows: normal, two tangents), ``geom1``, ``geom2`` (int).
"""
from __future__ import annotations

import ctypes

import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.extending import intrinsic

from bcfe_tools.plant._kernels import MJ_DATA, MJ_MODEL, MJ_N, MJ_QVEL, _call_c, _f64_ptr, c_function_address

(CL_KINEMATICS, CL_CONTACT_FORCE, CL_JAC, CL_JAC_SITE, CL_NCON, CL_CONTACT, CL_SIZE, CL_POS, CL_FRAME,
 CL_GEOM1, CL_GEOM2) = range(11)
CL_LEN = 11

_VP = ir.IntType(8).as_pointer()
_I32 = ir.IntType(32)


@intrinsic
def _i32_at(typingctx, addr):
    """The int32 stored at the address ``addr``."""
    sig = types.int32(types.int64)

    def codegen(context, builder, signature, args):
        return builder.load(builder.inttoptr(args[0], _I32.as_pointer()))

    return sig, codegen


@intrinsic
def _i64_at(typingctx, addr):
    """The int64 (a pointer) stored at the address ``addr``."""
    sig = types.int64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.load(builder.inttoptr(args[0], ir.IntType(64).as_pointer()))

    return sig, codegen


@intrinsic
def _call_contact_force(typingctx, fn, m, d, i, out):
    """``mj_contactForce(m, d, i, out)`` at the address ``fn`` (out: 6 mjtNum)."""
    sig = types.void(types.int64, types.int64, types.int64, types.int32, types.int64)

    def codegen(context, builder, signature, args):
        f = builder.inttoptr(args[0], ir.FunctionType(ir.VoidType(), [_VP, _VP, _I32, _VP]).as_pointer())
        builder.call(f, [builder.inttoptr(args[1], _VP), builder.inttoptr(args[2], _VP), args[3],
                         builder.inttoptr(args[4], _VP)])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_jac(typingctx, fn, m, d, jacp, point, body):
    """``mj_jac(m, d, jacp, NULL, point, body)`` at the address ``fn`` (jacp: 3 × nv mjtNum)."""
    sig = types.void(types.int64, types.int64, types.int64, types.int64, types.int64, types.int32)

    def codegen(context, builder, signature, args):
        f = builder.inttoptr(args[0], ir.FunctionType(ir.VoidType(), [_VP, _VP, _VP, _VP, _VP, _I32]).as_pointer())
        builder.call(f, [builder.inttoptr(args[1], _VP), builder.inttoptr(args[2], _VP),
                         builder.inttoptr(args[3], _VP), ir.Constant(_VP, None), builder.inttoptr(args[4], _VP),
                         args[5]])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_jac_site(typingctx, fn, m, d, jacp, site):
    """``mj_jacSite(m, d, jacp, NULL, site)`` at the address ``fn``."""
    sig = types.void(types.int64, types.int64, types.int64, types.int64, types.int32)

    def codegen(context, builder, signature, args):
        f = builder.inttoptr(args[0], ir.FunctionType(ir.VoidType(), [_VP, _VP, _VP, _VP, _I32]).as_pointer())
        builder.call(f, [builder.inttoptr(args[1], _VP), builder.inttoptr(args[2], _VP),
                         builder.inttoptr(args[3], _VP), ir.Constant(_VP, None), args[4]])
        return context.get_dummy_value()

    return sig, codegen


_LAYOUT: np.ndarray | None = None
_LAYOUT_DONE = False

_PROBE_XML = """<mujoco><worldbody><geom type="plane" size="1 1 .1"/>
<body pos="0 0 0.09"><freejoint/><geom type="box" size=".1 .1 .1"/></body></worldbody></mujoco>"""


def layout() -> np.ndarray | None:
    """The CL array of the loaded MuJoCo build (a copy), or None where the C functions or the
    struct offsets cannot be established and checked (see the module docstring)."""
    global _LAYOUT, _LAYOUT_DONE
    if not _LAYOUT_DONE:
        _LAYOUT_DONE = True
        try:
            _LAYOUT = _measure_layout()
        except Exception:  # any surprise in the binding: no compiled contact reads
            _LAYOUT = None
    return None if _LAYOUT is None else _LAYOUT.copy()


def _measure_layout() -> np.ndarray | None:
    import mujoco
    from mujoco.introspect import structs

    if not hasattr(mujoco.MjData, "_address"):
        return None
    fns = [c_function_address(f) for f in ("mj_kinematics", "mj_contactForce", "mj_jac", "mj_jacSite")]
    if not all(fns):
        return None
    m = mujoco.MjModel.from_xml_string(_PROBE_XML)
    d = mujoco.MjData(m)
    base = d._address
    fields = [f.name for f in structs.STRUCTS["mjData"].fields]
    if fields[fields.index("timer") + 1] != "ncon":
        return None
    timer = d.timer.duration  # mjTimerStat[mjNTIMER] in mjData, ncon right after it
    ncon_off = timer.ctypes.data + timer.strides[0] * timer.shape[0] - base
    # the qpos pointer: the first word after ncon holding the address of d.qpos; between it and
    # `contact` every field is a pointer (checked in the introspection table)
    words = np.frombuffer(ctypes.string_at(base + ncon_off, 1024), dtype=np.int64, offset=(-ncon_off) % 8)
    hits = np.flatnonzero((words[:-1] == d.qpos.ctypes.data) & (words[1:] == d.qvel.ctypes.data))
    iq, ic = fields.index("qpos"), fields.index("contact")
    if hits.size != 1 or fields[iq + 1] != "qvel" or not all(str(f.type).endswith("*") for f in structs.STRUCTS["mjData"].fields[iq:ic + 1]):
        return None
    qpos_off = ncon_off + (-ncon_off) % 8 + 8 * int(hits[0])
    contact_off = qpos_off + 8 * (ic - iq)
    mujoco.mj_forward(m, d)
    con = d.contact
    if d.ncon < 2:
        return None
    pos0 = con.pos.ctypes.data
    size = con.pos.strides[0]
    frame_off = con.frame.ctypes.data - pos0
    g1_off = con.geom1.ctypes.data - pos0
    g2_off = con.geom2.ctypes.data - pos0
    # dist is the struct's first member, pos the second (header order): pos at 8
    pos_off = 8
    start = pos0 - pos_off
    CL = np.array([*fns, ncon_off, contact_off, size, pos_off, frame_off + pos_off, g1_off + pos_off,
                   g2_off + pos_off], dtype=np.int64)
    # checks on the probe: the offsets read back what the binding shows
    if (ctypes.c_int.from_address(base + ncon_off).value != d.ncon
            or ctypes.c_int64.from_address(base + contact_off).value != start
            or ctypes.c_double.from_address(start).value != con.dist[0]):
        return None
    for i in range(d.ncon):
        at = start + i * size
        if (ctypes.c_int.from_address(at + int(CL[CL_GEOM1])).value != con.geom1[i]
                or ctypes.c_int.from_address(at + int(CL[CL_GEOM2])).value != con.geom2[i]
                or ctypes.c_double.from_address(at + int(CL[CL_FRAME]) + 8 * 8).value != con.frame[i, 8]):
            return None
    f6 = np.zeros(6)
    check = np.zeros(2)
    _probe_kernel(CL, base, m._address, 1, f6, check)
    ref = np.zeros(6)
    mujoco.mj_contactForce(m, d, 1, ref)
    if check[0] != d.ncon or not np.array_equal(f6, ref):
        return None
    return CL


@njit(cache=True)
def _probe_kernel(CL, d, m, i, f6, check):
    """The checks' compiled side: ncon as read by the kernels and contact i's force."""
    check[0] = _i32_at(d + CL[CL_NCON])
    _call_contact_force(CL[CL_CONTACT_FORCE], m, d, np.int32(i), f6.ctypes.data)


@njit(cache=True)
def kinematics(MJ, CL):
    """``mj_kinematics`` on the plant's model and data (site and body poses at the current qpos)."""
    _call_c(CL[CL_KINEMATICS], MJ[MJ_MODEL], MJ[MJ_DATA])


@njit(cache=True)
def plate_force(MJ, CL, gid, f6):
    """Normal force [N] on geom ``gid`` summed over its contacts (f6: scratch (6,))."""
    d = MJ[MJ_DATA]
    ncon = _i32_at(d + CL[CL_NCON])
    total = 0.0
    if ncon == 0:
        return total
    start = _i64_at(d + CL[CL_CONTACT])
    size = CL[CL_SIZE]
    for i in range(ncon):
        at = start + i * size
        if _i32_at(at + CL[CL_GEOM1]) == gid or _i32_at(at + CL[CL_GEOM2]) == gid:
            _call_contact_force(CL[CL_CONTACT_FORCE], MJ[MJ_MODEL], d, np.int32(i), f6.ctypes.data)
            total += f6[0]
    return total


@njit(cache=True)
def port_power(MJ, CL, gid, geom_body, site, v_port, push_force, pushing, f6, jac, v, out):
    """The plate's power (all, tangential part) and the push's [W] over the last step into
    ``out`` (3,); v_port (n,): the step's start velocity, replaced by its end velocity.

    As :meth:`~bcfe_tools.plant.Plant.port_power`: q̇ = (start + end)/2; per plate contact f·v
    with f the full contact force on the robot's geom (world frame) and v the robot point's
    velocity (mj_jac × q̇); the push: force · the TCP site's velocity (mj_jacSite × q̇).
    gid < 0: no plate. jac (3, n), v (n,), f6 (6,): scratch.
    """
    contact_reads(MJ, CL, gid, geom_body, site, v_port, push_force, pushing, True, f6, jac, v, out)


@njit(cache=True)
def contact_reads(MJ, CL, gid, geom_body, site, v_port, push_force, pushing, with_port, f6, jac, v, out):
    """One pass over the contacts → the plate's normal force [N] (:func:`plate_force`), and
    with ``with_port`` the port power into ``out`` (:func:`port_power`, which it is): each
    plate contact's force is read once for both."""
    m, d = MJ[MJ_MODEL], MJ[MJ_DATA]
    n = MJ[MJ_N]
    v_end = carray(_f64_ptr(MJ[MJ_QVEL]), n)
    ncon = _i32_at(d + CL[CL_NCON]) if gid >= 0 else 0
    normal = 0.0
    plate = 0.0
    tangential = 0.0
    push = 0.0
    if with_port and (ncon or pushing):
        for j in range(n):
            v[j] = 0.5 * (v_port[j] + v_end[j])
    if ncon:
        start = _i64_at(d + CL[CL_CONTACT])
        size = CL[CL_SIZE]
        vp = np.empty(3)
        for i in range(ncon):
            at = start + i * size
            g1 = _i32_at(at + CL[CL_GEOM1])
            g2 = _i32_at(at + CL[CL_GEOM2])
            if g1 == gid:
                other, sign = g2, 1.0  # the contact force acts on geom2 along +normal
            elif g2 == gid:
                other, sign = g1, -1.0
            else:
                continue
            _call_contact_force(CL[CL_CONTACT_FORCE], m, d, np.int32(i), f6.ctypes.data)
            normal += f6[0]
            if not with_port:
                continue
            frame = carray(_f64_ptr(at + CL[CL_FRAME]), (3, 3))
            _call_jac(CL[CL_JAC], m, d, jac.ctypes.data, at + CL[CL_POS], np.int32(geom_body[other]))
            for r in range(3):
                s = 0.0
                for j in range(n):
                    s += jac[r, j] * v[j]
                vp[r] = s
            vn = frame[0, 0] * vp[0] + frame[0, 1] * vp[1] + frame[0, 2] * vp[2]
            fw = 0.0
            for r in range(3):
                fw += f6[r] * (frame[r, 0] * vp[0] + frame[r, 1] * vp[1] + frame[r, 2] * vp[2])
            pw = sign * fw
            plate += pw
            tangential += pw - sign * f6[0] * vn
    if not with_port:
        return normal
    if pushing:
        _call_jac_site(CL[CL_JAC_SITE], m, d, jac.ctypes.data, np.int32(site))
        for r in range(3):
            s = 0.0
            for j in range(n):
                s += jac[r, j] * v[j]
            push += push_force[r] * s
    for j in range(n):
        v_port[j] = v_end[j]
    out[0] = plate
    out[1] = tangential
    out[2] = push
    return normal
