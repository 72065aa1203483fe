"""`bcfe export`: the folder it writes for the bundled Indy7, UR5 and Panda configs and for a
config made by `bcfe init-robot` on another URDF (xArm7 of example-robot-data): the
parameter block is the controller's own numbers, the exported sources compile warning-free
and run in the loop equal to the numba tick, the ros2 target's YAML and C++ class, and the
output-folder rules every bcfe command follows."""
from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

from bcfe_cli.main import app
from bcfe_cli._common import run_guarded
from bcfe_tools.config import load_config
from bcfe_tools.config.controller_file import default_config_path
from bcfe_tools.control import BoundedNric, TaskTarget
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.export.binding import CLibrary
from bcfe_tools.export.block import pack_block
from bcfe_tools.export.build import STRICT_FLAGS, compile_shared, find_compiler, run
from bcfe_tools.plant import load_profile
from bcfe_tools.robot import load_robot
from bcfe_tools.robots.catalog import example_robot_data_dir
from bcfe_tools.scenarios.registry import build_scenario
from bcfe_tools.scenarios.simulate import simulate
from bcfe_tools.scenarios.trace import fitted_run

from tests.export_lockstep import NO_CC, TOL, Lockstep, factory, joint_loop

ARMS = ("indy7", "ur5", "panda", "xarm7")  # xarm7: `bcfe init-robot` on example-robot-data's URDF
XARM = "xarm_description/urdf/xarm7.urdf"


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """name → (export folder, config path, plant profile), each written by `bcfe export`."""
    base = tmp_path_factory.mktemp("export")
    out = {}
    for name in ARMS:
        if name == "xarm7":
            root = example_robot_data_dir()
            if root is None or not (root / XARM).is_file():
                continue
            assert run_guarded(app, ["init-robot", str(root / XARM), "--out", str(base / "xarm7-init")]) == 0
            cfg, prof = base / "xarm7-init" / "bcfe.toml", str(base / "xarm7-init" / "plant.toml")
        else:
            cfg, prof = default_config_path(name), f"{name}_default"
        assert run_guarded(app, ["export", "--config", str(cfg), "--out", str(base / name)]) == 0
        out[name] = (base / name, cfg, prof)
    return out


def _arm(exported, name):
    if name not in exported:
        pytest.skip("example-robot-data's xarm7.urdf is not installed")
    return exported[name]


@pytest.mark.parametrize("name", ARMS)
def test_export_writes_the_controllers_own_numbers(exported, name):
    folder, cfg_path, _ = _arm(exported, name)
    man = json.loads((folder / "export.json").read_text())
    ident = man["identifier"]
    for f in ("bcfe_controller.h", "bcfe_controller.c", f"bcfe_params_{ident}.h", f"bcfe_params_{ident}.bin"):
        assert (folder / f).is_file(), f
    cfg = load_config(cfg_path)
    robot = load_robot(cfg.robot, tcp=cfg.tcp)
    ref = BoundedNric(robot, cfg, ff_velocity="nominal")
    block = np.fromfile(folder / f"bcfe_params_{ident}.bin", dtype="<f8")
    np.testing.assert_array_equal(block, pack_block(ref))
    assert man["joint_names"] == list(robot.joint_names) and man["block_length"] == block.size and man["has_model"]


