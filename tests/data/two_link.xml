<!-- A 2-DOF arm in the vertical x-z plane, for logs where one joint moves and the other is
     held: both hinges about y, a 3 kg point mass 0.4 m from the shoulder, 1.5 kg 0.3 m from
     the elbow, armature 0.05 kg m^2 each. q = 0 hangs straight down. -->
<mujoco model="two_link">
  <compiler angle="radian"/>
  <option timestep="0.0002" integrator="Euler" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="upper" pos="0 0 1.5">
      <joint name="shoulder" type="hinge" axis="0 1 0" armature="0.05" range="-3.1 3.1"/>
      <inertial pos="0 0 -0.4" mass="3.0" diaginertia="0.002 0.002 0.002"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.01" mass="0"/>
      <body name="fore" pos="0 0 -0.4">
        <inertial pos="0 0 -0.3" mass="1.5" diaginertia="0.001 0.001 0.001"/>
        <joint name="elbow" type="hinge" axis="0 1 0" armature="0.05" range="-3.1 3.1"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.01" mass="0"/>
        <site name="tcp" pos="0 0 -0.3"/>
      </body>
    </body>
  </worldbody>
</mujoco>
