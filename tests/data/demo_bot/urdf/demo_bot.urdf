<?xml version="1.0"?>
<!-- A small skid-steer robot for the URDF import test: COLLADA meshes found through package://,
     two body meshes with one file stem, a fixed sensor mast, right wheels spinning about -y. -->
<robot name="demo_bot">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="8.0"/><inertia ixx="0.08" iyy="0.18" izz="0.22" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="package://demo_bot/meshes/visual/body.dae"/></geometry><material name="grey"/></visual>
    <collision><geometry><mesh filename="package://demo_bot/meshes/collision/body.dae"/></geometry></collision>
  </link>
  <link name="mast">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.4"/><inertia ixx="0.001" iyy="0.001" izz="0.0005" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><box size="0.04 0.04 0.1"/></geometry></visual>
  </link>
  <joint name="mast_joint" type="fixed"><parent link="base_link"/><child link="mast"/><origin xyz="0.15 0 0.05"/></joint>
  <link name="wheel_fl">
    <inertial><mass value="0.5"/><inertia ixx="0.0009" iyy="0.0016" izz="0.0009" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="package://demo_bot/meshes/wheel.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://demo_bot/meshes/wheel.dae"/></geometry></collision>
  </link>
  <link name="wheel_rl">
    <inertial><mass value="0.5"/><inertia ixx="0.0009" iyy="0.0016" izz="0.0009" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="package://demo_bot/meshes/wheel.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://demo_bot/meshes/wheel.dae"/></geometry></collision>
  </link>
  <link name="wheel_fr">
    <inertial><mass value="0.5"/><inertia ixx="0.0009" iyy="0.0016" izz="0.0009" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="package://demo_bot/meshes/wheel.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://demo_bot/meshes/wheel.dae"/></geometry></collision>
  </link>
  <link name="wheel_rr">
    <inertial><mass value="0.5"/><inertia ixx="0.0009" iyy="0.0016" izz="0.0009" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="package://demo_bot/meshes/wheel.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://demo_bot/meshes/wheel.dae"/></geometry></collision>
  </link>
  <joint name="wheel_fl_joint" type="continuous"><parent link="base_link"/><child link="wheel_fl"/><origin xyz="0.17 0.19 -0.03"/><axis xyz="0 1 0"/></joint>
  <joint name="wheel_rl_joint" type="continuous"><parent link="base_link"/><child link="wheel_rl"/><origin xyz="-0.17 0.19 -0.03"/><axis xyz="0 1 0"/></joint>
  <joint name="wheel_fr_joint" type="continuous"><parent link="base_link"/><child link="wheel_fr"/><origin xyz="0.17 -0.19 -0.03"/><axis xyz="0 -1 0"/></joint>
  <joint name="wheel_rr_joint" type="continuous"><parent link="base_link"/><child link="wheel_rr"/><origin xyz="-0.17 -0.19 -0.03"/><axis xyz="0 -1 0"/></joint>
</robot>
