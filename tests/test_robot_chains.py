"""URDF arms as vendors ship them: collision meshes MuJoCo cannot decode or find, the arm's
one serial chain (gripper fingers after the flange, several arms), and a URDF's own joint
friction kept out of the simulated plant."""
from __future__ import annotations

import shutil
import tomllib

import mujoco
import numpy as np
import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import ModelError
from bcfe_tools.robot import load_robot
from bcfe_tools.robots.catalog import example_robot_data_dir
from bcfe_tools.robots.chain import ChainRequest

INERTIAL = """<inertial><origin xyz="0 0 0.1"/><mass value="{m}"/>
    <inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>"""


def _link(name: str, geom: str = "", m: float = 1.0, i: float = 0.01) -> str:
    return f'<link name="{name}">{INERTIAL.format(m=m, i=i)}{geom}</link>'


def _joint(name, parent, child, kind="revolute", axis="0 0 1", xyz="0 0 0.2", lim="-2 2", extra=""):
    lo, hi = lim.split()
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}"/><axis xyz="{axis}"/><limit lower="{lo}" upper="{hi}" effort="30" velocity="3"/>'
            f'{extra}</joint>')


def _robot(*parts: str) -> str:
    return '<?xml version="1.0"?>\n<robot name="arm"><link name="base"/>' + "".join(parts) + "</robot>\n"


def _mesh(filename: str, scale: str = "", xyz: str = "0 0 0") -> str:
    sc = f' scale="{scale}"' if scale else ""
    return (f'<visual><geometry><mesh filename="{filename}"/></geometry></visual><collision>'
            f'<origin xyz="{xyz}"/><geometry><mesh filename="{filename}"{sc}/></geometry></collision>')


def _erd(rel: str):
    root = example_robot_data_dir()
    assert root is not None, "example-robot-data is a dependency of bcfe"
    return root / rel


def _worst_disagreement(robot, states: int = 50) -> float:
    """Largest relative M and C q̇ + g difference between MuJoCo and pinocchio at seeded states."""
    model, rb = robot.mujoco_model(), RigidBody(robot)
    data, n = mujoco.MjData(model), robot.n
    rng = np.random.default_rng(4)
    worst = 0.0
    for _ in range(states):
        q = rng.uniform(np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi))
        dq = rng.uniform(-2.0, 2.0, n)
        data.qpos[:], data.qvel[:] = q, dq
        mujoco.mj_forward(model, data)
        M = np.zeros((n, n))
        mujoco.mj_fullM(model, data, M)
        for a, b in ((rb.mass_matrix(q), M), (rb.bias(q, dq), data.qfrc_bias)):
            worst = max(worst, np.abs(a - b).max() / max(np.abs(b).max(), 1e-12))
    return worst


# --- meshes -------------------------------------------------------------------------------

def test_meshes_mujoco_cannot_decode_become_stated_primitives(tmp_path):
    """A Collada mesh with an upper-case extension becomes its bounding box (trimesh, scale
    applied, centred where the mesh is); a damaged STL (no decoder can read it) the link's
    inertia-equivalent sphere; a good STL with an upper-case extension stays a mesh. One note
    lists the two replaced; inertias are the URDF's; MuJoCo and pinocchio agree on M, C q̇ + g."""
    import trimesh

    dae = _erd("kinova_description/meshes/hand_2finger.dae")
    shutil.copy(dae, tmp_path / "HAND.DAE")
    shutil.copy(_erd("ur_description/meshes/ur5/collision/base.stl"), tmp_path / "BASE.STL")
    (tmp_path / "broken.stl").write_bytes(b"solid broken\nthis is no facet\nendsolid\n")
    p = tmp_path / "arm.urdf"
    p.write_text(_robot(_link("l1", _mesh("BASE.STL"), m=2.0), _link("l2", _mesh("HAND.DAE", "0.5 0.5 0.5", "0 0 0.1")),
                        _link("l3", _mesh("broken.stl"), m=0.5, i=0.0005),
                        _joint("a", "base", "l1"), _joint("b", "l1", "l2", axis="0 1 0"),
                        _joint("c", "l2", "l3", axis="1 0 0")))
    r = load_robot(p)
    notes = [n for n in r.notes if "collision mesh" in n]
    assert len(notes) == 1 and "2 collision mesh(es)" in notes[0]
    assert "'l2' HAND.DAE: bounding box" in notes[0] and "'l3' broken.stl: sphere r 0.05 m" in notes[0]
    assert "BASE.STL" not in notes[0]
    m = r.mujoco_model()
    geom = {m.body(m.geom_bodyid[g]).name: g for g in range(m.ngeom)}
    assert m.geom_type[geom["l1"]] == mujoco.mjtGeom.mjGEOM_MESH
    lo, hi = np.asarray(trimesh.load(dae, force="mesh").bounds) * 0.5
    g = geom["l2"]
    assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
    np.testing.assert_allclose(m.geom_size[g], (hi - lo) / 2, rtol=1e-6)
    np.testing.assert_allclose(m.geom_pos[g], np.array([0, 0, 0.1]) + (lo + hi) / 2, atol=1e-8)
    # sphere of a solid with m = 0.5 kg, I = 5e-4 kg m²: r = sqrt(5 I / 2 m) = 0.05 m
    assert m.geom_type[geom["l3"]] == mujoco.mjtGeom.mjGEOM_SPHERE
    assert m.geom_size[geom["l3"], 0] == pytest.approx(0.05)
    np.testing.assert_allclose(m.body_mass[[m.body(x).id for x in ("l1", "l2", "l3")]], [2.0, 1.0, 0.5])
    assert _worst_disagreement(r) < 1e-9
    # the tool's plate contact is stated: here the sphere on l3, the TCP's link
    assert r.notes[-1].startswith("the tool's plate contact") and "sphere r 0.05 m on 'l3'" in r.notes[-1]


