"""URDF arms: package:// meshes, transmissions, locked joints, the TCP frame, and the bundled
UR5 and Panda (example-robot-data) meaning the same robot to MuJoCo and pinocchio: package:// meshes found, gear ratios
read, finger slides locked."""
from __future__ import annotations

import shutil

import mujoco
import numpy as np
import pytest

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import ModelError
from bcfe_tools.robot import load_robot
from bcfe_tools.robots.catalog import example_robot_data_dir

LINK = """<link name="{name}"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>{geom}</link>"""
MESH = '<collision><geometry><mesh filename="{mesh}"/></geometry></collision>'


def _urdf(mesh: str = "", transmission: str = "", extra: str = "") -> str:
    geom = MESH.format(mesh=mesh) if mesh else ""
    return f"""<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  {LINK.format(name="l1", geom=geom)}
  {LINK.format(name="l2", geom="")}
  <joint name="a" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="40" velocity="3"/></joint>
  <joint name="b" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="20" velocity="4"/></joint>
  {extra}
  {transmission}
</robot>
"""


@pytest.fixture(scope="module")
def stl():
    root = example_robot_data_dir()
    assert root is not None, "example-robot-data is a dependency of bcfe"
    return root / "ur_description" / "meshes" / "ur5" / "collision" / "base.stl"


def test_package_mesh_resolved_in_the_urdfs_own_tree(tmp_path, stl):
    """Failure 1: package://PKG/… is found where PKG is an ancestor folder of the URDF."""
    (tmp_path / "mypkg" / "urdf").mkdir(parents=True)
    (tmp_path / "mypkg" / "meshes").mkdir()
    shutil.copy(stl, tmp_path / "mypkg" / "meshes" / "base.stl")
    p = tmp_path / "mypkg" / "urdf" / "arm.urdf"
    p.write_text(_urdf("package://mypkg/meshes/base.stl"))
    m = load_robot(p).mujoco_model()
    assert m.nmesh == 1


def test_package_mesh_resolved_through_ros_package_path(tmp_path, stl, monkeypatch):
    """package://PKG is looked up in ROS_PACKAGE_PATH; relative paths beside the URDF."""
    (tmp_path / "ws" / "otherpkg" / "meshes").mkdir(parents=True)
    shutil.copy(stl, tmp_path / "ws" / "otherpkg" / "meshes" / "base.stl")
    (tmp_path / "elsewhere").mkdir()
    p = tmp_path / "elsewhere" / "arm.urdf"
    p.write_text(_urdf("package://otherpkg/meshes/base.stl"))
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "ws"))
    assert load_robot(p).mujoco_model().nmesh == 1
    shutil.copy(stl, tmp_path / "elsewhere" / "b.stl")
    q = tmp_path / "elsewhere" / "rel.urdf"
    q.write_text(_urdf("b.stl"))
    assert load_robot(q).mujoco_model().nmesh == 1


def test_missing_mesh_is_replaced_with_a_note_saying_where_it_was_expected(tmp_path, monkeypatch):
    """An unresolvable package:// collision mesh does not stop the load: it becomes the link's
    inertia-equivalent sphere (r = √(5 Ī / 2m) = 0.158 m, clipped to 0.15) at the mesh origin,
    and one note names the mesh, the package and ROS_PACKAGE_PATH."""
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    p = tmp_path / "arm.urdf"
    p.write_text(_urdf("package://nopkg_xyz/meshes/base.stl"))
    r = load_robot(p)
    (note,) = [n for n in r.notes if "collision mesh" in n]
    assert "\n" not in note and "nopkg_xyz" in note and "ROS_PACKAGE_PATH" in note and "sphere r 0.15 m" in note
    m = r.mujoco_model()
    (g,) = [g for g in range(m.ngeom) if m.geom_bodyid[g] == m.body("l1").id]
    assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE and m.geom_size[g, 0] == pytest.approx(0.15)


