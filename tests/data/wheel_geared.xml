<!-- A 1-DOF continuous joint without limits and without gravity torque (vertical axis, mass
     on the axis), for testing `bcfe identify --log` on multi-turn and wrapped positions.
     Inertia about the axis: armature 0.05 kg m^2 + disc 0.01 kg m^2. -->
<mujoco model="wheel">
  <custom><numeric name="bcfe_gear_ratio" data="50"/></custom>
  <compiler angle="radian"/>
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="disc" pos="0 0 0.5">
      <joint name="spin" type="hinge" axis="0 0 1" armature="0.05" limited="false"/>
      <inertial pos="0 0 0" mass="2.0" diaginertia="0.006 0.006 0.01"/>
      <site name="tcp" pos="0.1 0 0"/>
    </body>
  </worldbody>
</mujoco>
