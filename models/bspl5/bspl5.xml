<!-- 5BSPL: a Minitaur-like quadruped with four five-bar symmetric planar linkage legs (sizes from
     ROBOTS.md). Each leg: two coaxial hip motors drive proximal links (l1 = 0.10 m); two distal links
     (l2 = 0.20 m) hinge on their ends and are joined at the toe by an <equality><connect>, which closes
     the chain. The model is written at the nominal stance: swing psi = 0, leg extension r = 0.20 m
     (mean motor angle theta0 = 104.48 deg), so every joint reads 0 there and the chain is closed at qpos0.
     Joint axes are -y: a positive angle swings a link forward (+x). Only the feet and the base touch
     the terrain (contype 2 / conaffinity 1, never each other): no self-collision inside a leg.
     Frame: x forward, y left, z up; the base origin is on the hip axes. 6.0 kg: base 3 kg, 8 motors
     x 0.25 kg at the hips, links 4 x (2 x 0.06 + 2 x 0.065) kg. -->
<mujoco model="bspl5">
  <compiler angle="radian" autolimits="true"/>
  <!-- 1 ms step (closed chains and light links). Euler: the hip servos are position-only (kp, no kv),
       so MuJoCo 2.2's implicit integrator added nothing Euler's implicit joint damping lacks, at 45 %
       of a step -->
  <option timestep="0.001" integrator="Euler"/>
  <default>
    <default class="bspl">
      <geom contype="0" conaffinity="0" condim="3" friction="1.0 0.005 0.0001"/>
      <joint type="hinge" axis="0 -1 0"/>
      <default class="motor"><joint armature="0.003" damping="0.08"/></default>
      <default class="knee"><joint armature="0.0002" damping="0.005"/></default>
      <default class="proximal"><geom type="capsule" size="0.009" mass="0.06" rgba="0.95 0.55 0.1 1"/></default>
      <default class="distal"><geom type="capsule" size="0.007" mass="0.065" rgba="0.9 0.9 0.92 1"/></default>
      <default class="foot"><geom type="sphere" size="0.02" mass="0.005" contype="2" conaffinity="1" friction="1.0 0.005 0.0001" solref="0.004 1" rgba="0.1 0.1 0.1 1"/></default>
      <default class="hip"><geom type="cylinder" size="0.035 0.03" euler="1.5707963 0 0" mass="0.5" rgba="0.15 0.15 0.15 1"/></default>
    </default>
  </default>
  <worldbody>
    <body name="base" childclass="bspl">
      <freejoint name="root"/>
      <geom name="base" type="box" size="0.165 0.07 0.035" mass="3" contype="2" conaffinity="1" friction="0.6 0.005 0.0001" rgba="0.1 0.35 0.75 1"/>
      <geom name="fl_motors" class="hip" pos="0.21 0.084 0"/>
      <body name="fl_a" pos="0.21 0.12 0">
        <joint name="fl_a" class="motor"/>
        <geom class="proximal" fromto="0 0 0 0.0968246 0 -0.025"/>
        <body name="fl_a2" pos="0.0968246 0 -0.025">
          <joint name="fl_a_knee" class="knee"/>
          <geom class="distal" fromto="0 0 0 -0.0968246 0 -0.175"/>
          <geom name="fl_foot" class="foot" pos="-0.0968246 0 -0.175"/>
        </body>
      </body>
      <body name="fl_b" pos="0.21 0.12 0">
        <joint name="fl_b" class="motor"/>
        <geom class="proximal" fromto="0 0 0 -0.0968246 0 -0.025"/>
        <body name="fl_b2" pos="-0.0968246 0 -0.025">
          <joint name="fl_b_knee" class="knee"/>
          <geom class="distal" fromto="0 0 0 0.0968246 0 -0.175"/>
        </body>
      </body>
      <geom name="fr_motors" class="hip" pos="0.21 -0.084 0"/>
      <body name="fr_a" pos="0.21 -0.12 0">
        <joint name="fr_a" class="motor"/>
        <geom class="proximal" fromto="0 0 0 0.0968246 0 -0.025"/>
        <body name="fr_a2" pos="0.0968246 0 -0.025">
          <joint name="fr_a_knee" class="knee"/>
          <geom class="distal" fromto="0 0 0 -0.0968246 0 -0.175"/>
          <geom name="fr_foot" class="foot" pos="-0.0968246 0 -0.175"/>
        </body>
      </body>
      <body name="fr_b" pos="0.21 -0.12 0">
        <joint name="fr_b" class="motor"/>
        <geom class="proximal" fromto="0 0 0 -0.0968246 0 -0.025"/>
        <body name="fr_b2" pos="-0.0968246 0 -0.025">
          <joint name="fr_b_knee" class="knee"/>
          <geom class="distal" fromto="0 0 0 0.0968246 0 -0.175"/>
        </body>
      </body>
      <geom name="rl_motors" class="hip" pos="-0.21 0.084 0"/>
      <body name="rl_a" pos="-0.21 0.12 0">
        <joint name="rl_a" class="motor"/>
        <geom class="proximal" fromto="0 0 0 0.0968246 0 -0.025"/>
        <body name="rl_a2" pos="0.0968246 0 -0.025">
          <joint name="rl_a_knee" class="knee"/>
          <geom class="distal" fromto="0 0 0 -0.0968246 0 -0.175"/>
          <geom name="rl_foot" class="foot" pos="-0.0968246 0 -0.175"/>
        </body>
      </body>
      <body name="rl_b" pos="-0.21 0.12 0">
        <joint name="rl_b" class="motor"/>
        <geom class="proximal" fromto="0 0 0 -0.0968246 0 -0.025"/>
        <body name="rl_b2" pos="-0.0968246 0 -0.025">
          <joint name="rl_b_knee" class="knee"/>
          <geom class="distal" fromto="0 0 0 0.0968246 0 -0.175"/>
        </body>
      </body>
      <geom name="rr_motors" class="hip" pos="-0.21 -0.084 0"/>
      <body name="rr_a" pos="-0.21 -0.12 0">
        <joint name="rr_a" class="motor"/>
        <geom class="proximal" fromto="0 0 0 0.0968246 0 -0.025"/>
        <body name="rr_a2" pos="0.0968246 0 -0.025">
          <joint name="rr_a_knee" class="knee"/>
          <geom class="distal" fromto="0 0 0 -0.0968246 0 -0.175"/>
          <geom name="rr_foot" class="foot" pos="-0.0968246 0 -0.175"/>
        </body>
      </body>
      <body name="rr_b" pos="-0.21 -0.12 0">
        <joint name="rr_b" class="motor"/>
        <geom class="proximal" fromto="0 0 0 -0.0968246 0 -0.025"/>
        <body name="rr_b2" pos="-0.0968246 0 -0.025">
          <joint name="rr_b_knee" class="knee"/>
          <geom class="distal" fromto="0 0 0 0.0968246 0 -0.175"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <!-- the toe joins the two distal links; stiff (2 ms = 2 steps, MuJoCo's safe minimum) -->
    <connect name="fl_toe" body1="fl_a2" body2="fl_b2" anchor="-0.0968246 0 -0.175" solref="0.002 1"/>
    <connect name="fr_toe" body1="fr_a2" body2="fr_b2" anchor="-0.0968246 0 -0.175" solref="0.002 1"/>
    <connect name="rl_toe" body1="rl_a2" body2="rl_b2" anchor="-0.0968246 0 -0.175" solref="0.002 1"/>
    <connect name="rr_toe" body1="rr_a2" body2="rr_b2" anchor="-0.0968246 0 -0.175" solref="0.002 1"/>
  </equality>
  <actuator>
    <!-- direct-drive hip motors: position servos on the angle from the nominal stance, 3.5 N m limit;
         kp 45 N m/rad: softer servos (20, 30) let the stance feet slip on 0.05 m steps and 10 deg ramps -->
    <position name="fl_a" joint="fl_a" kp="45" ctrlrange="-3 3" forcelimited="true" forcerange="-3.5 3.5"/>
    <position name="fl_b" joint="fl_b" kp="45" ctrlrange="-3 3" forcelimited="true" forcerange="-3.5 3.5"/>
    <position name="fr_a" joint="fr_a" kp="45" ctrlrange="-3 3" forcelimited="true" forcerange="-3.5 3.5"/>
    <position name="fr_b" joint="fr_b" kp="45" ctrlrange="-3 3" forcelimited="true" forcerange="-3.5 3.5"/>
    <position name="rl_a" joint="rl_a" kp="45" ctrlrange="-3 3" forcelimited="true" forcerange="-3.5 3.5"/>
    <position name="rl_b" joint="rl_b" kp="45" ctrlrange="-3 3" forcelimited="true" forcerange="-3.5 3.5"/>
    <position name="rr_a" joint="rr_a" kp="45" ctrlrange="-3 3" forcelimited="true" forcerange="-3.5 3.5"/>
    <position name="rr_b" joint="rr_b" kp="45" ctrlrange="-3 3" forcelimited="true" forcerange="-3.5 3.5"/>
  </actuator>
</mujoco>
