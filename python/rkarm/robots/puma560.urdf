<?xml version="1.0"?>
<!-- The Unimation PUMA 560: the kinematic and inertial parameters of B. Armstrong, O. Khatib and
     J. Burdick, "The explicit dynamic model and inertial parameters of the PUMA 560 arm", Proc. IEEE
     ICRA 1986, pp. 510-518, as tabulated by P. Corke (Robotics Toolbox, mdl_puma560akb: modified
     Denavit-Hartenberg parameters alpha_{i-1}, a_{i-1}, d_i; link masses; centres of mass and
     inertias about them in each link frame). Joint i is its link frame's z axis; the origin of joint i
     is Rx(alpha_{i-1}) Tx(a_{i-1}) Tz(d_i): xyz = (a, -d sin(alpha), d cos(alpha)), rpy = (alpha, 0, 0).
     Link 1's mass is 0 (the source gives none; only its inertia about the vertical axis, 0.35 kg m^2,
     enters the dynamics). Motor armature inertias, gear ratios and friction are not part of this
     rigid-body model, and the source gives no position limits: the joints are declared continuous.
     Gravity is along -z of the base (joint 1 is vertical). -->
<robot name="puma560">
  <link name="base_link"/>
  <link name="link1">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.35"/></inertial>
  </link>
  <joint name="joint1" type="continuous"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="link2">
    <inertial><origin xyz="0.068 0.006 -0.016" rpy="0 0 0"/><mass value="17.4"/>
      <inertia ixx="0.13" ixy="0" ixz="0" iyy="0.524" iyz="0" izz="0.539"/></inertial>
  </link>
  <joint name="joint2" type="continuous"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0.2435 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="link3">
    <inertial><origin xyz="0 -0.07 0.014" rpy="0 0 0"/><mass value="4.8"/>
      <inertia ixx="0.066" ixy="0" ixz="0" iyy="0.0125" iyz="0" izz="0.066"/></inertial>
  </link>
  <joint name="joint3" type="continuous"><parent link="link2"/><child link="link3"/>
    <origin xyz="0.4318 0 -0.0934" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="link4">
    <inertial><origin xyz="0 0 -0.019" rpy="0 0 0"/><mass value="0.82"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.0018" iyz="0" izz="0.0013"/></inertial>
  </link>
  <joint name="joint4" type="continuous"><parent link="link3"/><child link="link4"/>
    <origin xyz="-0.0203 -0.4331 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="link5">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.34"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="joint5" type="continuous"><parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="link6">
    <inertial><origin xyz="0 0 0.032" rpy="0 0 0"/><mass value="0.09"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="4e-05"/></inertial>
  </link>
  <joint name="joint6" type="continuous"><parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
</robot>
