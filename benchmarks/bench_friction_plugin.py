"""The controller's start with a friction model registered from outside bcfe, against the
bundled models' (docs/architecture.md, "How to add a friction model").

A bundled model's tick loads numba's cached kernels; a registered one makes the controller
compile, once per process, a dispatch over every registered model and the tick's kernels
around it (control/_kernels.py, evaluate_models). Prints both start times (BoundedNric in task
and joint space on the Indy7, the Tustin model of tests/test_friction_extension.py on every joint).

    python benchmarks/bench_friction_plugin.py
"""
from __future__ import annotations

import importlib.util
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


def main() -> None:
    from test_friction_extension import TUSTIN

    from bcfe_tools.config import default_config
    from bcfe_tools.control import BoundedNric
    from bcfe_tools.robot import load_robot

    robot = load_robot("indy7")
    cfg = default_config("indy7")
    t = time.perf_counter()
    BoundedNric(robot, cfg)
    BoundedNric(robot, cfg, space="joint")
    bundled = time.perf_counter() - t
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "tustin_friction.py"
        path.write_text(TUSTIN)
        spec = importlib.util.spec_from_file_location("tustin_friction", path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    cfg = cfg.replace(friction={j: mod.TustinParams(2.0, 3.0, 0.05, 4.0) for j in robot.joint_names})
    t = time.perf_counter()
    BoundedNric(robot, cfg)
    BoundedNric(robot, cfg, space="joint")
    registered = time.perf_counter() - t
    print(f"controller start, task + joint space: bundled models (cached kernels) {bundled:.2f} s; "
          f"a model registered from outside (tick compiled in the process) {registered:.2f} s")


if __name__ == "__main__":
    main()