def _compile_and_run(folder, ident, tmp_path):
    """A C program that loads the compiled-in block and the .bin file, checks they are the
    same numbers and that bcfe_params_load accepts them; built with the strict flags."""
    main = tmp_path / "main.c"
    main.write_text(f"""#include <stdio.h>
#include <string.h>
#include "bcfe_params_{ident}.h"
int main(void) {{
    static double bin[BCFE_{ident.upper()}_PARAMS_LENGTH];
    static bcfe_params p;
    static bcfe_ctrl c;
    FILE *f = fopen("{folder / f'bcfe_params_{ident}.bin'}", "rb");
    size_t got, bad = 0;
    if (f == NULL) return 3;
    got = fread(bin, sizeof(double), BCFE_{ident.upper()}_PARAMS_LENGTH, f);
    fclose(f);
    if (got != BCFE_{ident.upper()}_PARAMS_LENGTH || memcmp(bin, bcfe_{ident}_params, sizeof bin) != 0) return 4;
    if (bcfe_params_load(&p, bcfe_{ident}_params, BCFE_{ident.upper()}_PARAMS_LENGTH, &bad) != BCFE_OK) return 5;
    if (bcfe_ctrl_init(&c, &p) != BCFE_OK || p.n != BCFE_{ident.upper()}_N_JOINTS) return 6;
    printf("%s %d\\n", bcfe_{ident}_joint_names[0], p.n);
    return 0;
}}
""")
    exe = tmp_path / "main"
    run([find_compiler(), *STRICT_FLAGS, "-I", str(folder), str(main), str(folder / "bcfe_controller.c"), "-o",
         str(exe), "-lm"])
    return subprocess.run([str(exe)], capture_output=True, text=True, check=False)


@pytest.mark.parametrize("name", ARMS)
def test_exported_folder_compiles_strict_and_loads_its_block(exported, name, tmp_path):
    if find_compiler() is None:
        pytest.skip(NO_CC)
    folder, _, _ = _arm(exported, name)
    ident = json.loads((folder / "export.json").read_text())["identifier"]
    res = _compile_and_run(folder, ident, tmp_path)
    assert res.returncode == 0, res.stderr
    n = json.loads((folder / "export.json").read_text())["joint_names"]
    assert res.stdout.split() == [n[0], str(len(n))]


@pytest.mark.parametrize("name", ARMS)
def test_exported_library_in_the_loop_equals_the_numba_tick(exported, name, tmp_path):
    """The exported sources, compiled, with the exported block, drive a shortened Exp1 on the
    plant: every tick equal to the numba tick of the same config to 1e-9."""
    if find_compiler() is None:
        pytest.skip(NO_CC)
    folder, cfg_path, prof = _arm(exported, name)
    ident = json.loads((folder / "export.json").read_text())["identifier"]
    lib = CLibrary(compile_shared(tmp_path / "lib.so", sources=(), extra=("-I", str(folder))))
    block = np.fromfile(folder / f"bcfe_params_{ident}.bin", dtype="<f8")
    cfg = load_config(cfg_path)
    robot = load_robot(cfg.robot, tcp=cfg.tcp)
    sc = build_scenario("exp1", robot, duration=0.5, speed=0.1)
    for spec in (fitted_run("exp1"),):  # what the export is: the config's bound, compensating
        made = []
        simulate(spec, sc, robot, cfg, load_profile(prof), seed=0, controller=factory(lib, "model", made, block=block))
        assert made[0].ticks > 1000 and made[0].max_diff <= TOL and not made[0].fault_mismatch, (name, spec.key)
        assert not made[0].ref.fault, made[0].ref.fault_reason


