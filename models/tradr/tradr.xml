<!-- TRADR UGV (BlueBotics Absolem / NIFTi): two tracks and four flippers, 29 kg. Sizes from ROBOTS.md.
     Each track is a capsule over its sprocket and idler; each flipper the convex hull of its two
     pulleys (generated vertex lists, 12 points per circle). MuJoCo 2.2.2 has no moving surfaces:
     geoms with user="1 r" (left belt) or user="2 r" (right belt) are driven by travsim's belt
     callback (src/sim/tracks.h) at the belt speed in userdata; r = across/along friction ratio.
     Flipper angles: positive = tip down, 0 = straight out, for front and rear alike.
     Frame: x forward, y left, z up; the base body origin is on the sprocket axes, 0.0905 m above
     flat ground. -->
<mujoco model="tradr">
  <compiler angle="radian" autolimits="true"/>
  <!-- Euler (joint damping implicit): implicit cost 7 % of a step and changed 6 of 300 trials -->
  <option timestep="0.004" integrator="Euler" cone="elliptic" mpr_tolerance="1e-4" mpr_iterations="12"/>
  <size nuserdata="4" nuser_geom="2"/>
  <asset>
    <mesh name="tradr_track" vertex="-0.1595 -0.0485 0.0000 -0.1716 -0.0485 0.0452 -0.2047 -0.0485 0.0784 -0.2500 -0.0485 0.0905 -0.2952 -0.0485 0.0784 -0.3284 -0.0485 0.0452 -0.3405 -0.0485 0.0000 -0.3284 -0.0485 -0.0452 -0.2953 -0.0485 -0.0784 -0.2500 -0.0485 -0.0905 -0.2047 -0.0485 -0.0784 -0.1716 -0.0485 -0.0453 0.3405 -0.0485 0.0000 0.3284 -0.0485 0.0452 0.2953 -0.0485 0.0784 0.2500 -0.0485 0.0905 0.2048 -0.0485 0.0784 0.1716 -0.0485 0.0452 0.1595 -0.0485 0.0000 0.1716 -0.0485 -0.0452 0.2047 -0.0485 -0.0784 0.2500 -0.0485 -0.0905 0.2953 -0.0485 -0.0784 0.3284 -0.0485 -0.0453 -0.1595 0.0485 0.0000 -0.1716 0.0485 0.0452 -0.2047 0.0485 0.0784 -0.2500 0.0485 0.0905 -0.2952 0.0485 0.0784 -0.3284 0.0485 0.0452 -0.3405 0.0485 0.0000 -0.3284 0.0485 -0.0452 -0.2953 0.0485 -0.0784 -0.2500 0.0485 -0.0905 -0.2047 0.0485 -0.0784 -0.1716 0.0485 -0.0453 0.3405 0.0485 0.0000 0.3284 0.0485 0.0452 0.2953 0.0485 0.0784 0.2500 0.0485 0.0905 0.2048 0.0485 0.0784 0.1716 0.0485 0.0452 0.1595 0.0485 0.0000 0.1716 0.0485 -0.0452 0.2047 0.0485 -0.0784 0.2500 0.0485 -0.0905 0.2953 0.0485 -0.0784 0.3284 0.0485 -0.0453"/>
    <mesh name="tradr_flipper_front" vertex="0.0905 -0.0250 0.0000 0.0784 -0.0250 0.0452 0.0453 -0.0250 0.0784 0.0000 -0.0250 0.0905 -0.0452 -0.0250 0.0784 -0.0784 -0.0250 0.0452 -0.0905 -0.0250 0.0000 -0.0784 -0.0250 -0.0452 -0.0453 -0.0250 -0.0784 -0.0000 -0.0250 -0.0905 0.0453 -0.0250 -0.0784 0.0784 -0.0250 -0.0453 0.3590 -0.0250 0.0000 0.3551 -0.0250 0.0145 0.3445 -0.0250 0.0251 0.3300 -0.0250 0.0290 0.3155 -0.0250 0.0251 0.3049 -0.0250 0.0145 0.3010 -0.0250 0.0000 0.3049 -0.0250 -0.0145 0.3155 -0.0250 -0.0251 0.3300 -0.0250 -0.0290 0.3445 -0.0250 -0.0251 0.3551 -0.0250 -0.0145 0.0905 0.0250 0.0000 0.0784 0.0250 0.0452 0.0453 0.0250 0.0784 0.0000 0.0250 0.0905 -0.0452 0.0250 0.0784 -0.0784 0.0250 0.0452 -0.0905 0.0250 0.0000 -0.0784 0.0250 -0.0452 -0.0453 0.0250 -0.0784 -0.0000 0.0250 -0.0905 0.0453 0.0250 -0.0784 0.0784 0.0250 -0.0453 0.3590 0.0250 0.0000 0.3551 0.0250 0.0145 0.3445 0.0250 0.0251 0.3300 0.0250 0.0290 0.3155 0.0250 0.0251 0.3049 0.0250 0.0145 0.3010 0.0250 0.0000 0.3049 0.0250 -0.0145 0.3155 0.0250 -0.0251 0.3300 0.0250 -0.0290 0.3445 0.0250 -0.0251 0.3551 0.0250 -0.0145"/>
    <mesh name="tradr_flipper_rear" vertex="0.0905 -0.0250 0.0000 0.0784 -0.0250 0.0452 0.0453 -0.0250 0.0784 0.0000 -0.0250 0.0905 -0.0452 -0.0250 0.0784 -0.0784 -0.0250 0.0452 -0.0905 -0.0250 0.0000 -0.0784 -0.0250 -0.0452 -0.0453 -0.0250 -0.0784 -0.0000 -0.0250 -0.0905 0.0453 -0.0250 -0.0784 0.0784 -0.0250 -0.0453 -0.3010 -0.0250 0.0000 -0.3049 -0.0250 0.0145 -0.3155 -0.0250 0.0251 -0.3300 -0.0250 0.0290 -0.3445 -0.0250 0.0251 -0.3551 -0.0250 0.0145 -0.3590 -0.0250 0.0000 -0.3551 -0.0250 -0.0145 -0.3445 -0.0250 -0.0251 -0.3300 -0.0250 -0.0290 -0.3155 -0.0250 -0.0251 -0.3049 -0.0250 -0.0145 0.0905 0.0250 0.0000 0.0784 0.0250 0.0452 0.0453 0.0250 0.0784 0.0000 0.0250 0.0905 -0.0452 0.0250 0.0784 -0.0784 0.0250 0.0452 -0.0905 0.0250 0.0000 -0.0784 0.0250 -0.0452 -0.0453 0.0250 -0.0784 -0.0000 0.0250 -0.0905 0.0453 0.0250 -0.0784 0.0784 0.0250 -0.0453 -0.3010 0.0250 0.0000 -0.3049 0.0250 0.0145 -0.3155 0.0250 0.0251 -0.3300 0.0250 0.0290 -0.3445 0.0250 0.0251 -0.3551 0.0250 0.0145 -0.3590 0.0250 0.0000 -0.3551 0.0250 -0.0145 -0.3445 0.0250 -0.0251 -0.3300 0.0250 -0.0290 -0.3155 0.0250 -0.0251 -0.3049 0.0250 -0.0145"/>
  </asset>
  <default>
    <default class="tradr">
      <geom contype="2" conaffinity="1" condim="3" friction="1.0 0.005 0.0001" priority="1" solref="0.008 1"/>
      <default class="belt">
        <geom type="mesh" rgba="0.12 0.12 0.12 1"/>
      </default>
      <default class="flipper">
        <joint type="hinge" armature="0.05" damping="2" range="-2.6 1.6"/>
        <geom type="mesh" mass="0.75" rgba="0.95 0.78 0.1 1"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" childclass="tradr">
      <freejoint name="root"/>
      <geom name="chassis" type="box" size="0.25 0.12 0.07" pos="0 0 0.0495" mass="14.0" rgba="0.85 0.45 0.1 1"/>
      <geom name="track_left" class="belt" type="capsule" size="0.0905" fromto="-0.25 0.1985 0 0.25 0.1985 0" mass="6.0" user="1 0.6"/>
      <geom name="track_right" class="belt" type="capsule" size="0.0905" fromto="-0.25 -0.1985 0 0.25 -0.1985 0" mass="6.0" user="2 0.6"/>
      <body name="flipper_fl" pos="0.25 0.272 0">
        <joint name="flipper_fl" class="flipper" axis="0 1 0"/>
        <geom name="flipper_fl" class="flipper" mesh="tradr_flipper_front" user="1 0.6"/>
      </body>
      <body name="flipper_fr" pos="0.25 -0.272 0">
        <joint name="flipper_fr" class="flipper" axis="0 1 0"/>
        <geom name="flipper_fr" class="flipper" mesh="tradr_flipper_front" user="2 0.6"/>
      </body>
      <body name="flipper_rl" pos="-0.25 0.272 0">
        <joint name="flipper_rl" class="flipper" axis="0 -1 0"/>
        <geom name="flipper_rl" class="flipper" mesh="tradr_flipper_rear" user="1 0.6"/>
      </body>
      <body name="flipper_rr" pos="-0.25 -0.272 0">
        <joint name="flipper_rr" class="flipper" axis="0 -1 0"/>
        <geom name="flipper_rr" class="flipper" mesh="tradr_flipper_rear" user="2 0.6"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="flipper_fl" joint="flipper_fl" kp="400" forcelimited="true" forcerange="-80 80"/>
    <position name="flipper_fr" joint="flipper_fr" kp="400" forcelimited="true" forcerange="-80 80"/>
    <position name="flipper_rl" joint="flipper_rl" kp="400" forcelimited="true" forcerange="-80 80"/>
    <position name="flipper_rr" joint="flipper_rr" kp="400" forcelimited="true" forcerange="-80 80"/>
  </actuator>
</mujoco>
