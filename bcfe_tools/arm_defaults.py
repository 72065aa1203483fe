"""Default plant profile and controller config for any arm, from its model (``bcfe init-robot``).

**Plant profile: a generic geared cobot.** Per joint, with τ_max the effort limit [N m],
v_max the velocity limit [rad/s] and J = M_jj at q = 0 (clipped) [kg m²]:

    Fc = 0.04 τ_max          (Coulomb; the Indy7's is 2.5–4.6 % of its effort limits)
    Fs = 1.3 Fc,  vs = 0.03 rad/s
    σ2 = 0.25 τ_max / v_max  (viscous friction reaches a quarter of the effort at full speed)
    σ0 = Fs / 3e-4 rad       (breakaway after ~0.3 mrad of presliding, as the Indy7's 0.2–0.5)
    σ1 = 2 √(σ0 J) − σ2 (≥ 0.05 √(σ0 J))   (critical bristle damping, as the bundled profiles)

with the Indy7 profile's extra effects (load-dependent Coulomb 0.02, ripple 3 % + 1.5 %,
thermal drift). **Sensors**: a 16-bit motor encoder behind the joint's reducer. Where the
model states no gear ratio above 1 (the UR5 URDF writes ``mechanicalReduction`` 1, a ROS
placeholder; the Panda's has no transmission) a 100:1 reducer is assumed, i.e. the
profile's ``encoder_counts`` is 65536 × 100 / (smallest stated ratio) — without it the
joint-side resolution is the bare motor's (96 µrad) and slow plateaus stick-slip on
quantisation. Every key is documented in docs/plant.md.

**Controller config** (docs/config.md), at ``rate_hz`` (default 4 kHz, as the Indy7's).
m_eff,j = min over seeded poses of 1/(M⁻¹)_jj (armature included;
:func:`bcfe_tools.control.checks.smallest_effective_inertia`):

    K + 1/γ² = Kc = r m_eff / dt, 1/γ² = 0.1 K, r = generic_ratio(rate) = min(BANDWIDTH dt,
        MAX_RATIO): a bandwidth Kc/m_eff of 800 rad/s at the lightest pose, the Indy7
        vendor gains' geometric mean (below), unless the rate limits it to a sampling ratio
        of 0.5 (the sampled-loop check of BoundedNric.reset, dt·Kc/m_eff, warns at 1 and
        refuses at 2; r = 0.2 at 4 kHz, 0.5 at 1 kHz;
        :func:`bcfe_tools.control.checks.default_nric_gains`, which shares the limit of
        :func:`~bcfe_tools.control.checks.gains_for_rate` for any rate)
    Kp = clip(Kc/m_eff / 10, 1, 25) [1/s], KI = Kp/4 [1/s²]  (Kp² > 2 KI for Kp ≥ 1)
    joint space, eq. (7): kp = ω_j², kv = 2 ζ ω_j with ω_j = 7 rad/s, ζ = 0.7 (eqs. (7)
        and (8) are computed-torque laws: the model's M(q) supplies the inertia)
    task space, eq. (8): M_d = 1, K_d = ω_t², B_d = 2 ω_t with ω_t = 20 rad/s (critical)
    friction feed-forward none (identify + fit-bound fill it), bound 0.06 τ_max (constant)
    torque limits = the model's effort limits
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.robots.urdf import ASSUMED_GEAR

CONTROL_RATE_HZ = 4000.0  # as the bundled Indy7 config (the real controller's rate)
#: Bandwidth (K + 1/γ²)/m_eff [rad/s] of the generic NRIC gains at the lightest pose: 800, the
#: geometric mean of the bundled Indy7 config's (the real robot's vendor gains at 4 kHz, the
#: only tuned NRIC gains of a real arm bcfe has) at each joint's lightest pose (sampling ratios
#: 0.107, 0.057, 0.140, 0.365, 0.432, 0.435 at 4 kHz, geometric mean 0.20; tests/test_any_arm.py
#: recomputes it). A stiffer rule (sampling ratio 0.5 at any rate) would make nric a far stronger
#: friction rejector than any real tuning (the plant models no joint elasticity, which is what
#: bounds a real DOB's bandwidth).
BANDWIDTH = 800.0
#: Largest sampling ratio dt·(K + 1/γ²)/m_eff of the generic gains (the earlier rule): where
#: the rate, not the mechanics, limits the bandwidth (below 1600 Hz).
MAX_RATIO = 0.5


def generic_ratio(rate_hz: float) -> float:
    """Sampling ratio dt·(K + 1/γ²)/m_eff of the generic NRIC gains at the lightest pose at
    ``rate_hz`` [Hz]: BANDWIDTH/rate, at most MAX_RATIO (0.2 at 4 kHz, 0.5 at 1 kHz)."""
    return min(BANDWIDTH / float(rate_hz), MAX_RATIO)
MOTOR_COUNTS = 65536
OMEGA_JOINT, ZETA_JOINT = 7.0, 0.7
OMEGA_TASK = 20.0


def _finite(x: np.ndarray, default: float) -> np.ndarray:
    return np.where(np.isfinite(x), x, default)


def home_pose(robot) -> np.ndarray:
    """q = 0 clipped into the joint ranges [rad] (n,)."""
    return np.clip(np.zeros(robot.n), robot.lower, robot.upper)


def effective_inertia(robot, rb: RigidBody | None = None, samples: int = 64, seed: int = 0) -> np.ndarray:
    """Smallest m_eff = 1/(M⁻¹)_jj [kg m²] (n,) over q = 0 (clipped) and ``samples`` seeded
    poses in the ranges, armature included (:func:`bcfe_tools.control.checks.smallest_effective_inertia`)."""
    from bcfe_tools.control.checks import smallest_effective_inertia

    rb = RigidBody(robot) if rb is None else rb
    return smallest_effective_inertia(rb, robot.lower, robot.upper, samples, seed)


def encoder_counts(robot) -> int:
    """Counts per motor revolution for the profile (module docstring)."""
    g = float(np.min(robot.gear_ratio))
    return int(MOTOR_COUNTS * round(ASSUMED_GEAR / g)) if g < 1.5 else MOTOR_COUNTS


def profile_doc(robot, dt: float = 1.0 / CONTROL_RATE_HZ) -> dict:
    """The plant profile (a TOML document as a dict) of a generic geared cobot for ``robot``."""
    rb = RigidBody(robot)
    J = rb.mass_matrix(home_pose(robot)).diagonal()
    eff = _finite(robot.effort_limit, 100.0)
    vmax = _finite(robot.velocity_limit, 2.0)
    joints = {}
    for j, name in enumerate(robot.joint_names):
        fc = 0.04 * eff[j]
        fs = 1.3 * fc
        s2 = 0.25 * eff[j] / vmax[j]
        s0 = fs / 3e-4
        crit = 2.0 * np.sqrt(s0 * J[j])
        s1 = max(crit - s2, 0.05 * crit)
        joints[name] = {
            "Fc": round(fc, 4), "Fs": round(fs, 4), "vs": 0.03, "sigma0": round(s0, 1),
            "sigma1": round(s1, 4), "sigma2": round(s2, 4), "load_coeff": 0.02,
            "ripple1": 0.03, "ripple1_phase": round(0.4 + 1.1 * j, 3) % 6.283,
            "ripple2": 0.015, "ripple2_phase": round(1.3 + 0.7 * j, 3) % 6.283,
            "temp_coeff_coulomb": 0.003, "temp_coeff_viscous": 0.01,
            "thermal_resistance": 0.4 if eff[j] > 0.5 * eff.max() else 1.0,
            "thermal_time_constant": 1200.0 if eff[j] > 0.5 * eff.max() else 600.0,
            "copper_loss": round(0.004 * (eff.max() / eff[j]) ** 0.5, 5),
        }
    return {
        "schema_version": 1, "robot": robot.name, "dt": float(dt), "substeps": 1,
        "effects": {"load_dependent_coulomb": True, "ripple": True, "thermal": True},
        "sensors": {"encoder_counts": encoder_counts(robot), "velocity_filter_hz": 200.0,
                    "torque_noise": 0.003, "latency_ticks": 0, "temp_resolution": 0.1},
        "thermal": {"ambient": 25.0, "initial": 25.0, "reference": 25.0},
        "plate": {"timeconst": 0.01, "dampratio": 1.0, "solimp": [0.9, 0.95, 0.001], "friction": 0.4},
        "joints": joints,
    }


def default_weights(robot) -> tuple[float, ...]:
    """w of the paper's constant bound α·w sized to the arm: 1 for joints whose effort limit
    is at least 30 % of the largest, else 0.5 (the paper's 1,1,1,.5,.5,.5 on the Indy7)."""
    eff = _finite(robot.effort_limit, 100.0)
    return tuple(1.0 if e >= 0.3 * eff.max() else 0.5 for e in eff)


def config_doc(robot, rate_hz: float = CONTROL_RATE_HZ, robot_ref: str | None = None) -> dict:
    """The default controller config (a TOML document as a dict) for ``robot``;
    ``robot_ref`` is what its ``robot`` key says (default: the robot's name)."""
    from bcfe_tools.control.checks import default_nric_gains

    ratio = generic_ratio(rate_hz)
    K, gamma = default_nric_gains(effective_inertia(robot), rate_hz, ratio=ratio, gamma_share=0.1)
    kp = np.full(robot.n, np.clip(ratio * rate_hz / 10.0, 1.0, 25.0))  # Kc/(10 m_eff)
    ki = kp / 4.0
    eff = _finite(robot.effort_limit, 100.0)
    f = lambda a: [float(round(x, 6)) for x in a]  # noqa: E731
    return {
        "schema_version": 1, "robot": robot_ref or robot.name, "tcp": robot.tcp_frame,
        "control_rate_hz": float(rate_hz),
        "friction": {j: {"model": "none"} for j in robot.joint_names},
        "bound": {j: {"velocity": [0.0], "value": [float(round(0.06 * eff[i], 4))]}
                  for i, j in enumerate(robot.joint_names)},
        "nric": {"K": f(K), "gamma": f(gamma), "Kp": f(kp), "KI": f(ki)},
        "nominal": {"joint_space": {"kp": [OMEGA_JOINT ** 2] * robot.n, "kv": [2 * ZETA_JOINT * OMEGA_JOINT] * robot.n},
                    "task_space": {"M_d": [1.0] * 6, "K_d": [OMEGA_TASK ** 2] * 6, "B_d": [2 * OMEGA_TASK] * 6}},
        "limits": {"torque": f(eff)},
    }


PROFILE_HEADER = """Plant profile of a generic geared cobot for {name}, written by `bcfe init-robot` from
{path}. Ground truth of the SIMULATED robot: only bcfe_tools.plant reads it.
Friction scaled from each joint's effort limit (Fc = 4 %, Fs = 1.3 Fc, vs = 0.03 rad/s,
sigma2 = 0.25 effort / velocity limit, sigma0 = Fs / 0.3 mrad, sigma1 critical);
encoder_counts {counts} per motor revolution ({gear}). Rules: bcfe_tools/arm_defaults.py;
every key: docs/plant.md."""

CONFIG_HEADER = """Default controller config for {name}, written by `bcfe init-robot` from {path}.
NRIC K, gamma from the lightest effective inertia so that dt (K + 1/gamma^2) / m_eff = {ratio}
at {rate:g} Hz; Kp = Kc/(10 m_eff) clipped to [1, 25], KI = Kp/4; joint space w = 7 rad/s,
zeta 0.7; task space K_d = 400, B_d = 40 (M_d = 1). No friction feed-forward (identify +
fit-bound fill it); bound 0.06 x effort limit. Rules: bcfe_tools/arm_defaults.py."""


def write_robot_files(robot, out: Path, robot_ref: str | None = None,
                      rate_hz: float = CONTROL_RATE_HZ) -> tuple[Path, Path]:
    """Write ``out/plant.toml`` (plant step 1/``rate_hz``) and ``out/bcfe.toml`` (gains for
    ``rate_hz`` [Hz]) atomically each → their paths."""
    import os

    import tomli_w

    out = Path(out)
    g = float(np.min(robot.gear_ratio))
    gear = (f"a {ASSUMED_GEAR:g}:1 reducer assumed: the model states no ratio above 1" if g < 1.5
            else f"gear ratios from the model, smallest {g:g}")
    src = f"the bundled model '{robot_ref}' ({robot.path.name})" if robot_ref and not Path(robot_ref).is_absolute() \
        else str(robot.path)
    docs = {
        "plant.toml": (PROFILE_HEADER.format(name=robot.name, path=src, counts=encoder_counts(robot), gear=gear),
                       profile_doc(robot, dt=1.0 / rate_hz)),
        "bcfe.toml": (CONFIG_HEADER.format(name=robot.name, path=src, ratio=f"{generic_ratio(rate_hz):g}", rate=rate_hz),
                      config_doc(robot, rate_hz=rate_hz, robot_ref=robot_ref)),
    }
    _validate(docs, out, robot_ref or str(robot.path))
    out.mkdir(parents=True, exist_ok=True)
    paths, written = [], []
    try:
        for fname, (header, doc) in docs.items():
            text = "\n".join(f"# {ln}".rstrip() for ln in header.splitlines()) + "\n" + tomli_w.dumps(doc)
            p = out / fname
            tmp = p.with_name(f".{fname}.tmp")
            written.append(tmp)
            tmp.write_text(text, encoding="utf-8")
            os.replace(tmp, p)
            paths.append(p)
    except OSError as exc:
        from bcfe_tools.errors import RunError

        for tmp in written:
            tmp.unlink(missing_ok=True)
        raise RunError(f"{out}: could not write {exc.filename or 'the files'} ({exc.strerror or exc})") from None
    return paths[0], paths[1]


def _validate(docs: dict, out: Path, robot_ref: str) -> None:
    """Both documents through the same validation as when they are read (bcfe.toml: the
    config models; plant.toml: the profile model), before anything is written: a model value
    that makes a key non-finite or out of range (an inf gear ratio, a 1e-300 velocity limit)
    is refused naming the key and the model, instead of writing a file that fails later."""
    from bcfe_tools.config._validation import source
    from bcfe_tools.config.controller_file import config_from_dict
    from bcfe_tools.config.profile import Profile

    with source(f"{out / 'plant.toml'} (derived from {robot_ref})"):
        Profile.model_validate(docs["plant.toml"][1])
    config_from_dict(docs["bcfe.toml"][1], f"{out / 'bcfe.toml'} (derived from {robot_ref})", base_dir=out)


def generic_files(robot) -> tuple[Path, Path]:
    """``plant.toml`` and ``bcfe.toml`` of :func:`write_robot_files` for a robot without
    bundled files, in a per-model folder under the system temp dir (deterministic content:
    the same model always gives the same files; worker processes read them by path)."""
    import hashlib
    import tempfile

    from bcfe_tools.robots.urdf import ROTOR_INERTIA_PER_TORQUE

    # the rules' constants and the model's mtime are part of the key: files written by an
    # earlier version of these rules (or for an edited model) are never reused
    rules = (CONTROL_RATE_HZ, BANDWIDTH, MAX_RATIO, ROTOR_INERTIA_PER_TORQUE, ASSUMED_GEAR, robot.path.stat().st_mtime)
    key = hashlib.sha256(f"{robot.path}|{robot.tcp_frame}|{rules}".encode()).hexdigest()[:12]
    out = Path(tempfile.gettempdir()) / "bcfe-init-robot" / f"{robot.name}-{key}"
    plant, cfg = out / "plant.toml", out / "bcfe.toml"
    if not (plant.is_file() and cfg.is_file()):
        write_robot_files(robot, out, robot_ref=str(robot.path))
    return plant, cfg


def profile_for(robot_spec: str, plant: str | None) -> str:
    """The plant profile to use (a bundled name or a path): ``plant`` when given, else the
    bundled ``<robot>_default``, else the generic profile of :func:`generic_files`."""
    if plant is not None:
        return plant
    from bcfe_tools.config.profile import bundled_profiles
    from bcfe_tools.robot import load_robot

    robot = load_robot(robot_spec)
    if f"{robot.name}_default" in bundled_profiles():
        return f"{robot.name}_default"
    return str(generic_files(robot)[0])


def config_for(robot_spec: str) -> Path:
    """The default controller config of a robot: the bundled ``<robot>_default.toml``, else
    the generic config of :func:`generic_files`."""
    from bcfe_tools.paths import data_dir
    from bcfe_tools.robot import load_robot

    robot = load_robot(robot_spec)
    p = data_dir() / "configs" / f"{robot.name}_default.toml"
    return p if p.is_file() else generic_files(robot)[1]