def test_kinova_and_baxter_load_with_their_contact_geometry_stated():
    """The two example-robot-data arms init-robot refused: the Kinova's 11 Collada meshes and
    Baxter's 2 become boxes; the Kinova's hand box carries its TCP, and the note says so."""
    k = load_robot(_erd("kinova_description/robots/kinova.urdf"))
    assert k.n == 6 and k.tcp_frame == "j2s6s200_end_effector"
    assert any(n.startswith("11 collision mesh(es) replaced") for n in k.notes)
    assert "box 0.063 x 0.109 x 0.12 m on 'j2s6s200_link_6'" in k.notes[-1]
    b = load_robot(_erd("baxter_description/urdf/baxter.urdf"), chain=ChainRequest(arm="right"))
    assert b.n == 7 and b.tcp_frame == "right_gripper"
    assert any(n.startswith("2 collision mesh(es) replaced") and "base_link_collision.DAE" in n for n in b.notes)


# --- one serial chain ----------------------------------------------------------------------

def _gripper_arm(finger_kind: str) -> str:
    fingers = "".join(
        _link(f, m=0.05, i=1e-5) + _joint(j, "hand", f, kind=finger_kind, axis="0 1 0", xyz=f"0 {y} 0.05",
                                          lim="0 0.04" if finger_kind == "prismatic" else "0 0.8")
        for f, j, y in (("finger_l", "fl", 0.02), ("finger_r", "fr", -0.02)))
    return _robot(_link("l1"), _link("l2"), _link("hand", m=0.3, i=3e-4),
                  _joint("a", "base", "l1"), _joint("b", "l1", "l2", axis="0 1 0"),
                  '<joint name="flange" type="fixed"><parent link="l2"/><child link="hand"/>'
                  '<origin xyz="0 0 0.2"/></joint>', fingers)


@pytest.mark.parametrize("finger_kind", ["revolute", "prismatic"])
def test_gripper_fingers_are_not_arm_joints_nor_the_tcp(tmp_path, finger_kind):
    """Two fingers on the hand (revolute after the wrist flange, or prismatic jaws): the arm
    is joints a, b, the fingers are locked with a note, and the TCP is the hand, not a jaw."""
    p = tmp_path / "arm.urdf"
    p.write_text(_gripper_arm(finger_kind))
    r = load_robot(p)
    assert r.joint_names == ("a", "b") and set(r.locked) == {"fl", "fr"}
    assert r.tcp_frame == "hand"
    if finger_kind == "revolute":
        (note,) = [n for n in r.notes if "locked" in n]
        assert "fl at 0 rad" in note and "fr at 0 rad" in note and "after the wrist flange 'hand'" in note
    assert _worst_disagreement(r) < 1e-9


