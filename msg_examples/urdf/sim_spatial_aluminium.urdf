<?xml version="1.0"?>
<!-- sim_spatial_aluminium.yaml by snake-statics urdf (scripts/make_configs.py); do not edit -->
<robot name="snake_statics">
  <material name="snake_statics_link">
    <color rgba="0.55 0.6 0.65 1.0"/>
  </material>
  <link name="base_link"/>
  <link name="link_1">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0035" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0035" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.00228068"/>
      <inertia ixx="3.43527425e-08" ixy="0.0" ixz="0.0" iyy="3.43527425e-08" iyz="0.0" izz="1.3969165000000002e-08"/>
    </inertial>
  </link>
  <joint name="link_1_mount" type="fixed">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0.0 0.0 0.006" rpy="0 0 0"/>
  </joint>
  <link name="link_1_top"/>
  <link name="link_1_rolled"/>
  <link name="link_2_bottom"/>
  <link name="link_2">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0035" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0035" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.00228068"/>
      <inertia ixx="3.43527425e-08" ixy="0.0" ixz="0.0" iyy="3.43527425e-08" iyz="0.0" izz="1.3969165000000002e-08"/>
    </inertial>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="link_1"/>
    <child link="link_1_top"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1400.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_1_unroll" type="revolute">
    <parent link="link_1_top"/>
    <child link="link_1_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1400.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_1" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_1_roll" type="revolute">
    <parent link="link_1_rolled"/>
    <child link="link_2_bottom"/>
    <origin xyz="0.0 0.0 0.012" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1400.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_1" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_2_centre" type="fixed">
    <parent link="link_2_bottom"/>
    <child link="link_2"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
  </joint>
  <link name="link_2_top"/>
  <link name="link_2_rolled"/>
  <link name="link_3_bottom"/>
  <link name="link_3">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0035" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0035" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.00228068"/>
      <inertia ixx="3.43527425e-08" ixy="0.0" ixz="0.0" iyy="3.43527425e-08" iyz="0.0" izz="1.3969165000000002e-08"/>
    </inertial>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_2"/>
    <child link="link_2_top"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1400.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_2_unroll" type="revolute">
    <parent link="link_2_top"/>
    <child link="link_2_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1400.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_2" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_2_roll" type="revolute">
    <parent link="link_2_rolled"/>
    <child link="link_3_bottom"/>
    <origin xyz="0.0 0.0 0.012" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1400.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_2" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_3_centre" type="fixed">
    <parent link="link_3_bottom"/>
    <child link="link_3"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
  </joint>
  <link name="link_3_top"/>
  <link name="link_3_rolled"/>
  <link name="link_4_bottom"/>
  <link name="link_4">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0035" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0035" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.00228068"/>
      <inertia ixx="3.43527425e-08" ixy="0.0" ixz="0.0" iyy="3.43527425e-08" iyz="0.0" izz="1.3969165000000002e-08"/>
    </inertial>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="link_3"/>
    <child link="link_3_top"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1400.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_3_unroll" type="revolute">
    <parent link="link_3_top"/>
    <child link="link_3_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1400.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_3" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_3_roll" type="revolute">
    <parent link="link_3_rolled"/>
    <child link="link_4_bottom"/>
    <origin xyz="0.0 0.0 0.012" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1400.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_3" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_4_centre" type="fixed">
    <parent link="link_4_bottom"/>
    <child link="link_4"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
  </joint>
  <link name="link_4_top"/>
  <link name="link_4_rolled"/>
  <link name="link_5_bottom"/>
  <link name="link_5">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0035" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0035" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.00228068"/>
      <inertia ixx="3.43527425e-08" ixy="0.0" ixz="0.0" iyy="3.43527425e-08" iyz="0.0" izz="1.3969165000000002e-08"/>
    </inertial>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="link_4"/>
    <child link="link_4_top"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1400.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_4_unroll" type="revolute">
    <parent link="link_4_top"/>
    <child link="link_4_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1400.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_4" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_4_roll" type="revolute">
    <parent link="link_4_rolled"/>
    <child link="link_5_bottom"/>
    <origin xyz="0.0 0.0 0.012" rpy="0 0 0"/>
    <axis xyz="1.0 6.123233995736766e-17 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1400.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_4" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_5_centre" type="fixed">
    <parent link="link_5_bottom"/>
    <child link="link_5"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
  </joint>
  <link name="link_5_top"/>
  <link name="link_5_rolled"/>
  <link name="link_6_bottom"/>
  <link name="link_6">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0035" length="0.012"/></geometry>
      <material name="snake_statics_link"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0035" length="0.012"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.00228068"/>
      <inertia ixx="3.43527425e-08" ixy="0.0" ixz="0.0" iyy="3.43527425e-08" iyz="0.0" izz="1.3969165000000002e-08"/>
    </inertial>
  </link>
  <joint name="joint_5" type="revolute">
    <parent link="link_5"/>
    <child link="link_5_top"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1400.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="joint_5_unroll" type="revolute">
    <parent link="link_5_top"/>
    <child link="link_5_rolled"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1400.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_5" multiplier="-0.5" offset="0.0"/>
  </joint>
  <joint name="joint_5_roll" type="revolute">
    <parent link="link_5_rolled"/>
    <child link="link_6_bottom"/>
    <origin xyz="0.0 0.0 0.012" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1400.0" velocity="1.5707963267948966"/>
    <mimic joint="joint_5" multiplier="0.5" offset="0.0"/>
  </joint>
  <joint name="link_6_centre" type="fixed">
    <parent link="link_6_bottom"/>
    <child link="link_6"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
  <joint name="tip_point" type="fixed">
    <parent link="link_6"/>
    <child link="tip"/>
    <origin xyz="0.0 0.0 0.006" rpy="0 0 0"/>
  </joint>
</robot>
