<?xml version="1.0"?>
<!--
  Huang, Yokoi, Kajita et al. (IEEE T-RA 2001), Table I biped, 12 DOF.
  Frames: x forward, y left, z up (REP 103). Units SI, radians.

  From Table I: trunk 43 kg, l_tr 0.50 m, I_y 1.69; thighs 10 kg, l_th 0.30 m, I_y 0.02;
  shins 5.7 kg, l_sh 0.30 m, I_y 0.08; feet 3.3 kg, l_an 0.10, l_ab 0.10, l_af 0.13 m, I_y 0.01.

  Choices the table leaves open (see docs/robot.md for the reasoning):
  * trunk frame origin = midpoint of the two hip-joint centres; trunk mass centre l_tr/2 = 0.25 m
    above it (ERRATA: the paper's hip height H_h is the height of this point);
  * hip spacing 0.18 m (hips at y = +-0.09): a human-like pelvis width for a 0.5 m wide trunk;
  * I_x, I_z of each link: from a uniform box of the link's size, then adjusted so the tensor
    stays physical (triangle inequality) with the table's I_y unchanged;
  * hip yaw, roll, pitch axes meet in the hip centre; ankle pitch and roll axes meet in the
    ankle centre (analytic IK). The two frames between them per leg (hip_yaw_link,
    hip_roll_link) and the one at the ankle (ankle_pitch_link) are light: 0.05 kg each,
    1e-5 kg m^2, so the robot weighs 81.3 kg in all;
  * sole 0.23 m x 0.12 m (heel l_ab 0.10 behind, toe l_af 0.13 ahead of the ankle), l_an 0.10 m
    below it; ground contact = four collision spheres of radius 0.02 m, one at each sole corner,
    whose lowest points lie in the sole plane;
  * joint limits wide enough for the paper's gaits (q_b down to -1.0 rad needs ankle pitch past
    1 rad; the Fig. 7 swing apex H_ao = 0.23 m needs 1.41 rad of ankle pitch, so +-1.7), efforts sized above the torques the paper's Figs. 7-9 report, velocity 12 rad/s.