def test_identify_refuses_a_joint_its_sweep_cannot_fit_before_any_sweep(tmp_path, capsys):
    """A joint whose range leaves no room for the plateau sweep (±0.3 rad) is refused with
    its name and range before any joint is swept (no output folder), not a crash mid-run."""
    p = tmp_path / "arm.urdf"
    p.write_text(_robot(_link("l1"), _link("l2"), _joint("a", "base", "l1"),
                        _joint("b", "l1", "l2", axis="0 0 1", lim="-0.3 0.3")))
    assert run_guarded(app, ["init-robot", str(p), "--rate", "1000", "--out", str(tmp_path / "c")]) == 0
    capsys.readouterr()
    out = tmp_path / "id"
    code = run_guarded(app, ["identify", "--robot", str(p), "--plant", str(tmp_path / "c" / "plant.toml"),
                             "--speeds", "4", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "joint 'b' cannot be swept" in err and "[-0.3, 0.3] rad" in err and "Traceback" not in err
    assert not out.exists()


def test_sweep_pose_leaves_room_where_q0_clips_onto_a_limit():
    """The Kinova's joint 2 range [0.82, 5.46] rad clips q = 0 onto its end: the sweep pose
    keeps every swept joint SWEEP_ROOM inside its limits."""
    from bcfe_tools.identify.sweep import SWEEP_ROOM, sweep_pose

    r = load_robot(_erd("kinova_description/robots/kinova.urdf"))
    rb = RigidBody(r)
    for k in range(r.n):
        q = sweep_pose(r, rb, k)
        assert min(r.upper[k] - q[k], q[k] - r.lower[k]) >= SWEEP_ROOM - 1e-9


def test_several_arms_are_refused_unless_one_is_chosen(tmp_path):
    """Baxter (head and two arms on the torso): refused with the branches and the --arm hint;
    --arm left, or --base-link/--tip-link, gives that arm's 7 joints, the others locked."""
    baxter = _erd("baxter_description/urdf/baxter.urdf")
    with pytest.raises(ModelError) as e:
        load_robot(baxter)
    msg = str(e.value)
    assert "several arms" in msg and "--arm head|left|right" in msg and "right_s0" in msg and "\n" not in msg
    left = load_robot(baxter, chain=ChainRequest(arm="left"))
    assert left.joint_names == tuple(f"left_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2"))
    assert {"head_pan", "right_s0", "right_w2"} <= set(left.locked)
    right = load_robot(baxter, chain=ChainRequest(base_link="right_arm_mount", tip_link="right_gripper"))
    assert right.joint_names == tuple(f"right_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2"))
    with pytest.raises(ModelError, match="--arm 'middle' matches 0 of the branches"):
        load_robot(baxter, chain=ChainRequest(arm="middle"))
    with pytest.raises(ModelError, match="'left_gripper' is not below link 'right_arm_mount'"):
        load_robot(baxter, chain=ChainRequest(base_link="right_arm_mount", tip_link="left_gripper"))


def test_init_robot_writes_the_chosen_arm_as_its_own_urdf(tmp_path, capsys):
    """init-robot --arm right writes OUT/baxter_right.urdf (joints off the chain fixed), which
    loads as that arm alone and is the config's robot; without --arm, one error line."""
    baxter = _erd("baxter_description/urdf/baxter.urdf")
    assert run_guarded(app, ["init-robot", str(baxter), "--out", str(tmp_path / "x")]) == 2
    assert "--arm head|left|right" in capsys.readouterr().err and not (tmp_path / "x").exists()
    out = tmp_path / "c"
    assert run_guarded(app, ["init-robot", str(baxter), "--arm", "right", "--out", str(out)]) == 0
    chain = out / "baxter_right.urdf"
    r = load_robot(chain)
    assert r.joint_names == load_robot(baxter, chain=ChainRequest(arm="right")).joint_names
    assert tomllib.loads((out / "bcfe.toml").read_text())["robot"] == str(chain.resolve())
    assert run_guarded(app, ["init-robot", str(baxter), "--arm", "right", "--out", str(out)]) == 2  # no overwrite


# --- the URDF's own joint friction -----------------------------------------------------------

