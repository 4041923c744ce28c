<!-- Cooperative Asguard: a front and a rear Asguard latched together; the latch lets them pitch
     (+-0.7 rad), roll a little (+-0.2 rad) and yaw +-0.6 rad against each other: the rear half steers
     itself toward the front one through that yaw (robot.json "articulation"; models/README).
     Wheel servos kv 10 (the single asguard's 4 left a turning half's wheels at half their speed).
     Generated once from the star-wheel layout below and then kept by hand; sizes from ROBOTS.md.
     Star wheel: five capsule spokes 72 deg apart, tip radius 0.20 m; the diagonal wheel pairs start
     half a spoke (36 deg) apart and the controller keeps them so (phase coordination).
     Frame: x forward, y left, z up; the base body origin is at axle height. -->
<mujoco model="asguard_coop">
  <compiler angle="radian" autolimits="true"/>
  <!-- Euler (joint damping implicit): h kv / I ~ 0.03 for the wheel servos, stable and monotone; the
       implicit integrator cost 18 % of a step and changed no outcome beyond chaos (README: Speed) -->
  <option timestep="0.002" integrator="Euler"/>
  <default>
    <default class="asguard">
      <geom contype="2" conaffinity="1" condim="3" friction="1.0 0.005 0.0001" solref="0.005 1"/>
      <default class="spoke">
        <geom type="capsule" size="0.025" mass="0.12" friction="1.0 0.01 0.0001" rgba="0.2 0.2 0.2 1"/>
      </default>
      <!-- armature: the geared drive's rotor seen at the wheel (~3e-5 kg m2 x a 1:100 gear squared).
           It decides skid-steering: at 0.01 a wheel stopped at each spoke's touchdown (traced: 0.5 of
           2.6 rad/s; its kv 4 servo gives ~8 N m, the spoke's grip takes ~10), so the planted spokes
           gripped and the robot hardly turned: coop on the spot 0.10 -> 0.16 rad/s, asguard 0.65 ->
           1.58 rad/s (models/README) -->
      <default class="star">
        <joint type="hinge" axis="0 1 0" armature="0.3" damping="0.05"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" childclass="asguard">
      <freejoint name="root"/>
      <geom name="front_chassis" type="box" size="0.25 0.125 0.05" pos="0 0 0.02" mass="7.6" rgba="0.15 0.35 0.8 1"/>
      <body name="front_wheel_fl" pos="0.25 0.19 0"><joint name="front_wheel_fl" class="star"/>
          <geom name="front_wheel_fl_spoke0" class="spoke" fromto="0 0 0 0.00000 0 -0.17500"/>
          <geom name="front_wheel_fl_spoke1" class="spoke" fromto="0 0 0 0.16643 0 -0.05408"/>
          <geom name="front_wheel_fl_spoke2" class="spoke" fromto="0 0 0 0.10286 0 0.14158"/>
          <geom name="front_wheel_fl_spoke3" class="spoke" fromto="0 0 0 -0.10286 0 0.14158"/>
          <geom name="front_wheel_fl_spoke4" class="spoke" fromto="0 0 0 -0.16643 0 -0.05408"/></body>
      <body name="front_wheel_fr" pos="0.25 -0.19 0"><joint name="front_wheel_fr" class="star"/>
          <geom name="front_wheel_fr_spoke0" class="spoke" fromto="0 0 0 0.10286 0 -0.14158"/>
          <geom name="front_wheel_fr_spoke1" class="spoke" fromto="0 0 0 0.16643 0 0.05408"/>
          <geom name="front_wheel_fr_spoke2" class="spoke" fromto="0 0 0 0.00000 0 0.17500"/>
          <geom name="front_wheel_fr_spoke3" class="spoke" fromto="0 0 0 -0.16643 0 0.05408"/>
          <geom name="front_wheel_fr_spoke4" class="spoke" fromto="0 0 0 -0.10286 0 -0.14158"/></body>
      <body name="front_wheel_rl" pos="-0.25 0.19 0"><joint name="front_wheel_rl" class="star"/>
          <geom name="front_wheel_rl_spoke0" class="spoke" fromto="0 0 0 0.10286 0 -0.14158"/>
          <geom name="front_wheel_rl_spoke1" class="spoke" fromto="0 0 0 0.16643 0 0.05408"/>
          <geom name="front_wheel_rl_spoke2" class="spoke" fromto="0 0 0 0.00000 0 0.17500"/>
          <geom name="front_wheel_rl_spoke3" class="spoke" fromto="0 0 0 -0.16643 0 0.05408"/>
          <geom name="front_wheel_rl_spoke4" class="spoke" fromto="0 0 0 -0.10286 0 -0.14158"/></body>
      <body name="front_wheel_rr" pos="-0.25 -0.19 0"><joint name="front_wheel_rr" class="star"/>
          <geom name="front_wheel_rr_spoke0" class="spoke" fromto="0 0 0 0.00000 0 -0.17500"/>
          <geom name="front_wheel_rr_spoke1" class="spoke" fromto="0 0 0 0.16643 0 -0.05408"/>
          <geom name="front_wheel_rr_spoke2" class="spoke" fromto="0 0 0 0.10286 0 0.14158"/>
          <geom name="front_wheel_rr_spoke3" class="spoke" fromto="0 0 0 -0.10286 0 0.14158"/>
          <geom name="front_wheel_rr_spoke4" class="spoke" fromto="0 0 0 -0.16643 0 -0.05408"/></body>
      <!-- the latch: harpoon of the rear robot locked in the front robot's slot, 0.475 m behind each centre -->
      <body name="rear" pos="-0.95 0 0">
        <joint name="latch_pitch" type="hinge" axis="0 1 0" pos="0.475 0 0.02" range="-0.7 0.7" limited="true" damping="0.5"/>
        <joint name="latch_yaw" type="hinge" axis="0 0 1" pos="0.475 0 0.02" range="-0.6 0.6" limited="true" damping="0.5" stiffness="0.5"/>
        <joint name="latch_roll" type="hinge" axis="1 0 0" pos="0.475 0 0.02" range="-0.2 0.2" limited="true" damping="0.5" stiffness="5"/>
        <geom name="latch" type="capsule" fromto="0.25 0 0.02 0.70 0 0.02" size="0.02" mass="0.2" rgba="0.9 0.15 0.1 1"/>
        <geom name="rear_chassis" type="box" size="0.25 0.125 0.05" pos="0 0 0.02" mass="7.6" rgba="0.15 0.35 0.8 1"/>
        <body name="rear_wheel_fl" pos="0.25 0.19 0"><joint name="rear_wheel_fl" class="star"/>
          <geom name="rear_wheel_fl_spoke0" class="spoke" fromto="0 0 0 0.00000 0 -0.17500"/>
          <geom name="rear_wheel_fl_spoke1" class="spoke" fromto="0 0 0 0.16643 0 -0.05408"/>
          <geom name="rear_wheel_fl_spoke2" class="spoke" fromto="0 0 0 0.10286 0 0.14158"/>
          <geom name="rear_wheel_fl_spoke3" class="spoke" fromto="0 0 0 -0.10286 0 0.14158"/>
          <geom name="rear_wheel_fl_spoke4" class="spoke" fromto="0 0 0 -0.16643 0 -0.05408"/></body>
        <body name="rear_wheel_fr" pos="0.25 -0.19 0"><joint name="rear_wheel_fr" class="star"/>
          <geom name="rear_wheel_fr_spoke0" class="spoke" fromto="0 0 0 0.10286 0 -0.14158"/>
          <geom name="rear_wheel_fr_spoke1" class="spoke" fromto="0 0 0 0.16643 0 0.05408"/>
          <geom name="rear_wheel_fr_spoke2" class="spoke" fromto="0 0 0 0.00000 0 0.17500"/>
          <geom name="rear_wheel_fr_spoke3" class="spoke" fromto="0 0 0 -0.16643 0 0.05408"/>
          <geom name="rear_wheel_fr_spoke4" class="spoke" fromto="0 0 0 -0.10286 0 -0.14158"/></body>
        <body name="rear_wheel_rl" pos="-0.25 0.19 0"><joint name="rear_wheel_rl" class="star"/>
          <geom name="rear_wheel_rl_spoke0" class="spoke" fromto="0 0 0 0.10286 0 -0.14158"/>
          <geom name="rear_wheel_rl_spoke1" class="spoke" fromto="0 0 0 0.16643 0 0.05408"/>
          <geom name="rear_wheel_rl_spoke2" class="spoke" fromto="0 0 0 0.00000 0 0.17500"/>
          <geom name="rear_wheel_rl_spoke3" class="spoke" fromto="0 0 0 -0.16643 0 0.05408"/>
          <geom name="rear_wheel_rl_spoke4" class="spoke" fromto="0 0 0 -0.10286 0 -0.14158"/></body>
        <body name="rear_wheel_rr" pos="-0.25 -0.19 0"><joint name="rear_wheel_rr" class="star"/>
          <geom name="rear_wheel_rr_spoke0" class="spoke" fromto="0 0 0 0.00000 0 -0.17500"/>
          <geom name="rear_wheel_rr_spoke1" class="spoke" fromto="0 0 0 0.16643 0 -0.05408"/>
          <geom name="rear_wheel_rr_spoke2" class="spoke" fromto="0 0 0 0.10286 0 0.14158"/>
          <geom name="rear_wheel_rr_spoke3" class="spoke" fromto="0 0 0 -0.10286 0 0.14158"/>
          <geom name="rear_wheel_rr_spoke4" class="spoke" fromto="0 0 0 -0.16643 0 -0.05408"/></body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <velocity name="front_wheel_fl" joint="front_wheel_fl" kv="10" ctrlrange="-8 8" forcelimited="true" forcerange="-15 15"/>
    <velocity name="front_wheel_fr" joint="front_wheel_fr" kv="10" ctrlrange="-8 8" forcelimited="true" forcerange="-15 15"/>
    <velocity name="front_wheel_rl" joint="front_wheel_rl" kv="10" ctrlrange="-8 8" forcelimited="true" forcerange="-15 15"/>
    <velocity name="front_wheel_rr" joint="front_wheel_rr" kv="10" ctrlrange="-8 8" forcelimited="true" forcerange="-15 15"/>
    <velocity name="rear_wheel_fl" joint="rear_wheel_fl" kv="10" ctrlrange="-8 8" forcelimited="true" forcerange="-15 15"/>
    <velocity name="rear_wheel_fr" joint="rear_wheel_fr" kv="10" ctrlrange="-8 8" forcelimited="true" forcerange="-15 15"/>
    <velocity name="rear_wheel_rl" joint="rear_wheel_rl" kv="10" ctrlrange="-8 8" forcelimited="true" forcerange="-15 15"/>
    <velocity name="rear_wheel_rr" joint="rear_wheel_rr" kv="10" ctrlrange="-8 8" forcelimited="true" forcerange="-15 15"/>
  </actuator>
</mujoco>
