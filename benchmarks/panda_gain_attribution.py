"""Why the Panda's Exp2 failed (docs/robots.md): Exp1 RMS and Exp2 plate force, push
displacement and return for nric and bounded α = 15 on the Panda, with and without the
generic rotor inertia (armature) and at 1 or 4 kHz, the config from `init-robot`'s rules at
that rate and the truth's LuGre parameters as the friction feed-forward (so identification
is out of the picture). One seed, full-length scenarios at the default speed.

    python benchmarks/panda_gain_attribution.py --armature 1 --rate 4000

(the armature switch sets ``robots.urdf.ROTOR_INERTIA_PER_TORQUE`` to 0 for the "none" rows:
the plant and the controller's model then both lack it, as before the rotor inertia was added).
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--armature", type=int, choices=(0, 1), default=1)
    ap.add_argument("--rate", type=float, default=4000.0)
    args = ap.parse_args()

    import bcfe_tools.robots.urdf as urdf

    if not args.armature:
        urdf.ROTOR_INERTIA_PER_TORQUE = 0.0
    import tomli_w

    from bcfe_tools.config import config_from_dict
    from bcfe_tools.config.profile import load_profile
    from bcfe_tools.paths import data_dir
    from bcfe_tools.robot import load_robot
    from bcfe_tools.arm_defaults import config_doc, profile_doc
    from bcfe_tools.scenarios.registry import build_scenario
    from bcfe_tools.scenarios.report import run_metrics
    from bcfe_tools.scenarios.simulate import simulate
    from bcfe_tools.scenarios.trace import bounded_run, ideal_run, nric_run

    robot = load_robot("panda")
    tmp = Path(tempfile.mkdtemp()) / "plant.toml"
    tmp.write_text(tomli_w.dumps(profile_doc(robot, dt=1.0 / args.rate)))
    profile = load_profile(str(tmp))
    doc = config_doc(robot, rate_hz=args.rate, robot_ref="panda")
    for j in robot.joint_names:
        t = profile.joints[j]
        doc["friction"][j] = {"model": "lugre", "Fc": t.Fc, "Fs": t.Fs, "vs": t.vs, "sigma0": t.sigma0,
                              "sigma1": t.sigma1, "sigma2": t.sigma2}
    cfg = config_from_dict(doc, base_dir=data_dir() / "configs")
    print(f"armature {robot.mujoco_model().dof_armature.round(4).tolist()} kg m^2, rate {args.rate:g} Hz, "
          f"NRIC K {np.round(cfg.nric.K, 1).tolist()} N m s/rad")
    for name, keys in (("exp1", ("rms_position_error_m",)),
                       ("exp2", ("peak_plate_force_n", "push_displacement_m", "return_time_s"))):
        sc = build_scenario(name, robot, None)
        ideal = simulate(ideal_run(name), sc, robot, cfg, profile, 0)
        for spec in (nric_run(name), bounded_run(name, 15.0)):
            m = run_metrics(sc, simulate(spec, sc, robot, cfg, profile, 0), ideal)
            print(name, spec.label, {k: m[k] for k in keys}, flush=True)


if __name__ == "__main__":
    main()
