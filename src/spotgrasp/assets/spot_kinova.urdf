<?xml version="1.0"?>
<!-- Spot (as a planar black-box base) carrying a Kinova Gen3 7-DoF arm, a parallel gripper and
     the wrist vision module. Written by the spotgrasp developers from shared/FACTS.md numbers;
     no vendor files copied. Units: m, rad, kg. -->
<robot name="spot_kinova">
  <material name="spot_yellow"><color rgba="0.95 0.78 0.1 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="grey"><color rgba="0.6 0.62 0.65 1"/></material>
  <material name="pad"><color rgba="0.05 0.05 0.05 1"/></material>
  <material name="lens"><color rgba="0.1 0.1 0.4 1"/></material>
  <!-- Virtual planar joints: Spot is driven as an SE(2) black box (docs/robot.md). -->
  <link name="odom">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <link name="base_x_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="base_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="base_x" type="prismatic">
    <parent link="odom"/>
    <child link="base_x_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1000" upper="1000" effort="5000" velocity="1.6"/>
  </joint>
  <joint name="base_y" type="prismatic">
    <parent link="base_x_link"/>
    <child link="base_y_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1000" upper="1000" effort="5000" velocity="1.6"/>
  </joint>
  <joint name="base_yaw" type="continuous">
    <parent link="base_y_link"/>
    <child link="base_yaw_link"/>
    <origin xyz="0 0 0.46" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="5000" velocity="3.0"/>
  </joint>
  <!-- Virtual sway joints: the gait's heave, pitch and roll of the body while walking,
       driven kinematically (sim/gait.py). Order yaw, heave, pitch, roll: the body's
       orientation is Rz(yaw) Ry(pitch) Rx(roll), URDF's fixed-axis rpy. -->
  <link name="base_yaw_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="base_heave_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="base_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="base_heave" type="prismatic">
    <parent link="base_yaw_link"/>
    <child link="base_heave_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.1" effort="5000" velocity="1.0"/>
  </joint>
  <joint name="base_pitch" type="revolute">
    <parent link="base_heave_link"/>
    <child link="base_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3" upper="0.3" effort="5000" velocity="1.0"/>
  </joint>
  <joint name="base_roll" type="revolute">
    <parent link="base_pitch_link"/>
    <child link="body"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.3" upper="0.3" effort="5000" velocity="1.0"/>
  </joint>
  <link name="body">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="32.5"/>
      <inertia ixx="0.296901" ixy="0" ixz="0" iyy="2.25909" iyz="0" izz="2.32835"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.89 0.26 0.205"/></geometry>
      <material name="spot_yellow"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.89 0.26 0.205"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.171693 0.165 -0.098217" rpy="0 -2.23173 0"/>
      <geometry><capsule radius="0.045" length="0.32"/></geometry>
      <material name="spot_yellow"/>
    </visual>
    <collision>
      <origin xyz="0.171693 0.165 -0.098217" rpy="0 -2.23173 0"/>
      <geometry><capsule radius="0.045" length="0.32"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.171693 0.165 -0.310217" rpy="0 2.30408 0"/>
      <geometry><capsule radius="0.03" length="0.34"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.171693 0.165 -0.310217" rpy="0 2.30408 0"/>
      <geometry><capsule radius="0.03" length="0.34"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.298 0.165 -0.424" rpy="0 0 0"/>
      <geometry><sphere radius="0.036"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.298 0.165 -0.424" rpy="0 0 0"/>
      <geometry><sphere radius="0.036"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.171693 -0.165 -0.098217" rpy="0 -2.23173 0"/>
      <geometry><capsule radius="0.045" length="0.32"/></geometry>
      <material name="spot_yellow"/>
    </visual>
    <collision>
      <origin xyz="0.171693 -0.165 -0.098217" rpy="0 -2.23173 0"/>
      <geometry><capsule radius="0.045" length="0.32"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.171693 -0.165 -0.310217" rpy="0 2.30408 0"/>
      <geometry><capsule radius="0.03" length="0.34"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.171693 -0.165 -0.310217" rpy="0 2.30408 0"/>
      <geometry><capsule radius="0.03" length="0.34"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.298 -0.165 -0.424" rpy="0 0 0"/>
      <geometry><sphere radius="0.036"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.298 -0.165 -0.424" rpy="0 0 0"/>
      <geometry><sphere radius="0.036"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.424307 0.165 -0.098217" rpy="0 -2.23173 0"/>
      <geometry><capsule radius="0.045" length="0.32"/></geometry>
      <material name="spot_yellow"/>
    </visual>
    <collision>
      <origin xyz="-0.424307 0.165 -0.098217" rpy="0 -2.23173 0"/>
      <geometry><capsule radius="0.045" length="0.32"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.424307 0.165 -0.310217" rpy="0 2.30408 0"/>
      <geometry><capsule radius="0.03" length="0.34"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.424307 0.165 -0.310217" rpy="0 2.30408 0"/>
      <geometry><capsule radius="0.03" length="0.34"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.298 0.165 -0.424" rpy="0 0 0"/>
      <geometry><sphere radius="0.036"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.298 0.165 -0.424" rpy="0 0 0"/>
      <geometry><sphere radius="0.036"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.424307 -0.165 -0.098217" rpy="0 -2.23173 0"/>
      <geometry><capsule radius="0.045" length="0.32"/></geometry>
      <material name="spot_yellow"/>
    </visual>
    <collision>
      <origin xyz="-0.424307 -0.165 -0.098217" rpy="0 -2.23173 0"/>
      <geometry><capsule radius="0.045" length="0.32"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.424307 -0.165 -0.310217" rpy="0 2.30408 0"/>
      <geometry><capsule radius="0.03" length="0.34"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.424307 -0.165 -0.310217" rpy="0 2.30408 0"/>
      <geometry><capsule radius="0.03" length="0.34"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.298 -0.165 -0.424" rpy="0 0 0"/>
      <geometry><sphere radius="0.036"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.298 -0.165 -0.424" rpy="0 0 0"/>
      <geometry><sphere radius="0.036"/></geometry>
    </collision>
  </link>
  <link name="frontleft_depth_optical">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="frontleft_depth_mount" type="fixed">
    <parent link="body"/>
    <child link="frontleft_depth_optical"/>
    <origin xyz="0.416 0.039 0.024" rpy="-3.14159 1.21421 2.55833"/>
  </joint>
  <link name="frontleft_gray_optical">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="frontleft_gray_mount" type="fixed">
    <parent link="frontleft_depth_optical"/>
    <child link="frontleft_gray_optical"/>
    <origin xyz="0.077 0 0" rpy="0 0 0"/>
  </joint>
  <link name="frontright_depth_optical">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="frontright_depth_mount" type="fixed">
    <parent link="body"/>
    <child link="frontright_depth_optical"/>
    <origin xyz="0.417 -0.036 0.025" rpy="3.14159 1.19842 -2.55865"/>
  </joint>
  <link name="frontright_gray_optical">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="frontright_gray_mount" type="fixed">
    <parent link="frontright_depth_optical"/>
    <child link="frontright_gray_optical"/>
    <origin xyz="0.077 0 0" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.078" rpy="0 0 0"/>
      <mass value="1.697"/>
      <inertia ixx="0.00450214" ixy="0" ixz="0" iyy="0.00450214" iyz="0" izz="0.00212125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.078" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.156"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.078" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.156"/></geometry>
    </collision>
  </link>
  <joint name="arm_mount" type="fixed">
    <parent link="body"/>
    <child link="base_link"/>
    <origin xyz="0.25 0 0.1025" rpy="0 0 0"/>
  </joint>
  <joint name="joint_1" type="continuous">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.15643" rpy="3.14159 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0.0026875 -0.06419" rpy="0 0 0"/>
      <mass value="1.3773"/>
      <inertia ixx="0.00275578" ixy="0" ixz="0" iyy="0.00275578" iyz="0" izz="0.00172163"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0026875 -0.06419" rpy="-3.09975 0 0"/>
      <geometry><cylinder radius="0.05" length="0.128492"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0.0026875 -0.06419" rpy="-3.09975 0 0"/>
      <geometry><cylinder radius="0.05" length="0.128492"/></geometry>
    </collision>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="shoulder_link"/>
    <child link="half_arm_1_link"/>
    <origin xyz="0 0.005375 -0.12838" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.41" upper="2.41" effort="39" velocity="1.3963"/>
  </joint>
  <link name="half_arm_1_link">
    <inertial>
      <origin xyz="0 -0.10519 -0.0031875" rpy="0 0 0"/>
      <mass value="1.1636"/>
      <inertia ixx="0.00502291" ixy="0" ixz="0" iyy="0.00502291" iyz="0" izz="0.0014545"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.10519 -0.0031875" rpy="1.60109 0 0"/>
      <geometry><cylinder radius="0.05" length="0.210477"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.10519 -0.0031875" rpy="1.60109 0 0"/>
      <geometry><cylinder radius="0.05" length="0.210477"/></geometry>
    </collision>
  </link>
  <joint name="joint_3" type="continuous">
    <parent link="half_arm_1_link"/>
    <child link="half_arm_2_link"/>
    <origin xyz="0 -0.21038 -0.006375" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
  </joint>
  <link name="half_arm_2_link">
    <inertial>
      <origin xyz="0 0.0031875 -0.10519" rpy="0 0 0"/>
      <mass value="1.1636"/>
      <inertia ixx="0.00502291" ixy="0" ixz="0" iyy="0.00502291" iyz="0" izz="0.0014545"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0031875 -0.10519" rpy="-3.1113 0 0"/>
      <geometry><cylinder radius="0.05" length="0.210477"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0.0031875 -0.10519" rpy="-3.1113 0 0"/>
      <geometry><cylinder radius="0.05" length="0.210477"/></geometry>
    </collision>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="half_arm_2_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 0.006375 -0.21038" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.66" upper="2.66" effort="39" velocity="1.3963"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="0 -0.104215 -0.0031875" rpy="0 0 0"/>
      <mass value="0.9302"/>
      <inertia ixx="0.00384163" ixy="0" ixz="0" iyy="0.00384163" iyz="0" izz="0.000941827"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.104215 -0.0031875" rpy="1.60137 0 0"/>
      <geometry><cylinder radius="0.045" length="0.208527"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.104215 -0.0031875" rpy="1.60137 0 0"/>
      <geometry><cylinder radius="0.045" length="0.208527"/></geometry>
    </collision>
  </link>
  <joint name="joint_5" type="continuous">
    <parent link="forearm_link"/>
    <child link="spherical_wrist_1_link"/>
    <origin xyz="0 -0.20843 -0.006375" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
  </joint>
  <link name="spherical_wrist_1_link">
    <inertial>
      <origin xyz="0 8.7525e-05 -0.052965" rpy="0 0 0"/>
      <mass value="0.6781"/>
      <inertia ixx="0.000905331" ixy="0" ixz="0" iyy="0.000905331" iyz="0" izz="0.00054248"/>
    </inertial>
    <visual>
      <origin xyz="0 8.7525e-05 -0.052965" rpy="-3.13994 0 0"/>
      <geometry><cylinder radius="0.04" length="0.10593"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 8.7525e-05 -0.052965" rpy="-3.13994 0 0"/>
      <geometry><cylinder radius="0.04" length="0.10593"/></geometry>
    </collision>
  </link>
  <joint name="joint_6" type="revolute">
    <parent link="spherical_wrist_1_link"/>
    <child link="spherical_wrist_2_link"/>
    <origin xyz="0 0.00017505 -0.10593" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.23" upper="2.23" effort="9" velocity="1.2218"/>
  </joint>
  <link name="spherical_wrist_2_link">
    <inertial>
      <origin xyz="0 -0.052965 -8.7525e-05" rpy="0 0 0"/>
      <mass value="0.6781"/>
      <inertia ixx="0.000905331" ixy="0" ixz="0" iyy="0.000905331" iyz="0" izz="0.00054248"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.052965 -8.7525e-05" rpy="1.57245 0 0"/>
      <geometry><cylinder radius="0.04" length="0.10593"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.052965 -8.7525e-05" rpy="1.57245 0 0"/>
      <geometry><cylinder radius="0.04" length="0.10593"/></geometry>
    </collision>
  </link>
  <joint name="joint_7" type="continuous">
    <parent link="spherical_wrist_2_link"/>
    <child link="bracelet_link"/>
    <origin xyz="0 -0.10593 -0.00017505" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
  </joint>
  <link name="bracelet_link">
    <inertial>
      <origin xyz="0 0 -0.0307625" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000357722" ixy="0" ixz="0" iyy="0.000357722" iyz="0" izz="0.0004"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0307625" rpy="-3.14159 0 0"/>
      <geometry><cylinder radius="0.04" length="0.061525"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0307625" rpy="-3.14159 0 0"/>
      <geometry><cylinder radius="0.04" length="0.061525"/></geometry>
    </collision>
  </link>
  <link name="end_effector_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.012 0.058 -0.018" rpy="0 0 0"/>
      <geometry><box size="0.075 0.035 0.03"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.012 0.058 -0.018" rpy="0 0 0"/>
      <geometry><box size="0.075 0.035 0.03"/></geometry>
    </collision>
  </link>
  <joint name="end_effector" type="fixed">
    <parent link="bracelet_link"/>
    <child link="end_effector_link"/>
    <origin xyz="0 0 -0.061525" rpy="3.14159 0 0"/>
  </joint>
  <link name="camera_color_frame">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="camera_color_mount" type="fixed">
    <parent link="end_effector_link"/>
    <child link="camera_color_frame"/>
    <origin xyz="0 0.05639 -0.00305" rpy="0 0 3.14159"/>
  </joint>
  <link name="camera_depth_frame">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="camera_depth_mount" type="fixed">
    <parent link="end_effector_link"/>
    <child link="camera_depth_frame"/>
    <origin xyz="0.0275 0.066 -0.00305" rpy="0 0 3.14159"/>
  </joint>
  <link name="gripper_base_link">
    <inertial>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000433333" ixy="0" ixz="0" iyy="0.000866667" iyz="0" izz="0.000646667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.02"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><box size="0.09 0.04 0.07"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><box size="0.09 0.04 0.07"/></geometry>
    </collision>
  </link>
  <joint name="gripper_mount" type="fixed">
    <parent link="end_effector_link"/>
    <child link="gripper_base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_finger_link">
    <inertial>
      <origin xyz="0.005 0 0.0325" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="2.3545e-05" ixy="0" ixz="0" iyy="2.1625e-05" iyz="0" izz="2.92e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.005 0 0.0325" rpy="0 0 0"/>
      <geometry><box size="0.01 0.022 0.065"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0.005 0 0.0325" rpy="0 0 0"/>
      <geometry><box size="0.01 0.022 0.065"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.5"/>
      <spinning_friction value="0.02"/>
    </contact>
  </link>
  <joint name="left_finger_joint" type="prismatic">
    <parent link="gripper_base_link"/>
    <child link="left_finger_link"/>
    <origin xyz="0 0 0.09" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.0425" effort="117.5" velocity="0.075"/>
  </joint>
  <link name="right_finger_link">
    <inertial>
      <origin xyz="-0.005 0 0.0325" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="2.3545e-05" ixy="0" ixz="0" iyy="2.1625e-05" iyz="0" izz="2.92e-06"/>
    </inertial>
    <visual>
      <origin xyz="-0.005 0 0.0325" rpy="0 0 0"/>
      <geometry><box size="0.01 0.022 0.065"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="-0.005 0 0.0325" rpy="0 0 0"/>
      <geometry><box size="0.01 0.022 0.065"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.5"/>
      <spinning_friction value="0.02"/>
    </contact>
  </link>
  <joint name="right_finger_joint" type="prismatic">
    <parent link="gripper_base_link"/>
    <child link="right_finger_link"/>
    <origin xyz="0 0 0.09" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.0425" effort="117.5" velocity="0.075"/>
  </joint>
  <link name="tool_frame">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="gripper_base_link"/>
    <child link="tool_frame"/>
    <origin xyz="0 0 0.14" rpy="0 0 0"/>
  </joint>
</robot>
