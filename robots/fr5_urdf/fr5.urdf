<?xml version="1.0"?>
<!--
  FAIRINO FR5 (fairino5_v6 kinematics and inertials) with simplified primitive geometry.
  Joint origins, limits and link inertials: the manufacturer's published parameters (see
  README.md next to this file). Geometry: cylinders and boxes sized to the links, no meshes.
  Angles written 1.5708 by the manufacturer are written here as pi/2 to double precision.
-->
<robot name="fr5">

  <material name="fr5_white"><color rgba="0.92 0.92 0.94 1.0"/></material>
  <material name="fr5_grey"><color rgba="0.35 0.36 0.40 1.0"/></material>
  <material name="fr5_blue"><color rgba="0.10 0.36 0.75 1.0"/></material>

  <!-- ================================ base ================================ -->
  <link name="base_link">
    <inertial>
      <origin xyz="-0.00031896 -0.00029673 0.042463" rpy="0 0 0"/>
      <mass value="1.6185"/>
      <inertia ixx="0.0030836" ixy="1.5354e-05" ixz="-1.9315e-05"
               iyy="0.0030825" iyz="-1.7918e-05" izz="0.0045209"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.09"/></geometry>
      <material name="fr5_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.09"/></geometry>
    </collision>
  </link>

  <!-- ============================== shoulder ============================== -->
  <link name="shoulder_link">
    <inertial>
      <origin xyz="5.0029e-07 -0.0040922 0.14629" rpy="0 0 0"/>
      <mass value="4.3771"/>
      <inertia ixx="0.010731" ixy="-8.0587e-09" ixz="-3.6773e-08"
               iyy="0.010408" iyz="0.00012853" izz="0.0081793"/>
    </inertial>
    <!-- j1 housing: a cylinder around the vertical j1 axis -->
    <visual>
      <origin xyz="0 0 0.1225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.065"/></geometry>
      <material name="fr5_white"/>
    </visual>
    <!-- j2 housing: a cylinder around the j2 axis (shoulder -y) at the j2 origin -->
    <visual>
      <origin xyz="0 0 0.152" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="fr5_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.065"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.152" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>

  <!-- ============================== upper arm ============================== -->
  <!-- Link frame at j2, z = j2 axis; the tube runs along -x at the COM's z offset. -->
  <link name="upperarm_link">
    <inertial>
      <origin xyz="-0.2125 -5.7643e-09 0.1346" rpy="0 0 0"/>
      <mass value="14.458"/>
      <inertia ixx="0.028392" ixy="-1.337e-07" ixz="-3.9895e-09"
               iyy="0.4559" iyz="4.214e-08" izz="0.44974"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.08"/></geometry>
      <material name="fr5_white"/>
    </visual>
    <visual>
      <origin xyz="-0.2125 0 0.1346" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.425"/></geometry>
      <material name="fr5_white"/>
    </visual>
    <visual>
      <origin xyz="-0.425 0 0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.15"/></geometry>
      <material name="fr5_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.2125 0 0.1346" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.425"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.425 0 0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.15"/></geometry>
    </collision>
  </link>

  <!-- =============================== forearm =============================== -->
  <!-- Link frame at j3, z = j3 axis; the tube runs along -x to the wrist. -->
  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.18793 -8.4503e-07 0.0066357" rpy="0 0 0"/>
      <mass value="7.6737"/>
      <inertia ixx="0.0085096" ixy="2.1613e-06" ixz="-0.0068678"
               iyy="0.16971" iyz="3.7086e-08" izz="0.16854"/>
    </inertial>
    <visual>
      <origin xyz="-0.1975 0 0.0066" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.038" length="0.395"/></geometry>
      <material name="fr5_white"/>
    </visual>
    <collision>
      <origin xyz="-0.1975 0 0.0066" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.038" length="0.395"/></geometry>
    </collision>
  </link>

  <!-- ================================ wrists ================================ -->
  <!-- Each wrist link: a cylinder around its own joint axis carrying the next joint. -->
  <link name="wrist1_link">
    <inertial>
      <origin xyz="4.98e-07 -0.003754 0.097155" rpy="0 0 0"/>
      <mass value="1.6266"/>
      <inertia ixx="0.00216" ixy="4.888e-09" ixz="3.1528e-08"
               iyy="0.0015455" iyz="3.7678e-05" izz="0.0019902"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0625" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.125"/></geometry>
      <material name="fr5_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0625" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.125"/></geometry>
    </collision>
  </link>

  <link name="wrist2_link">
    <inertial>
      <origin xyz="-4.5588e-07 0.0038617 0.098257" rpy="0 0 0"/>
      <mass value="1.5812"/>
      <inertia ixx="0.0020612" ixy="8.7064e-09" ixz="-3.4742e-08"
               iyy="0.0014477" iyz="-2.8534e-05" izz="0.0019573"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0625" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.125"/></geometry>
      <material name="fr5_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0625" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.125"/></geometry>
    </collision>
  </link>

  <link name="wrist3_link">
    <inertial>
      <origin xyz="7.7496e-05 1.7751e-05 0.076122" rpy="0 0 0"/>
      <mass value="0.52542"/>
      <inertia ixx="0.00027721" ixy="-1.8677e-09" ixz="-1.188e-07"
               iyy="0.00027839" iyz="2.2607e-07" izz="0.00041605"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0825" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.035"/></geometry>
      <material name="fr5_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0825" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.035"/></geometry>
    </collision>
  </link>

  <!-- Mounting flange: d6 = 0.100 m along j6; no mass of its own (it is in wrist3_link). -->
  <link name="flange">
    <visual>
      <origin xyz="0 0 -0.0025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0315" length="0.005"/></geometry>
      <material name="fr5_grey"/>
    </visual>
  </link>

  <!-- ================================ joints ================================ -->
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543" upper="3.0543" velocity="3.15" effort="150"/>
  </joint>

  <joint name="j2" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upperarm_link"/>
    <origin xyz="0 0 0.152" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.6251" upper="1.4835" velocity="3.15" effort="150"/>
  </joint>

  <joint name="j3" type="revolute">
    <parent link="upperarm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8274" upper="2.8274" velocity="3.15" effort="150"/>
  </joint>

  <joint name="j4" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist1_link"/>
    <origin xyz="-0.39501 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.6251" upper="1.4835" velocity="3.2" effort="28"/>
  </joint>

  <joint name="j5" type="revolute">
    <parent link="wrist1_link"/>
    <child link="wrist2_link"/>
    <origin xyz="0 0 0.1021" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543" upper="3.0543" velocity="3.2" effort="28"/>
  </joint>

  <joint name="j6" type="revolute">
    <parent link="wrist2_link"/>
    <child link="wrist3_link"/>
    <origin xyz="0 0 0.102" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543" upper="3.0543" velocity="3.2" effort="28"/>
  </joint>

  <joint name="flange_joint" type="fixed">
    <parent link="wrist3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0.100" rpy="0 0 0"/>
  </joint>

</robot>