-->
<robot name="huang2001_biped">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="blue"><color rgba="0.2 0.35 0.8 1"/></material>
  <material name="red"><color rgba="0.8 0.25 0.2 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.15 1"/></material>
  <!-- trunk: Table I m0 43 kg, I_y 1.69; I_x 1.50, I_z 0.50 from a 0.20 x 0.30 x 0.50 m box, scaled -->
  <link name="trunk">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="43.0"/>
      <inertia ixx="1.5" ixy="0" ixz="0" iyy="1.69" iyz="0" izz="0.5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry><box size="0.20 0.30 0.50"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <!-- left leg -->
  <link name="l_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="l_hip_yaw" type="revolute">
    <parent link="trunk"/>
    <child link="l_hip_yaw_link"/>
    <origin xyz="0 0.09 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="150" velocity="12"/>
  </joint>
  <link name="l_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="l_hip_roll" type="revolute">
    <parent link="l_hip_yaw_link"/>
    <child link="l_hip_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="300" velocity="12"/>
  </joint>
  <!-- thigh: Table I 10 kg, l_th 0.30 m, I_y 0.02; I_x 0.02, I_z 0.01 -->
  <link name="l_thigh">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.30"/></geometry>
      <material name="blue"/>
    </visual>
  </link>
  <joint name="l_hip_pitch" type="revolute">
    <parent link="l_hip_roll_link"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="1.0" effort="400" velocity="12"/>
  </joint>
  <!-- shin: Table I 5.7 kg, l_sh 0.30 m, I_y 0.08; I_x 0.08, I_z 0.01 -->
  <link name="l_shin">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="5.7"/>
      <inertia ixx="0.08" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.30"/></geometry>
      <material name="blue"/>
    </visual>
  </link>
  <joint name="l_knee" type="revolute">
    <parent link="l_thigh"/>
    <child link="l_shin"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.6" effort="400" velocity="12"/>
  </joint>
  <link name="l_ankle_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="l_ankle_pitch" type="revolute">
    <parent link="l_shin"/>
    <child link="l_ankle_pitch_link"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.7" upper="1.7" effort="400" velocity="12"/>
  </joint>
  <!-- foot: Table I 3.3 kg, I_y 0.01; I_x 0.005, I_z 0.012; sole 0.23 x 0.12 m at z = -l_an -->
  <link name="l_foot">
    <inertial>
      <origin xyz="0.015 0 -0.07" rpy="0 0 0"/>
      <mass value="3.3"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.012"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 -0.08" rpy="0 0 0"/>
      <geometry><box size="0.23 0.12 0.04"/></geometry>
      <material name="blue"/>
    </visual>
    <collision name="l_sole_toe_left">
      <origin xyz="0.13 0.06 -0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
    <collision name="l_sole_toe_right">
      <origin xyz="0.13 -0.06 -0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
    <collision name="l_sole_heel_left">
      <origin xyz="-0.1 0.06 -0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
    <collision name="l_sole_heel_right">
      <origin xyz="-0.1 -0.06 -0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="l_ankle_roll" type="revolute">
    <parent link="l_ankle_pitch_link"/>
    <child link="l_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="300" velocity="12"/>
  </joint>
  <!-- right leg -->
  <link name="r_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="r_hip_yaw" type="revolute">
    <parent link="trunk"/>
    <child link="r_hip_yaw_link"/>
    <origin xyz="0 -0.09 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="150" velocity="12"/>
  </joint>
  <link name="r_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="r_hip_roll" type="revolute">
    <parent link="r_hip_yaw_link"/>
    <child link="r_hip_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="300" velocity="12"/>
  </joint>
  <!-- thigh: Table I 10 kg, l_th 0.30 m, I_y 0.02; I_x 0.02, I_z 0.01 -->
  <link name="r_thigh">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.30"/></geometry>
      <material name="red"/>
    </visual>
  </link>
  <joint name="r_hip_pitch" type="revolute">
    <parent link="r_hip_roll_link"/>
    <child link="r_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="1.0" effort="400" velocity="12"/>
  </joint>
  <!-- shin: Table I 5.7 kg, l_sh 0.30 m, I_y 0.08; I_x 0.08, I_z 0.01 -->
  <link name="r_shin">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="5.7"/>
      <inertia ixx="0.08" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.30"/></geometry>
      <material name="red"/>
    </visual>
  </link>
  <joint name="r_knee" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shin"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.6" effort="400" velocity="12"/>
  </joint>
  <link name="r_ankle_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="r_ankle_pitch" type="revolute">
    <parent link="r_shin"/>
    <child link="r_ankle_pitch_link"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.7" upper="1.7" effort="400" velocity="12"/>
  </joint>
  <!-- foot: Table I 3.3 kg, I_y 0.01; I_x 0.005, I_z 0.012; sole 0.23 x 0.12 m at z = -l_an -->
  <link name="r_foot">
    <inertial>
      <origin xyz="0.015 0 -0.07" rpy="0 0 0"/>
      <mass value="3.3"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.012"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 -0.08" rpy="0 0 0"/>
      <geometry><box size="0.23 0.12 0.04"/></geometry>
      <material name="red"/>
    </visual>
    <collision name="r_sole_toe_left">
      <origin xyz="0.13 0.06 -0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
    <collision name="r_sole_toe_right">
      <origin xyz="0.13 -0.06 -0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
    <collision name="r_sole_heel_left">
      <origin xyz="-0.1 0.06 -0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
    <collision name="r_sole_heel_right">
      <origin xyz="-0.1 -0.06 -0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="r_ankle_roll" type="revolute">
    <parent link="r_ankle_pitch_link"/>
    <child link="r_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="300" velocity="12"/>
  </joint>
</robot>
