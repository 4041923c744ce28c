<!-- Robotnik Summit-XL: four driven wheels, skid-steer. Sizes and masses from ROBOTS.md.
     Wheels are ellipsoids (0.11 m rolling radius, 0.07 m half-width): round where they roll, a rounded
     tyre profile across, and 2.5x cheaper than cylinders against an hfield in MuJoCo 2.2.2.
     Frame: x forward, y left, z up; the base body origin is at wheel-axle height.
     Collision classes: robot geoms contype=2 conaffinity=1 (they touch the terrain, not each other). -->
<mujoco model="summit_xl">
  <compiler angle="radian" autolimits="true"/>
  <!-- implicit integration damps the stiff wheel velocity servos: no chatter at a 2 ms step -->
  <option timestep="0.002" integrator="implicit"/>
  <default>
    <default class="summit">
      <geom contype="2" conaffinity="1" condim="3" friction="1.0 0.005 0.0001" solref="0.005 1"/>
      <default class="summit_wheel">
        <geom type="ellipsoid" size="0.11 0.11 0.07" euler="1.5707963 0 0" mass="6.5" friction="1.0 0.01 0.0001" rgba="0.15 0.15 0.15 1"/>
        <joint type="hinge" axis="0 1 0" armature="0.05" damping="0.05"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" childclass="summit">
      <freejoint name="root"/>
      <!-- chassis 0.62 x 0.38 x 0.26 m, 25 kg, bottom 0.06 m above the axle plane -->
      <geom name="chassis" type="box" size="0.31 0.19 0.13" pos="0 0 0.11" mass="25" friction="0.3 0.005 0.0001" rgba="0.85 0.22 0.1 1"/>
      <body name="wheel_fl" pos="0.229 0.235 0"><joint name="wheel_fl" class="summit_wheel"/><geom name="wheel_fl" class="summit_wheel"/></body>
      <body name="wheel_fr" pos="0.229 -0.235 0"><joint name="wheel_fr" class="summit_wheel"/><geom name="wheel_fr" class="summit_wheel"/></body>
      <body name="wheel_rl" pos="-0.229 0.235 0"><joint name="wheel_rl" class="summit_wheel"/><geom name="wheel_rl" class="summit_wheel"/></body>
      <body name="wheel_rr" pos="-0.229 -0.235 0"><joint name="wheel_rr" class="summit_wheel"/><geom name="wheel_rr" class="summit_wheel"/></body>
    </body>
  </worldbody>
  <actuator>
    <!-- wheel velocity servos: ctrl in rad/s, torque limited to 40 N m per wheel -->
    <velocity name="wheel_fl" joint="wheel_fl" kv="20" ctrlrange="-27 27" forcelimited="true" forcerange="-40 40"/>
    <velocity name="wheel_fr" joint="wheel_fr" kv="20" ctrlrange="-27 27" forcelimited="true" forcerange="-40 40"/>
    <velocity name="wheel_rl" joint="wheel_rl" kv="20" ctrlrange="-27 27" forcelimited="true" forcerange="-40 40"/>
    <velocity name="wheel_rr" joint="wheel_rr" kv="20" ctrlrange="-27 27" forcelimited="true" forcerange="-40 40"/>
  </actuator>
</mujoco>
