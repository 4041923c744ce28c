<!-- Traxxas TRX-4-like crawler (sizes from ROBOTS.md): wheelbase 0.324 m, track 0.249 m, length 0.586 m,
     ground clearance 0.08 m, 2.8 kg, tyres r 0.06 m. Two solid axles, each on a vertical slide
     (suspension travel +-0.03 m, spring 1400 N/m, damper 40 N s/m) and a roll hinge (articulation
     +-0.4 rad), under a chassis with portal hubs (axle centre 0.02 m above the wheel centre is folded
     into the clearance). Front wheels steer on knuckles (position servos, +-0.55 rad). Locked diffs and
     a locked transfer case: joint equalities tie every wheel to the front-left one, so all four turn
     at one speed, as on the real crawler with its lockers engaged.
     Frame: x forward, y left, z up; the base origin is at wheel-centre height.
     Robot geoms: contype 2 / conaffinity 1 (terrain only). -->
<mujoco model="trx4">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicit"/>
  <default>
    <default class="trx">
      <geom contype="2" conaffinity="1" condim="3" friction="1.0 0.005 0.0001"/>
      <default class="tyre">
        <geom type="ellipsoid" size="0.06 0.06 0.025" euler="1.5707963 0 0" mass="0.14" friction="1.1 0.01 0.0001" rgba="0.1 0.1 0.1 1"/>
        <joint type="hinge" axis="0 1 0" armature="0.002" damping="0.002"/>
      </default>
      <default class="axle_slide"><joint type="slide" axis="0 0 1" range="-0.03 0.03" stiffness="1400" damping="40" armature="0.01"/></default>
      <default class="axle_roll"><joint type="hinge" axis="1 0 0" range="-0.4 0.4" stiffness="2" damping="0.5" armature="0.001"/></default>
      <default class="steer"><joint type="hinge" axis="0 0 1" range="-0.55 0.55" armature="0.001" damping="0.05"/></default>
    </default>
  </default>
  <worldbody>
    <body name="base" childclass="trx">
      <freejoint name="root"/>
      <!-- chassis and body shell: 0.50 x 0.16 x 0.14 m, bottom 0.02 m above the wheel centres (0.08 m clearance) -->
      <geom name="chassis" type="box" size="0.25 0.08 0.07" pos="0 0 0.09" mass="1.7" friction="0.4 0.005 0.0001" rgba="0.8 0.1 0.1 1"/>
      <body name="front_axle" pos="0.162 0 0">
        <joint name="front_travel" class="axle_slide"/>
        <joint name="front_roll" class="axle_roll"/>
        <geom name="front_axle" type="capsule" fromto="0 -0.1 0.02 0 0.1 0.02" size="0.015" mass="0.25" contype="0" conaffinity="0" rgba="0.3 0.3 0.3 1"/>
        <body name="knuckle_fl" pos="0 0.1245 0">
          <joint name="steer_fl" class="steer"/>
          <geom type="sphere" size="0.012" mass="0.02" contype="0" conaffinity="0"/>
          <body name="wheel_fl"><joint name="wheel_fl" class="tyre"/><geom name="wheel_fl" class="tyre"/></body>
        </body>
        <body name="knuckle_fr" pos="0 -0.1245 0">
          <joint name="steer_fr" class="steer"/>
          <geom type="sphere" size="0.012" mass="0.02" contype="0" conaffinity="0"/>
          <body name="wheel_fr"><joint name="wheel_fr" class="tyre"/><geom name="wheel_fr" class="tyre"/></body>
        </body>
      </body>
      <body name="rear_axle" pos="-0.162 0 0">
        <joint name="rear_travel" class="axle_slide"/>
        <joint name="rear_roll" class="axle_roll"/>
        <geom name="rear_axle" type="capsule" fromto="0 -0.1 0.02 0 0.1 0.02" size="0.015" mass="0.25" contype="0" conaffinity="0" rgba="0.3 0.3 0.3 1"/>
        <body name="wheel_rl" pos="0 0.1245 0"><joint name="wheel_rl" class="tyre"/><geom name="wheel_rl" class="tyre"/></body>
        <body name="wheel_rr" pos="0 -0.1245 0"><joint name="wheel_rr" class="tyre"/><geom name="wheel_rr" class="tyre"/></body>
      </body>
    </body>
  </worldbody>
  <equality>
    <!-- locked front and rear diffs and transfer case: every wheel at the front-left wheel's angle -->
    <joint joint1="wheel_fr" joint2="wheel_fl" polycoef="0 1 0 0 0" solref="0.004 1"/>
    <joint joint1="wheel_rl" joint2="wheel_fl" polycoef="0 1 0 0 0" solref="0.004 1"/>
    <joint joint1="wheel_rr" joint2="wheel_fl" polycoef="0 1 0 0 0" solref="0.004 1"/>
  </equality>
  <actuator>
    <!-- one motor through the locked drivetrain, modelled as four equal wheel servos (ctrl rad/s) -->
    <velocity name="wheel_fl" joint="wheel_fl" kv="0.6" ctrlrange="-25 25" forcelimited="true" forcerange="-1.2 1.2"/>
    <velocity name="wheel_fr" joint="wheel_fr" kv="0.6" ctrlrange="-25 25" forcelimited="true" forcerange="-1.2 1.2"/>
    <velocity name="wheel_rl" joint="wheel_rl" kv="0.6" ctrlrange="-25 25" forcelimited="true" forcerange="-1.2 1.2"/>
    <velocity name="wheel_rr" joint="wheel_rr" kv="0.6" ctrlrange="-25 25" forcelimited="true" forcerange="-1.2 1.2"/>
    <position name="steer_fl" joint="steer_fl" kp="8" ctrlrange="-0.55 0.55" forcelimited="true" forcerange="-1 1"/>
    <position name="steer_fr" joint="steer_fr" kp="8" ctrlrange="-0.55 0.55" forcelimited="true" forcerange="-1 1"/>
  </actuator>
</mujoco>
