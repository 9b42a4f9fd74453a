<?xml version="1.0"?>
<!--
  KUKA KR 210 R2700 extra on a 4 m linear track (axes A1..A6, E1), written by hand
  for the digital twin. Every number and its source is listed in README.md.
  Link frames: at the zero pose (all joint values 0) every robot link frame is
  aligned with the robot base (x forward along the stretched arm, z up).
  Angles in rad, lengths in m, masses in kg, inertias in kg m^2 about the CoM.
  Inertials are uniform solid boxes or cylinders of each link's rough envelope.
-->
<robot name="kr210_r2700_extra">

  <!-- The cell floor; the track is bolted to it. -->
  <link name="world"/>

  <joint name="track_fixed" type="fixed">
    <parent link="world"/>
    <child link="track"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- Rail beam, fixed to the floor: no inertial (it never moves). -->
  <link name="track">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="assets/track.stl"/></geometry>
    </visual>
  </link>

  <!-- E1: carriage along world x; model 0..4 m is KUKA's -4000..0 mm. -->
  <joint name="E1" type="prismatic">
    <parent link="track"/>
    <child link="carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="4" velocity="1.96" effort="12000"/>
    <dynamics damping="800" friction="0"/>
  </joint>

  <!-- Carriage plate 1.0 x 1.0 x 0.22 m (box), top face 0.52 m above the floor. -->
  <link name="carriage">
    <inertial>
      <origin xyz="0 0 0.41" rpy="0 0 0"/>
      <mass value="300"/>
      <inertia ixx="26.21" ixy="0" ixz="0" iyy="26.21" iyz="0" izz="50"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="assets/carriage.stl"/></geometry>
    </visual>
  </link>

  <!-- The robot faces world +y: base x = world y. -->
  <joint name="base_fixed" type="fixed">
    <parent link="carriage"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.52" rpy="0 0 1.57079632679"/>
  </joint>

  <!-- Base frame: box 0.8 x 0.8 x 0.28 m. -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <mass value="226"/>
      <inertia ixx="13.53" ixy="0" ixz="0" iyy="13.53" iyz="0" izz="24.11"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="assets/base_link.stl"/></geometry>
    </visual>
  </link>

  <!-- A1: positive = clockwise seen from above (about -z). -->
  <joint name="A1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.228859116" upper="3.228859116" velocity="2.14675498" effort="7290"/>
    <dynamics damping="400" friction="0"/>
  </joint>

  <!-- Rotating column: box 0.83 x 0.76 x 0.62 m. -->
  <link name="link_1">
    <inertial>
      <origin xyz="0.035 0 0.59" rpy="0 0 0"/>
      <mass value="363"/>
      <inertia ixx="29.10" ixy="0" ixz="0" iyy="32.47" iyz="0" izz="38.31"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="assets/link_1.stl"/></geometry>
    </visual>
  </link>

  <!-- A2: axis through base (0.35, 0, 0.675); positive lowers the arm. -->
  <joint name="A2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.35 0 0.675" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.443460953" upper="-0.0872664626" velocity="2.00712864" effort="8910"/>
    <dynamics damping="400" friction="0"/>
  </joint>

  <!-- Link arm: box 1.59 x 0.40 x 0.44 m along the 1.15 m A2-A3 distance. -->
  <link name="link_2">
    <inertial>
      <origin xyz="0.575 0 0" rpy="0 0 0"/>
      <mass value="232"/>
      <inertia ixx="6.836" ixy="0" ixz="0" iyy="52.62" iyz="0" izz="51.97"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="assets/link_2.stl"/></geometry>
    </visual>
  </link>

  <!-- A3: 1.15 m from A2; at A3 = 0 the forearm continues the upper arm. -->
  <joint name="A3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="1.15 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395102" upper="2.705260341" velocity="1.954768762" effort="6989"/>
    <dynamics damping="250" friction="0"/>
  </joint>

  <!-- Arm with the A4..A6 motors: box 1.05 x 0.44 x 0.45 m. -->
  <link name="link_3">
    <inertial>
      <origin xyz="-0.025 0 -0.025" rpy="0 0 0"/>
      <mass value="190"/>
      <inertia ixx="6.272" ixy="0" ixz="0" iyy="20.66" iyz="0" izz="20.52"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="assets/link_3.stl"/></geometry>
    </visual>
  </link>

  <!-- A4: forearm roll, 41 mm below A3, axis along the forearm (about -x). -->
  <joint name="A4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.5 0 -0.041" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.108652382" upper="6.108652382" velocity="3.124139361" effort="2274"/>
    <dynamics damping="20" friction="0"/>
  </joint>

  <!-- Wrist housing: cylinder r 0.15 m, length 0.8 m along x. -->
  <link name="link_4">
    <inertial>
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <mass value="42"/>
      <inertia ixx="0.4725" ixy="0" ixz="0" iyy="2.476" iyz="0" izz="2.476"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="assets/link_4.stl"/></geometry>
    </visual>
  </link>

  <!-- A5: wrist bend at the wrist centre, 1.2 m from A3 along the forearm. -->
  <joint name="A5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.7 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.181661565" upper="2.181661565" velocity="3.001966313" effort="1398"/>
    <dynamics damping="15" friction="0"/>
  </joint>

  <!-- Wrist link 5: box 0.26 x 0.20 x 0.22 m. -->
  <link name="link_5">
    <inertial>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <mass value="17"/>
      <inertia ixx="0.1252" ixy="0" ixz="0" iyy="0.1643" iyz="0" izz="0.1524"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="assets/link_5.stl"/></geometry>
    </visual>
  </link>

  <!-- A6: flange roll (about -x). -->
  <joint name="A6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.108652382" upper="6.108652382" velocity="3.822271062" effort="782"/>
    <dynamics damping="5" friction="0"/>
  </joint>

  <!-- Flange disc: cylinder r 0.10 m, length 0.065 m along x. -->
  <link name="link_6">
    <inertial>
      <origin xyz="0.0325 0 0" rpy="0 0 0"/>
      <mass value="6.6"/>
      <inertia ixx="0.033" ixy="0" ixz="0" iyy="0.01882" iyz="0" izz="0.01882"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="assets/link_6.stl"/></geometry>
    </visual>
  </link>

  <!-- Flange frame (= DH frame 6): z along the flange normal (link x), 0.215 m
       from the wrist centre; columns of its rotation in link_6 axes:
       x = (0,0,1), y = (0,-1,0), z = (1,0,0). -->
  <joint name="flange_fixed" type="fixed">
    <parent link="link_6"/>
    <child link="flange"/>
    <origin xyz="0.065 0 0" rpy="3.14159265359 -1.57079632679 0"/>
  </joint>

  <!-- Massless tool-mounting frame. -->
  <link name="flange"/>

</robot>
