<mujoco model="puma560">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81"/>
  <default><joint damping="0" armature="0" frictionloss="0" limited="false"/></default>
  <worldbody>
    <body name="link1" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0">
      <joint name="q1" type="hinge" axis="0 0 1" range="-2.792526803190927 2.792526803190927"/>
      <inertial pos="0.0 0.0 0.6718299999999999" quat="0.7071067811865476 0.7071067811865475 0.0 0.0" mass="0.001" diaginertia="0.175 0.35 0.175"/>
      <geom name="link1" type="capsule" fromto="0 0 0 0.0 0.0 0.6718299999999999" size="0.02" contype="1" conaffinity="0" group="3" mass="0"/>
      <body name="link2" pos="0.0 0.0 0.6718299999999999" quat="0.7071067811865476 0.7071067811865475 0.0 0.0">
        <joint name="q2" type="hinge" axis="0 0 1" range="-0.7853981633974483 3.9269908169872414"/>
        <inertial pos="0.068 0.006 0.2275" quat="1.0 0.0 0.0 0.0" mass="17.4" diaginertia="0.13 0.524 0.539"/>
        <geom name="link2" type="capsule" fromto="0 0 0 0.4318 0.0 0.0" size="0.02" contype="1" conaffinity="0" group="3" mass="0"/>
        <body name="link3" pos="0.4318 0.0 0.0" quat="1.0 0.0 0.0 0.0">
          <joint name="q3" type="hinge" axis="0 0 1" range="-3.9269908169872414 0.7853981633974483"/>
          <inertial pos="0.0 0.07 0.16415" quat="0.7071067811865476 -0.7071067811865475 0.0 0.0" mass="4.8" diaginertia="0.066 0.086 0.02"/>
          <geom name="link3" type="capsule" fromto="0 0 0 0.0203 0.0 0.15005" size="0.02" contype="1" conaffinity="0" group="3" mass="0"/>
          <body name="link4" pos="0.0203 0.0 0.15005" quat="0.7071067811865476 -0.7071067811865475 0.0 0.0">
            <joint name="q4" type="hinge" axis="0 0 1" range="-1.9198621771937625 2.9670597283903604"/>
            <inertial pos="0.0 1.1634144591899855e-18 0.45080000000000003" quat="0.7071067811865476 0.7071067811865475 0.0 0.0" mass="0.82" diaginertia="0.0018 0.0013 0.0018"/>
            <geom name="link4" type="capsule" fromto="0 0 0 0.0 0.0 0.4318" size="0.02" contype="1" conaffinity="0" group="3" mass="0"/>
            <body name="link5" pos="0.0 0.0 0.4318" quat="0.7071067811865476 0.7071067811865475 0.0 0.0">
              <joint name="q5" type="hinge" axis="0 0 1" range="-1.7453292519943295 1.7453292519943295"/>
              <inertial pos="0.0 0.0 0.0" quat="0.7071067811865476 -0.7071067811865475 0.0 0.0" mass="0.34" diaginertia="0.0003 0.0004 0.0003"/>
              <geom name="link5" type="sphere" size="0.02" contype="1" conaffinity="0" group="3" mass="0"/>
              <body name="link6" pos="0.0 0.0 0.0" quat="0.7071067811865476 -0.7071067811865475 0.0 0.0">
                <joint name="q6" type="hinge" axis="0 0 1" range="-4.642575810304916 4.642575810304916"/>
                <inertial pos="0.0 0.0 0.032" quat="1.0 0.0 0.0 0.0" mass="0.09" diaginertia="0.00015 0.00015 4e-05"/>
                <geom name="link6" type="sphere" size="0.02" contype="1" conaffinity="0" group="3" mass="0"/>
                <site name="hand" pos="0.0 0.0 0.0"/>
                <geom name="hand" type="sphere" size="0.03" pos="0.0 0.0 0.0" friction="0.5 0.005 0.0001" contype="1" conaffinity="0" mass="0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
