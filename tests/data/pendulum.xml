<!-- A 1-DOF pendulum with gravity, for testing `bcfe identify --log ... --robot ...` on a
     robot other than the Indy7. A 2 kg point-like bob 0.3 m below a hinge about y, plus a
     reflected rotor inertia (armature) of 0.05 kg m^2. q = 0 hangs straight down. -->
<mujoco model="pendulum">
  <compiler angle="radian"/>
  <option timestep="0.0002" integrator="Euler" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="arm" pos="0 0 1">
      <joint name="hinge" type="hinge" axis="0 1 0" armature="0.05" range="-3.1 3.1"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.01" mass="0"/>
      <body name="bob" pos="0 0 -0.3">
        <inertial pos="0 0 0" mass="2.0" diaginertia="0.001 0.001 0.001"/>
        <site name="tcp" pos="0 0 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