def test_gear_ratio_from_transmission(tmp_path):
    """Failure 2: <mechanicalReduction> of a joint's transmission is its gear ratio."""
    tr = """<transmission name="ta"><type>transmission_interface/SimpleTransmission</type>
      <joint name="a"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
      <actuator name="ma"><mechanicalReduction>160</mechanicalReduction></actuator></transmission>
      <transmission name="tb"><joint name="b"/><actuator name="mb"/><mechanicalReduction>100</mechanicalReduction>
      </transmission>"""
    p = tmp_path / "arm.urdf"
    p.write_text(_urdf(transmission=tr))
    r = load_robot(p)
    np.testing.assert_allclose(r.gear_ratio, [160, 100])
    assert r.gear_declared.tolist() == [True, True]


def test_prismatic_joint_is_locked_at_a_stated_position(tmp_path):
    """Failure 3: a slide is locked (with a note) at 0 clipped into its range, and the
    child link sits where the slide put it, for MuJoCo and pinocchio alike."""
    extra = """<link name="finger"><inertial><mass value="0.1"/>
      <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="slide" type="prismatic"><parent link="l2"/><child link="finger"/>
      <origin xyz="0 0 0.1" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 1"/>
      <limit lower="0.02" upper="0.04" effort="10" velocity="0.1"/></joint>"""
    p = tmp_path / "arm.urdf"
    p.write_text(_urdf(extra=extra))
    r = load_robot(p)
    assert r.joint_names == ("a", "b")
    assert r.locked == {"slide": 0.02}
    assert any("slide" in n and "locked at 0.02 m" in n for n in r.notes)
    assert r.tcp_frame == "l2"  # never the jaw a locked slide carries
    import pinocchio as pin

    pm = r.pinocchio_model()
    pd = pm.createData()
    pin.framesForwardKinematics(pm, pd, np.zeros(2))
    pos = pd.oMf[pm.getFrameId("finger")].translation
    np.testing.assert_allclose(pos, [0.02, 0.0, 0.3], atol=1e-12)  # axis z rotated onto world x
    m = r.mujoco_model()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.xpos[m.body("finger").id], pos, atol=1e-12)


def test_tcp_frame_choice_and_errors(tmp_path):
    """--tcp picks a link; an unknown name is one error listing the links after the last joint."""
    p = tmp_path / "arm.urdf"
    p.write_text(_urdf())
    assert load_robot(p).tcp_frame == "l2"
    assert load_robot(p, tcp="l1").tcp_frame == "l1"
    with pytest.raises(ModelError, match=r"--tcp 'flange' is no link or site.*l2"):
        load_robot(p, tcp="flange")


def _erd_arm(name: str):
    """A bundled name, or an example-robot-data URDF with undecodable meshes (its chain)."""
    from bcfe_tools.robots.chain import ChainRequest

    files = {"kinova": ("kinova_description/robots/kinova.urdf", None),
             "baxter-left": ("baxter_description/urdf/baxter.urdf", ChainRequest(arm="left")),
             "baxter-right": ("baxter_description/urdf/baxter.urdf",
                              ChainRequest(base_link="right_arm_mount", tip_link="right_gripper"))}
    if name not in files:
        return load_robot(name)
    rel, chain = files[name]
    return load_robot(example_robot_data_dir() / rel, chain=chain)


@pytest.mark.parametrize("name, n, tcp", [("ur5", 6, "tool0"), ("panda", 7, "panda_hand_tcp"),
                                          ("kinova", 6, "j2s6s200_end_effector"), ("baxter-left", 7, "left_gripper"),
                                          ("baxter-right", 7, "right_gripper")])
