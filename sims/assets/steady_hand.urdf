<?xml version="1.0"?>
<robot name="steady_hand">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <visual><origin xyz="0 0 0.01" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0.01" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.02"/></geometry></collision>
  </link>
  <joint name="stage_x" type="prismatic">
    <parent link="base"/>
    <child link="stage_x_carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.05" upper="0.05" velocity="0.05" effort="200"/>
  </joint>
  <link name="stage_x_carriage">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="stage_y" type="prismatic">
    <parent link="stage_x_carriage"/>
    <child link="stage_y_carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.05" upper="0.05" velocity="0.05" effort="200"/>
  </joint>
  <link name="stage_y_carriage">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="stage_z" type="prismatic">
    <parent link="stage_y_carriage"/>
    <child link="stage_z_carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.05" upper="0.05" velocity="0.05" effort="200"/>
  </joint>
  <link name="stage_z_carriage">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="column" type="fixed">
    <parent link="stage_z_carriage"/>
    <child link="column"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
  </joint>
  <link name="column">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="roll" type="revolute">
    <parent link="column"/>
    <child link="roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" velocity="1" effort="20"/>
  </joint>
  <link name="roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="tilt" type="revolute">
    <parent link="roll_link"/>
    <child link="tilt_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" velocity="1" effort="20"/>
  </joint>
  <link name="tilt_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="handle_sensor_joint" type="fixed">
    <parent link="tilt_link"/>
    <child link="handle"/>
    <origin xyz="0 0 0" rpy="3.14159265359 0 0"/>
  </joint>
  <link name="handle">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="2.71166666667e-05" ixy="0" ixz="0" iyy="2.71166666667e-05" iyz="0" izz="9e-07"/>
    </inertial>
    <visual><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.006" length="0.08"/></geometry></visual>
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.006" length="0.08"/></geometry></collision>
  </link>
  <joint name="shaft_joint" type="fixed">
    <parent link="handle"/>
    <child link="shaft"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
  </joint>
  <link name="shaft">
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="7.5050625e-08" ixy="0" ixz="0" iyy="7.5050625e-08" iyz="0" izz="1.0125e-10"/>
    </inertial>
    <visual><origin xyz="0 0 0.015" rpy="0 0 0"/><geometry><cylinder radius="0.00045" length="0.03"/></geometry></visual>
    <collision><origin xyz="0 0 0.01455" rpy="0 0 0"/><geometry><cylinder radius="0.00045" length="0.0291"/></geometry></collision>
  </link>
  <joint name="tip_sensor_joint" type="fixed">
    <parent link="shaft"/>
    <child link="tool_tip"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
  </joint>
  <link name="tool_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="8.1e-12" ixy="0" ixz="0" iyy="8.1e-12" iyz="0" izz="8.1e-12"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.00045"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.00045"/></geometry></collision>
  </link>
</robot>
