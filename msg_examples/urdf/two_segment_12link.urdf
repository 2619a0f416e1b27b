<?xml version="1.0"?>
<!-- two_segment_12link.yaml by snake-statics urdf (scripts/make_configs.py); do not edit -->
<robot name="snake_statics">
  <material name="snake_statics_link">
    <color rgba="0.55 0.6 0.65 1.0"/>
  </material>
  <link name="base_link"/>
  <link name="link_1">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0038"/>
      <inertia ixx="9.90375e-08" ixy="0.0" ixz="0.0" iyy="9.90375e-08" iyz="0.0" izz="1.06875e-07"/>
    </inertial>
  </link>
  <joint name="link_1_mount" type="fixed">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0.0 0.0 0.019" rpy="0 0 0"/>
  </joint>
  <link name="link_1_top"/>
  <link name="link_1_rolled"/>
  <link name="link_2_bottom"/>
  <link name="link_2">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0038"/>
      <inertia ixx="9.90375e-08" ixy="0.0" ixz="0.0" iyy="9.90375e-08" iyz="0.0" izz="1.06875e-07"/>
    </inertial>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="link_1"/>
    <child link="link_1_top"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="6000.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_1_unroll" type="revolute">
    <parent link="link_1_top"/>
    <child link="link_1_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_1" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_1_roll" type="revolute">
    <parent link="link_1_rolled"/>
    <child link="link_2_bottom"/>
    <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_1" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_2_centre" type="fixed">
    <parent link="link_2_bottom"/>
    <child link="link_2"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
  </joint>
  <link name="link_2_top"/>
  <link name="link_2_rolled"/>
  <link name="link_3_bottom"/>
  <link name="link_3">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0038"/>
      <inertia ixx="9.90375e-08" ixy="0.0" ixz="0.0" iyy="9.90375e-08" iyz="0.0" izz="1.06875e-07"/>
    </inertial>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_2"/>
    <child link="link_2_top"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="6000.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_2_unroll" type="revolute">
    <parent link="link_2_top"/>
    <child link="link_2_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_2" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_2_roll" type="revolute">
    <parent link="link_2_rolled"/>
    <child link="link_3_bottom"/>
    <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_2" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_3_centre" type="fixed">
    <parent link="link_3_bottom"/>
    <child link="link_3"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
  </joint>
  <link name="link_3_top"/>
  <link name="link_3_rolled"/>
  <link name="link_4_bottom"/>
  <link name="link_4">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0038"/>
      <inertia ixx="9.90375e-08" ixy="0.0" ixz="0.0" iyy="9.90375e-08" iyz="0.0" izz="1.06875e-07"/>
    </inertial>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="link_3"/>
    <child link="link_3_top"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="6000.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_3_unroll" type="revolute">
    <parent link="link_3_top"/>
    <child link="link_3_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_3" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_3_roll" type="revolute">
    <parent link="link_3_rolled"/>
    <child link="link_4_bottom"/>
    <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_3" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_4_centre" type="fixed">
    <parent link="link_4_bottom"/>
    <child link="link_4"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
  </joint>
  <link name="link_4_top"/>
  <link name="link_4_rolled"/>
  <link name="link_5_bottom"/>
  <link name="link_5">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0038"/>
      <inertia ixx="9.90375e-08" ixy="0.0" ixz="0.0" iyy="9.90375e-08" iyz="0.0" izz="1.06875e-07"/>
    </inertial>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="link_4"/>
    <child link="link_4_top"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="6000.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_4_unroll" type="revolute">
    <parent link="link_4_top"/>
    <child link="link_4_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_4" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_4_roll" type="revolute">
    <parent link="link_4_rolled"/>
    <child link="link_5_bottom"/>
    <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_4" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_5_centre" type="fixed">
    <parent link="link_5_bottom"/>
    <child link="link_5"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
  </joint>
  <link name="link_5_top"/>
  <link name="link_5_rolled"/>
  <link name="link_6_bottom"/>
  <link name="link_6">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0038"/>
      <inertia ixx="9.90375e-08" ixy="0.0" ixz="0.0" iyy="9.90375e-08" iyz="0.0" izz="1.06875e-07"/>
    </inertial>
  </link>
  <joint name="joint_5" type="revolute">
    <parent link="link_5"/>
    <child link="link_5_top"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="6000.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_5_unroll" type="revolute">
    <parent link="link_5_top"/>
    <child link="link_5_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_5" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_5_roll" type="revolute">
    <parent link="link_5_rolled"/>
    <child link="link_6_bottom"/>
    <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_5" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_6_centre" type="fixed">
    <parent link="link_6_bottom"/>
    <child link="link_6"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
  </joint>
  <link name="link_6_top"/>
  <link name="link_6_rolled"/>
  <link name="link_7_bottom"/>
  <link name="link_7">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0026"/>
      <inertia ixx="6.77625e-08" ixy="0.0" ixz="0.0" iyy="6.77625e-08" iyz="0.0" izz="7.312499999999999e-08"/>
    </inertial>
  </link>
  <joint name="joint_6" type="revolute">
    <parent link="link_6"/>
    <child link="link_6_top"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="6000.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_6_unroll" type="revolute">
    <parent link="link_6_top"/>
    <child link="link_6_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_6" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_6_roll" type="revolute">
    <parent link="link_6_rolled"/>
    <child link="link_7_bottom"/>
    <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_6" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_7_centre" type="fixed">
    <parent link="link_7_bottom"/>
    <child link="link_7"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
  </joint>
  <link name="link_7_top"/>
  <link name="link_7_rolled"/>
  <link name="link_8_bottom"/>
  <link name="link_8">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0026"/>
      <inertia ixx="6.77625e-08" ixy="0.0" ixz="0.0" iyy="6.77625e-08" iyz="0.0" izz="7.312499999999999e-08"/>
    </inertial>
  </link>
  <joint name="joint_7" type="revolute">
    <parent link="link_7"/>
    <child link="link_7_top"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="6000.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_7_unroll" type="revolute">
    <parent link="link_7_top"/>
    <child link="link_7_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_7" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_7_roll" type="revolute">
    <parent link="link_7_rolled"/>
    <child link="link_8_bottom"/>
    <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_7" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_8_centre" type="fixed">
    <parent link="link_8_bottom"/>
    <child link="link_8"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
  </joint>
  <link name="link_8_top"/>
  <link name="link_8_rolled"/>
  <link name="link_9_bottom"/>
  <link name="link_9">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0026"/>
      <inertia ixx="6.77625e-08" ixy="0.0" ixz="0.0" iyy="6.77625e-08" iyz="0.0" izz="7.312499999999999e-08"/>
    </inertial>
  </link>
  <joint name="joint_8" type="revolute">
    <parent link="link_8"/>
    <child link="link_8_top"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="6000.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_8_unroll" type="revolute">
    <parent link="link_8_top"/>
    <child link="link_8_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_8" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_8_roll" type="revolute">
    <parent link="link_8_rolled"/>
    <child link="link_9_bottom"/>
    <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_8" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_9_centre" type="fixed">
    <parent link="link_9_bottom"/>
    <child link="link_9"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
  </joint>
  <link name="link_9_top"/>
  <link name="link_9_rolled"/>
  <link name="link_10_bottom"/>
  <link name="link_10">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0026"/>
      <inertia ixx="6.77625e-08" ixy="0.0" ixz="0.0" iyy="6.77625e-08" iyz="0.0" izz="7.312499999999999e-08"/>
    </inertial>
  </link>
  <joint name="joint_9" type="revolute">
    <parent link="link_9"/>
    <child link="link_9_top"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="6000.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_9_unroll" type="revolute">
    <parent link="link_9_top"/>
    <child link="link_9_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_9" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_9_roll" type="revolute">
    <parent link="link_9_rolled"/>
    <child link="link_10_bottom"/>
    <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_9" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_10_centre" type="fixed">
    <parent link="link_10_bottom"/>
    <child link="link_10"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
  </joint>
  <link name="link_10_top"/>
  <link name="link_10_rolled"/>
  <link name="link_11_bottom"/>
  <link name="link_11">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0026"/>
      <inertia ixx="6.77625e-08" ixy="0.0" ixz="0.0" iyy="6.77625e-08" iyz="0.0" izz="7.312499999999999e-08"/>
    </inertial>
  </link>
  <joint name="joint_10" type="revolute">
    <parent link="link_10"/>
    <child link="link_10_top"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="6000.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_10_unroll" type="revolute">
    <parent link="link_10_top"/>
    <child link="link_10_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_10" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_10_roll" type="revolute">
    <parent link="link_10_rolled"/>
    <child link="link_11_bottom"/>
    <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_10" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_11_centre" type="fixed">
    <parent link="link_11_bottom"/>
    <child link="link_11"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
  </joint>
  <link name="link_11_top"/>
  <link name="link_11_rolled"/>
  <link name="link_12_bottom"/>
  <link name="link_12">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0075" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0026"/>
      <inertia ixx="6.77625e-08" ixy="0.0" ixz="0.0" iyy="6.77625e-08" iyz="0.0" izz="7.312499999999999e-08"/>
    </inertial>
  </link>
  <joint name="joint_11" type="revolute">
    <parent link="link_11"/>
    <child link="link_11_top"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="6000.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_11_unroll" type="revolute">
    <parent link="link_11_top"/>
    <child link="link_11_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_11" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_11_roll" type="revolute">
    <parent link="link_11_rolled"/>
    <child link="link_12_bottom"/>
    <origin xyz="0.0 0.0 0.04" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="6000.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_11" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_12_centre" type="fixed">
    <parent link="link_12_bottom"/>
    <child link="link_12"/>
    <origin xyz="0.0 0.0 -0.014" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
  <joint name="tip_point" type="fixed">
    <parent link="link_12"/>
    <child link="tip"/>
    <origin xyz="0.0 0.0 0.011" rpy="0 0 0"/>
  </joint>
</robot>
