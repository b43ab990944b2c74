<!-- mechlab test model (not a real arm): every MJCF feature the loader reads,
     checked against MuJoCo by tools/reference_benches/mujoco/mjcf_reference.py
     (tests/mjcf_arms.rs). Degrees, a zyx Euler sequence, every orientation
     form, joint pos and ref, two joints in one body, a <frame> holding a body,
     a welded body, nested default classes, sites (one placed by its class),
     an off-chain slide joint (locked) and a non-default gravity. -->
<mujoco model="features">
  <compiler angle="degree" eulerseq="zyx" autolimits="true"/>
  <option gravity="0.5 -1 -9.7"/>
  <default>
    <joint damping="0.3" armature="0.02"/>
    <default class="arm">
      <joint axis="0 1 0" range="-170 170"/>
      <site pos="0 0 0.01"/>
      <default class="wrist">
        <joint axis="1 0 0" armature="0.05"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0.1 0.2 0.3" euler="10 20 30" childclass="arm">
      <inertial pos="0 0 0.05" mass="2" diaginertia="0.01 0.02 0.03"/>
      <body name="l1" pos="0 0 0.2" axisangle="1 1 0 30">
        <joint name="j1" axis="0 0 1" pos="0.01 0.02 0" ref="15"/>
        <inertial pos="0.02 0.01 0.1" quat="0.9 0.1 0.3 0.2" mass="1.5" diaginertia="0.02 0.015 0.01"/>
        <frame pos="0 0.05 0.3" xyaxes="0 1 0 -1 0.3 0.2">
          <body name="l2">
            <joint name="j2a" pos="0 0 0.02"/>
            <joint name="j2b" class="wrist" pos="0.01 0 0"/>
            <inertial pos="0.1 0 0" mass="1.2" fullinertia="0.01 0.012 0.009 0.001 -0.0005 0.0007"/>
            <body name="weld" pos="0.3 0 0" zaxis="0 1 1">
              <inertial pos="0 0 0.02" mass="0.4" diaginertia="0.001 0.001 0.001"/>
              <body name="l3" pos="0 0 0.1" quat="0.7 0 0.7 0">
                <joint name="j3" type="slide" axis="0 0 1" range="-0.1 0.2"/>
                <inertial pos="0 0.03 0.05" mass="0.8" diaginertia="0.004 0.003 0.002"/>
                <body name="l4" pos="0 0 0.15" euler="5 -10 40">
                  <joint name="j4" class="wrist"/>
                  <inertial pos="0.02 0 0.03" mass="0.5" diaginertia="0.001 0.002 0.0015"/>
                  <site name="tcp" pos="0.05 0 0.08" euler="0 90 0"/>
                  <site name="mark"/>
                  <body name="finger" pos="0 0.04 0.1" zaxis="0 0 -1">
                    <joint name="fj" type="slide" axis="0 1 0" range="0 0.05"/>
                    <inertial pos="0 0 0.01" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </frame>
      </body>
    </body>
  </worldbody>
</mujoco>
