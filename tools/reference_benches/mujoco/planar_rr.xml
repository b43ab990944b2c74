<mujoco model="planar_rr">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="Euler" gravity="0 -9.81 0">
    <flag energy="enable" contact="disable"/>
  </option>
  <worldbody>
    <body name="link1">
      <joint name="q1" type="hinge" axis="0 0 1"/>
      <inertial pos="0.2 0 0" mass="2.0" diaginertia="2.6666666666666673e-05 0.026666666666666672 0.026666666666666672"/>
      <body name="link2" pos="0.4 0 0">
        <joint name="q2" type="hinge" axis="0 0 1"/>
        <inertial pos="0.15 0 0" mass="1.5" diaginertia="1.1249999999999997e-05 0.011249999999999998 0.011249999999999998"/>
      </body>
    </body>
  </worldbody>
</mujoco>
