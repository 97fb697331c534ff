<?xml version="1.0"?>
<!-- A 40 kg quadruped of the size of the paper's robot (Sec. 4): torso 0.8 x 0.3 x 0.15 m,
     hips at (+-0.30, +-0.15, 0) in the torso frame, legs of three revolute joints (hip
     ab/adduction about x, hip flexion about y, knee about y) with 0.30 m upper and lower
     legs; knees bend backward (knee angle < 0). Each foot is a sphere of radius 0.025 m
     centred on the origin of the fixed-joint link <leg>_foot, 0.30 m below the knee.
     Standing on flat ground with the hips 0.54 m high: hip_fe 0.539 rad, knee -1.078 rad.
     Torso colour RGBA 0.1 0.45 0.85 1. Units: m, kg, kg m^2, rad, N m, rad/s. -->
<robot name="quadruped">
  <material name="torso_blue"><color rgba="0.1 0.45 0.85 1"/></material>
  <material name="leg_grey"><color rgba="0.25 0.25 0.28 1"/></material>
  <material name="foot_black"><color rgba="0.05 0.05 0.05 1"/></material>

  <link name="torso">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="22.0"/>
      <!-- solid box 0.8 x 0.3 x 0.15 m -->
      <inertia ixx="0.20625" ixy="0" ixz="0" iyy="1.214583" iyz="0" izz="1.338333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.8 0.3 0.15"/></geometry>
      <material name="torso_blue"/>
    </visual>
  </link>

  <!-- front_left leg -->
  <link name="front_left_hip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- solid cylinder r 0.05 m, length 0.10 m along x -->
      <inertia ixx="0.001875" ixy="0" ixz="0" iyy="0.0021875" iyz="0" izz="0.0021875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.05" length="0.10"/></geometry>
      <material name="leg_grey"/>
    </visual>
  </link>
  <link name="front_left_thigh">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- solid box 0.05 x 0.05 x 0.30 m -->
      <inertia ixx="0.0115625" ixy="0" ixz="0" iyy="0.0115625" iyz="0" izz="0.000625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.30"/></geometry>
      <material name="leg_grey"/>
    </visual>
  </link>
  <link name="front_left_shank">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- solid cylinder r 0.02 m, length 0.30 m along z -->
      <inertia ixx="0.01140" ixy="0" ixz="0" iyy="0.01140" iyz="0" izz="0.0003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.30"/></geometry>
      <material name="leg_grey"/>
    </visual>
  </link>
  <link name="front_left_foot">
    <!-- massless: welded to the shank; its origin is the centre of the foot sphere -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="front_left_hip_aa" type="revolute">
    <parent link="torso"/>
    <child link="front_left_hip"/>
    <origin xyz="0.3 0.15 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="100" velocity="20"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="front_left_hip_fe" type="revolute">
    <parent link="front_left_hip"/>
    <child link="front_left_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="100" velocity="20"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="front_left_knee" type="revolute">
    <parent link="front_left_thigh"/>
    <child link="front_left_shank"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="-0.2" effort="150" velocity="20"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="front_left_foot_fixed" type="fixed">
    <parent link="front_left_shank"/>
    <child link="front_left_foot"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
  </joint>
  <transmission name="front_left_hip_aa_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="front_left_hip_aa">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="front_left_hip_aa_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="front_left_hip_fe_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="front_left_hip_fe">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="front_left_hip_fe_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="front_left_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="front_left_knee">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="front_left_knee_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>

  <!-- front_right leg -->
  <link name="front_right_hip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- solid cylinder r 0.05 m, length 0.10 m along x -->
      <inertia ixx="0.001875" ixy="0" ixz="0" iyy="0.0021875" iyz="0" izz="0.0021875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.05" length="0.10"/></geometry>
      <material name="leg_grey"/>
    </visual>
  </link>
  <link name="front_right_thigh">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- solid box 0.05 x 0.05 x 0.30 m -->
      <inertia ixx="0.0115625" ixy="0" ixz="0" iyy="0.0115625" iyz="0" izz="0.000625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.30"/></geometry>
      <material name="leg_grey"/>
    </visual>
  </link>
  <link name="front_right_shank">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- solid cylinder r 0.02 m, length 0.30 m along z -->
      <inertia ixx="0.01140" ixy="0" ixz="0" iyy="0.01140" iyz="0" izz="0.0003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.30"/></geometry>
      <material name="leg_grey"/>
    </visual>
  </link>
  <link name="front_right_foot">
    <!-- massless: welded to the shank; its origin is the centre of the foot sphere -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="front_right_hip_aa" type="revolute">
    <parent link="torso"/>
    <child link="front_right_hip"/>
    <origin xyz="0.3 -0.15 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="100" velocity="20"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="front_right_hip_fe" type="revolute">
    <parent link="front_right_hip"/>
    <child link="front_right_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="100" velocity="20"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="front_right_knee" type="revolute">
    <parent link="front_right_thigh"/>
    <child link="front_right_shank"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="-0.2" effort="150" velocity="20"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="front_right_foot_fixed" type="fixed">
    <parent link="front_right_shank"/>
    <child link="front_right_foot"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
  </joint>
  <transmission name="front_right_hip_aa_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="front_right_hip_aa">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="front_right_hip_aa_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="front_right_hip_fe_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="front_right_hip_fe">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="front_right_hip_fe_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="front_right_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="front_right_knee">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="front_right_knee_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>

  <!-- hind_left leg -->
  <link name="hind_left_hip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- solid cylinder r 0.05 m, length 0.10 m along x -->
      <inertia ixx="0.001875" ixy="0" ixz="0" iyy="0.0021875" iyz="0" izz="0.0021875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.05" length="0.10"/></geometry>
      <material name="leg_grey"/>
    </visual>
  </link>
  <link name="hind_left_thigh">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- solid box 0.05 x 0.05 x 0.30 m -->
      <inertia ixx="0.0115625" ixy="0" ixz="0" iyy="0.0115625" iyz="0" izz="0.000625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.30"/></geometry>
      <material name="leg_grey"/>
    </visual>
  </link>
  <link name="hind_left_shank">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- solid cylinder r 0.02 m, length 0.30 m along z -->
      <inertia ixx="0.01140" ixy="0" ixz="0" iyy="0.01140" iyz="0" izz="0.0003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.30"/></geometry>
      <material name="leg_grey"/>
    </visual>
  </link>
  <link name="hind_left_foot">
    <!-- massless: welded to the shank; its origin is the centre of the foot sphere -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="hind_left_hip_aa" type="revolute">
    <parent link="torso"/>
    <child link="hind_left_hip"/>
    <origin xyz="-0.3 0.15 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="100" velocity="20"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="hind_left_hip_fe" type="revolute">
    <parent link="hind_left_hip"/>
    <child link="hind_left_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="100" velocity="20"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="hind_left_knee" type="revolute">
    <parent link="hind_left_thigh"/>
    <child link="hind_left_shank"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="-0.2" effort="150" velocity="20"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="hind_left_foot_fixed" type="fixed">
    <parent link="hind_left_shank"/>
    <child link="hind_left_foot"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
  </joint>
  <transmission name="hind_left_hip_aa_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="hind_left_hip_aa">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="hind_left_hip_aa_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="hind_left_hip_fe_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="hind_left_hip_fe">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="hind_left_hip_fe_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="hind_left_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="hind_left_knee">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="hind_left_knee_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>

  <!-- hind_right leg -->
  <link name="hind_right_hip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- solid cylinder r 0.05 m, length 0.10 m along x -->
      <inertia ixx="0.001875" ixy="0" ixz="0" iyy="0.0021875" iyz="0" izz="0.0021875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.05" length="0.10"/></geometry>
      <material name="leg_grey"/>
    </visual>
  </link>
  <link name="hind_right_thigh">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- solid box 0.05 x 0.05 x 0.30 m -->
      <inertia ixx="0.0115625" ixy="0" ixz="0" iyy="0.0115625" iyz="0" izz="0.000625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.30"/></geometry>
      <material name="leg_grey"/>
    </visual>
  </link>
  <link name="hind_right_shank">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="1.5"/>
      <!-- solid cylinder r 0.02 m, length 0.30 m along z -->
      <inertia ixx="0.01140" ixy="0" ixz="0" iyy="0.01140" iyz="0" izz="0.0003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.30"/></geometry>
      <material name="leg_grey"/>
    </visual>
  </link>
  <link name="hind_right_foot">
    <!-- massless: welded to the shank; its origin is the centre of the foot sphere -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="hind_right_hip_aa" type="revolute">
    <parent link="torso"/>
    <child link="hind_right_hip"/>
    <origin xyz="-0.3 -0.15 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="100" velocity="20"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="hind_right_hip_fe" type="revolute">
    <parent link="hind_right_hip"/>
    <child link="hind_right_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="100" velocity="20"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="hind_right_knee" type="revolute">
    <parent link="hind_right_thigh"/>
    <child link="hind_right_shank"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="-0.2" effort="150" velocity="20"/>
    <dynamics damping="0.1"/>
  </joint>
  <joint name="hind_right_foot_fixed" type="fixed">
    <parent link="hind_right_shank"/>
    <child link="hind_right_foot"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
  </joint>
  <transmission name="hind_right_hip_aa_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="hind_right_hip_aa">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="hind_right_hip_aa_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="hind_right_hip_fe_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="hind_right_hip_fe">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="hind_right_hip_fe_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="hind_right_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="hind_right_knee">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="hind_right_knee_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
</robot>
