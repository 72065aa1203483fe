"""The robot loader accepts bundled names, MJCF and URDF paths, and rejects bad files clearly."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_tools.errors import ModelError
from bcfe_tools.robot import load_robot

URDF = """<?xml version="1.0"?>
<robot name="arm2">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
    <inertia ixx="0.005" iyy="0.005" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="a" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="40" velocity="3"/></joint>
  <joint name="b" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="20" velocity="4"/></joint>
  <transmission name="t"/>
</robot>
"""

BALL = """<mujoco><worldbody><body><joint type="ball"/><geom size="0.1" mass="1"/></body></worldbody></mujoco>"""


def test_bundled_name_and_path_give_the_same_robot():
    """Loading 'indy7' by name or by its file path gives the same joints and limits."""
    a = load_robot("indy7")
    b = load_robot(a.path)
    assert a.joint_names == b.joint_names
    np.testing.assert_array_equal(a.effort_limit, b.effort_limit)


def test_urdf_limits_are_read(tmp_path):
    """A URDF's revolute joints, position, velocity and effort limits are exposed."""
    p = tmp_path / "arm2.urdf"
    p.write_text(URDF)
    r = load_robot(p)
    assert r.joint_names == ("a", "b")
    np.testing.assert_allclose(r.upper, [2, 1.5])
    np.testing.assert_allclose(r.velocity_limit, [3, 4])
    np.testing.assert_allclose(r.effort_limit, [40, 20])
    np.testing.assert_allclose(r.gear_ratio, [1, 1])


@pytest.mark.parametrize(
    "name, text, needle",
    [
        ("missing.xml", None, "not found"),
        ("broken.xml", "<mujoco><worldbody><body>", "cannot load"),
        ("ball.xml", BALL, "ball joint"),
        ("empty.xml", "<mujoco><worldbody/></mujoco>", "no joints"),
        ("model.stl", "solid x", "unsupported model file type"),
    ],
)
def test_bad_model_files_give_one_clear_error(tmp_path, name, text, needle):
    """A missing, unparsable or unsupported model raises ModelError naming the file."""
    p = tmp_path / name
    if text is not None:
        p.write_text(text)
    with pytest.raises(ModelError) as info:
        load_robot(p)
    assert str(p) in str(info.value) and needle in str(info.value)