def test_ros2_target_yaml_and_cpp_class(tmp_path):
    """--target ros2: the YAML states the joints, rate and the parameter block; the C++ class
    compiles with g++ under -Wall -Wextra -pedantic -Werror and its update(q, dq, target) gives
    the numba tick's torques to 1e-9 on a fixed measurement sequence."""
    yaml = pytest.importorskip("yaml")
    out = tmp_path / "ros2"
    assert run_guarded(app, ["export", "--config", "indy7", "--target", "ros2", "--out", str(out)]) == 0
    doc = yaml.safe_load((out / "bcfe_indy7.yaml").read_text())
    par = doc["bcfe_controller"]["ros__parameters"]
    robot, cfg = load_robot("indy7"), load_config(default_config_path("indy7"))
    assert par["joints"] == list(robot.joint_names)
    assert doc["controller_manager"]["ros__parameters"]["update_rate"] == 4000
    assert par["command_interfaces"] == ["effort"]
    ref = BoundedNric(robot, cfg, ff_velocity="nominal")
    np.testing.assert_array_equal(np.array(par["parameter_block"], float), pack_block(ref))
    cxx, cc = find_compiler("c++"), find_compiler()
    if cxx is None or cc is None:
        pytest.skip("no C++ compiler (c++, g++, clang++ or $CXX) and C compiler on this machine: "
                    "the ros2 wrapper cannot be built here")
    q0 = build_scenario("exp1", robot).q0
    p0, R0 = RigidBody(robot).tcp_pose(q0)
    K = 400
    lst = lambda a: ", ".join(repr(float(x)) for x in np.ravel(a))  # noqa: E731
    (tmp_path / "main.cpp").write_text(f"""#include <cmath>
#include <cstdio>
#include "bcfe_controller.hpp"
#include "bcfe_params_indy7.h"
int main() {{
    bcfe::Controller ctrl(bcfe_indy7_params, BCFE_INDY7_PARAMS_LENGTH);
    const double q0[6] = {{{lst(q0)}}};
    double q[6], dq[6];
    ctrl.reset(q0);
    bcfe::TaskTarget tg = {{{{{lst(p0)}}}, {{{lst(R0)}}}, {{0, 0, 0, 0, 0, 0}}, {{0, 0, 0, 0, 0, 0}}}};
    for (int k = 0; k < {K}; ++k) {{
        for (int j = 0; j < 6; ++j) {{
            q[j] = q0[j] + 0.01 * std::sin(0.002 * k + j);
            dq[j] = 0.02 * std::cos(0.002 * k + j);
        }}
        tg.p[0] = {float(p0[0])!r} + 0.01 * std::sin(0.001 * k);
        const double* tau = ctrl.update(q, dq, tg);
        for (int j = 0; j < 6; ++j) std::printf("%.17g ", tau[j]);
        std::printf("\\n");
    }}
    return ctrl.fault() ? 1 : 0;
}}
""")
    run([cc, *STRICT_FLAGS, "-c", str(out / "bcfe_controller.c"), "-o", str(tmp_path / "c.o")])
    run([cxx, "-std=c++17", "-Wall", "-Wextra", "-pedantic", "-O2", "-Werror", "-I", str(out),
         str(tmp_path / "main.cpp"), str(tmp_path / "c.o"), "-o", str(tmp_path / "main"), "-lm"])
    res = subprocess.run([str(tmp_path / "main")], capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr
    got = np.array([[float(x) for x in ln.split()] for ln in res.stdout.splitlines()])
    ref.reset(q0)
    want = []
    for k in range(K):
        j = np.arange(6)
        q, dq = q0 + 0.01 * np.sin(0.002 * k + j), 0.02 * np.cos(0.002 * k + j)
        p = p0.copy()
        p[0] = p0[0] + 0.01 * np.sin(0.001 * k)
        want.append(ref.step(k * ref.dt, q, dq, TaskTarget(p, np.ascontiguousarray(R0), np.zeros(6), np.zeros(6))))
    np.testing.assert_allclose(got, np.array(want), atol=TOL, rtol=0)


def test_export_follows_the_output_folder_rules(tmp_path, monkeypatch, capsys):
    """Refuses a folder holding someone's files (and leaves them), replaces a previous export
    only with --overwrite, writes nothing on a bad config, chains after `bcfe fit-bound`."""
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    assert run_guarded(app, ["export", "--config", "indy7", "--out", str(mine)]) == 2
    assert "never deletes" in capsys.readouterr().err and (mine / "notes.txt").read_text() == "keep"
    out = tmp_path / "exp"
    assert run_guarded(app, ["export", "--config", "indy7", "--out", str(out)]) == 0
    assert run_guarded(app, ["export", "--config", "indy7", "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert run_guarded(app, ["export", "--config", "ur5", "--out", str(out), "--overwrite"]) == 0
    assert json.loads((out / "export.json").read_text())["robot"] == "ur5"
    bad = tmp_path / "bad.toml"
    bad.write_text(default_config_path("indy7").read_text().replace("control_rate_hz = 4000.0", "control_rate_hz = -1"))
    assert run_guarded(app, ["export", "--config", str(bad), "--out", str(tmp_path / "never")]) == 2
    err = capsys.readouterr().err
    assert "control_rate_hz" in err and not (tmp_path / "never").exists()
    assert run_guarded(app, ["export", str(tmp_path), "--config", "indy7"]) == 2
    assert run_guarded(app, ["export", "--config", "indy7", "--target", "rust", "--out", str(tmp_path / "x")]) == 2
    assert not (tmp_path / "x").exists()
    # chained: the newest runs/*/fit-bound, the export beside it
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("BCFE_RUNS", raising=False)
    fb = tmp_path / "runs" / "20260101-000000-000" / "fit-bound"
    fb.mkdir(parents=True)
    (fb / "bcfe.toml").write_text(default_config_path("indy7").read_text())
    assert run_guarded(app, ["export"]) == 0
    assert (fb.parent / "export" / "bcfe_params_indy7.h").is_file()


def test_small_arm_exports_joint_space_only_and_runs_in_the_loop(tmp_path):
    """A 2-joint URDF through `bcfe init-robot` and `bcfe export`: export.json says joint space
    only (eq. 8 needs 6 joints), and the exported library tracks in joint space on the plant
    equal to the numba tick."""
    if find_compiler() is None:
        pytest.skip(NO_CC)
    from tests.test_robot_urdf import _urdf

    urdf = tmp_path / "arm.urdf"
    urdf.write_text(_urdf())
    assert run_guarded(app, ["init-robot", str(urdf), "--out", str(tmp_path / "arm")]) == 0
    out = tmp_path / "export"
    assert run_guarded(app, ["export", "--config", str(tmp_path / "arm" / "bcfe.toml"), "--out", str(out)]) == 0
    man = json.loads((out / "export.json").read_text())
    assert man["spaces"] == ["joint"]
    cfg = load_config(tmp_path / "arm" / "bcfe.toml")
    robot = load_robot(cfg.robot, tcp=cfg.tcp)
    lib = CLibrary(compile_shared(tmp_path / "lib.so", extra=("-I", str(out))))
    block = np.fromfile(out / f"bcfe_params_{man['identifier']}.bin", dtype="<f8")
    ls = Lockstep(lib, "model", robot, cfg, block=block, space="joint", ff_velocity="nominal")
    q0 = np.where(np.isfinite(robot.lower + robot.upper), 0.5 * (robot.lower + robot.upper), 0.0)
    joint_loop(ls, robot, load_profile(str(tmp_path / "arm" / "plant.toml")), cfg.control_rate_hz, 0.3, q0, amp=0.1)
    assert ls.max_diff <= TOL and not ls.fault_mismatch and not ls.ref.fault, ls.ref.fault_reason


def test_without_a_c_compiler_export_works_and_the_tests_say_why(tmp_path, monkeypatch):
    """No compiler on PATH: `bcfe export` still writes its folder (it compiles nothing), and
    the tests that build the library skip with the reason."""
    import shutil

    import bcfe_tools.export.build as build
    from tests.export_lockstep import c_library

    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert build.find_compiler() is None and build.find_compiler("c++") is None
    assert run_guarded(app, ["export", "--config", "indy7", "--out", str(tmp_path / "x")]) == 0
    assert (tmp_path / "x" / "bcfe_params_indy7.h").is_file()
    with pytest.raises(pytest.skip.Exception, match="no C compiler"):
        c_library(tmp_path)
    with pytest.raises(build.BuildError, match="no C compiler"):
        compile_shared(tmp_path / "lib.so")