def test_urdf_dynamics_never_become_plant_friction(tmp_path):
    """<dynamics damping friction> would be MuJoCo joint damping and frictionloss, friction the
    plant profile does not state: they are zero in the robot's and the plant's MuJoCo model,
    with one note naming both joints and their values."""
    from bcfe_tools.plant import Plant, load_profile

    dyn = '<dynamics damping="0.5" friction="1.2"/>'
    p = tmp_path / "arm.urdf"
    p.write_text(_robot(_link("l1"), _link("l2"), _joint("a", "base", "l1", extra=dyn),
                        _joint("b", "l1", "l2", axis="0 1 0", extra=dyn)))
    r = load_robot(p)
    (note,) = [n for n in r.notes if "<dynamics>" in n]
    assert "a (damping 0.5, friction 1.2); b (damping 0.5, friction 1.2)" in note
    m = r.mujoco_model()
    assert np.all(m.dof_damping == 0) and np.all(m.dof_frictionloss == 0)
    assert run_guarded(app, ["init-robot", str(p), "--out", str(tmp_path / "c")]) == 0
    plant = Plant(r, load_profile(tmp_path / "c" / "plant.toml"), seed=0)
    assert np.all(plant.model.dof_frictionloss == 0)


def test_mjcf_joint_friction_is_zeroed_with_a_note(tmp_path):
    """An MJCF's joint frictionloss and damping are set to 0 with a note, as a URDF's."""
    p = tmp_path / "arm.xml"
    p.write_text("""<mujoco><worldbody><body name="l1"><inertial pos="0 0 0.1" mass="1" diaginertia="0.01 0.01 0.01"/>
      <joint name="a" type="hinge" axis="0 0 1" range="-2 2" frictionloss="0.8" damping="0.3"/>
      <body name="l2" pos="0 0 0.2"><inertial pos="0 0 0.1" mass="1" diaginertia="0.01 0.01 0.01"/>
      <joint name="b" type="hinge" axis="0 1 0" range="-2 2"/><site name="tcp" pos="0 0 0.2"/></body></body>
      </worldbody></mujoco>""")
    r = load_robot(p)
    assert r.notes == ("joint damping/frictionloss of 1 joint(s) set to 0: a (damping 0.3, frictionloss 0.8) — the "
                       "simulated plant's friction is its plant profile's (plant.toml) alone",)
    m = r.mujoco_model()
    assert np.all(m.dof_damping == 0) and np.all(m.dof_frictionloss == 0)


def test_a_moving_link_without_inertial_is_one_clear_error(tmp_path):
    """Inertias come from <inertial> only: a moving link with a collision box but no
    <inertial> is refused saying so, not given a mass from its geometry that pinocchio lacks."""
    p = tmp_path / "arm.urdf"
    box = '<link name="l1"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>'
    p.write_text(_robot(box, _link("l2"), _joint("a", "base", "l1"), _joint("b", "l1", "l2", axis="0 1 0")))
    with pytest.raises(ModelError, match=r"no <inertial>.*never from geometry"):
        load_robot(p)


def test_a_locked_hinge_folds_its_angle_into_the_joint_origin(tmp_path):
    """A finger hinge whose range excludes 0 ([0.2, 0.8] rad about a tilted axis) is locked at
    0.2 rad: its link sits where the unlocked model puts it at 0.2 rad (pinocchio on the
    original URDF), in MuJoCo and pinocchio alike."""
    import pinocchio as pin

    finger = (_link("finger", m=0.05, i=1e-5) + '<joint name="f" type="revolute"><parent link="hand"/>'
              '<child link="finger"/><origin xyz="0.01 0.02 0.05" rpy="0.3 -0.2 0.5"/><axis xyz="0 0.6 0.8"/>'
              '<limit lower="0.2" upper="0.8" effort="5" velocity="1"/></joint>')
    text = _robot(_link("l1"), _link("l2"), _link("hand", m=0.3, i=3e-4), _joint("a", "base", "l1"),
                  _joint("b", "l1", "l2", axis="0 1 0"), '<joint name="flange" type="fixed"><parent link="l2"/>'
                  '<child link="hand"/><origin xyz="0 0 0.2"/></joint>',
                  finger, _link("tip", m=0.01, i=1e-6),
                  '<joint name="t" type="fixed"><parent link="finger"/><child link="tip"/><origin xyz="0 0 0.04"/>'
                  '</joint>')
    # the hand has one finger branch after the flange: a serial chain, so pick it out explicitly
    p = tmp_path / "arm.urdf"
    p.write_text(text)
    r = load_robot(p, chain=ChainRequest(tip_link="hand"))
    assert r.joint_names == ("a", "b") and r.locked == {"f": 0.2}
    full = pin.buildModelFromXML(text)
    fd = full.createData()
    q = np.array([0.4, -0.3, 0.2])  # a, b, f
    pin.framesForwardKinematics(full, fd, q)
    want = fd.oMf[full.getFrameId("tip")]
    pm = r.pinocchio_model()
    pd = pm.createData()
    pin.framesForwardKinematics(pm, pd, q[:2])
    got = pd.oMf[pm.getFrameId("tip")]
    np.testing.assert_allclose(got.translation, want.translation, atol=1e-12)
    np.testing.assert_allclose(got.rotation, want.rotation, atol=1e-12)
    m = r.mujoco_model()
    d = mujoco.MjData(m)
    d.qpos[:] = q[:2]
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.xpos[m.body("tip").id], want.translation, atol=1e-12)