def test_bundled_urdf_arms_agree_between_mujoco_and_pinocchio(name, n, tcp):
    """UR5, Panda, and the Kinova Jaco and one Baxter arm (Collada meshes replaced by boxes,
    other joints locked) from example-robot-data: M (rotor inertia included), C q̇ + g, the TCP
    Jacobian and position agree to 1e-8 relative at 100 seeded random states; limits come
    from the URDF; both models carry the same generic armature."""
    robot = _erd_arm(name)
    assert robot.n == n and robot.tcp_frame == tcp
    assert np.all(np.isfinite(robot.velocity_limit)) and np.all(np.isfinite(robot.effort_limit))
    model = robot.mujoco_model()
    data = mujoco.MjData(model)
    rb = RigidBody(robot)
    site = model.site(tcp).id
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(100):
        q = rng.uniform(np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi))
        dq = rng.uniform(-robot.velocity_limit, robot.velocity_limit)
        data.qpos[:], data.qvel[:] = q, dq
        mujoco.mj_forward(model, data)
        M = np.zeros((n, n))
        mujoco.mj_fullM(model, data, M)
        jp, jr = np.zeros((3, n)), np.zeros((3, n))
        mujoco.mj_jacSite(model, data, jp, jr, site)
        for a, b in ((rb.mass_matrix(q), M), (rb.bias(q, dq), data.qfrc_bias),
                     (rb.tcp_jacobian(q), np.vstack([jp, jr])), (rb.tcp_pose(q)[0], data.site_xpos[site])):
            worst = max(worst, np.abs(a - b).max() / max(np.abs(b).max(), 1e-12))
    assert worst < 1e-8
    # the generic rotor inertia (robots.urdf) is in both models, so M above includes it
    from bcfe_tools.robots.urdf import generic_armature

    arm = [generic_armature(e, g) for e, g in zip(robot.effort_limit, robot.gear_ratio)]
    np.testing.assert_allclose(model.dof_armature, arm, rtol=1e-12)
    np.testing.assert_allclose(rb.model.armature, arm, rtol=1e-12)
    assert min(arm) > 0.02


def test_panda_fingers_are_locked_with_a_note():
    """The Panda's two finger slides are locked closed (0 m), each with a note; its URDF's
    joint damping 0.003 is ignored with a third."""
    r = load_robot("panda")
    assert r.locked == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    assert len(r.notes) == 3 and all("locked at 0 m" in n for n in r.notes[:2])
    assert r.notes[2].startswith("<dynamics> of 7 joint(s) ignored") and r.tcp_frame == "panda_hand_tcp"


@pytest.mark.parametrize("mesh", ["/etc/passwd", "file:///etc/shadow", "../../../../../../../../etc/passwd",
                                  "package://mypkg/../../../../../../../etc/passwd", "meshes/link.stl"])
def test_mesh_paths_outside_the_models_folders_are_refused_unopened(tmp_path, stl, mesh):
    """A collision mesh that resolves outside the model's folder (the package holding the URDF)
    and the package folders searched — an absolute system file, ../ out of the tree,
    package:// with ../, a link inside the tree pointing out — refuses the model with one
    line naming the mesh and the folder; the URDF is never compiled with it."""
    pkg = tmp_path / "ws" / "mypkg"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "package.xml").write_text("<package/>")
    (pkg / "meshes" / "link.stl").symlink_to("/etc/passwd")  # a link out of the tree
    p = pkg / "urdf" / "arm.urdf"
    p.write_text(_urdf(mesh if mesh != "meshes/link.stl" else "../meshes/link.stl"))
    with pytest.raises(ModelError, match="outside the model's folder") as info:
        load_robot(p).mujoco_model()
    assert "\n" not in str(info.value) and str(pkg) in str(info.value)


def test_meshes_inside_the_model_and_its_packages_still_load(tmp_path, stl):
    """The usual layouts stay accepted: urdf/ beside meshes/ (../meshes/x.stl) without a
    package.xml, and package://PKG inside a package."""
    (tmp_path / "robot" / "urdf").mkdir(parents=True)
    (tmp_path / "robot" / "meshes").mkdir()
    shutil.copy(stl, tmp_path / "robot" / "meshes" / "base.stl")
    p = tmp_path / "robot" / "urdf" / "arm.urdf"
    p.write_text(_urdf("../meshes/base.stl"))
    assert load_robot(p).mujoco_model().nmesh == 1