def test_a_jaw_at_the_chains_end_is_no_arm_joint(tmp_path):
    """A one-jaw gripper in series after the wrist (a hinge named 'gripper' moving link 'jaw',
    as the SO-100's): locked with a note, and the TCP is the wrist's link, not the jaw."""
    p = tmp_path / "arm.urdf"
    p.write_text(_robot(_link("l1"), _link("wrist"), _link("jaw", m=0.05, i=1e-5), _joint("a", "base", "l1"),
                        _joint("b", "l1", "wrist", axis="0 1 0"),
                        _joint("gripper", "wrist", "jaw", axis="1 0 0", xyz="0 0 0.1", lim="-0.2 1.5")))
    r = load_robot(p)
    assert r.joint_names == ("a", "b") and r.locked == {"gripper": 0.0} and r.tcp_frame == "wrist"
    assert any("moves 'jaw', a gripper's jaw by its name" in n for n in r.notes)
    # with the chain's end given, the user's choice stands
    assert load_robot(p, chain=ChainRequest(tip_link="jaw")).joint_names == ("a", "b", "gripper")


def test_z1_is_six_arm_joints_each_sweepable_and_its_urdf_friction_ignored():
    """The Unitree Z1 of example-robot-data: its gripper hinge (the 7th joint, range
    [-1.57, 0] rad) is locked and not the TCP; every arm joint's default sweep can be built
    (it crashed with 'negative dimensions' once the jaw or a joint whose q = 0 sits on its
    limit was swept); its <dynamics damping friction> (1-2 N m) are noted and absent from MuJoCo."""
    from bcfe_tools.identify.design import SweepDesign
    from bcfe_tools.identify.sweep import check_sweepable

    r = load_robot(_erd("z1_description/urdf/z1.urdf"))
    assert r.joint_names == tuple(f"joint{i}" for i in range(1, 7)) and r.locked == {"jointGripper": 0.0}
    assert r.tcp_frame == "gripperStator"
    check_sweepable(r, list(range(r.n)), SweepDesign(), None, 1e-3)
    assert any(n.startswith("<dynamics> of 6 joint(s) ignored") and "joint2 (damping 2, friction 2)" in n
               for n in r.notes)
    m = r.mujoco_model()
    assert np.all(m.dof_damping == 0) and np.all(m.dof_frictionloss == 0)


ERD_ARMS = ["ur_description/urdf/ur3_robot.urdf", "ur_description/urdf/ur10_robot.urdf",
            "panda_description/urdf/panda.urdf", "xarm_description/urdf/xarm7.urdf", "z1_description/urdf/z1.urdf",
            "so_arm_description/urdf/so100.urdf", "so_arm_description/urdf/so101.urdf",
            "kinova_description/robots/kinova.urdf", "double_pendulum_description/urdf/double_pendulum.urdf",
            "asr_twodof_description/urdf/TwoDofs.urdf"]


@pytest.mark.parametrize("rel", ERD_ARMS)
def test_the_configs_joint_reader_agrees_with_the_loader(rel, tmp_path, capsys):
    """The config and profile checks read a model's joints from its XML (no simulator built);
    they must be the loader's joints, the locked ones (a jaw at the chain's end, fingers off it)
    left out too — the Z1's and SO-100's init-robot refused the config it had just made
    ('nric.K': wrong length, expected one per joint incl. the locked jaw). Then init-robot
    writes files that load."""
    from bcfe_tools.config._joints import joint_names

    root = example_robot_data_dir()
    if root is None:
        pytest.skip("example-robot-data not installed")
    path = root / rel
    assert joint_names(str(path)) == load_robot(path).joint_names
    if "z1" in rel or "so100" in rel:
        capsys.readouterr()
        assert run_guarded(app, ["init-robot", str(path), "--out", str(tmp_path / "gen")]) == 0, capsys.readouterr().err
        from bcfe_tools.config import load_config

        assert load_config(tmp_path / "gen" / "bcfe.toml").joint_names == load_robot(path).joint_names
