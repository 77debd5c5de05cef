<?xml version="1.0"?>
<!-- The RoboFly rig for ros2_control (docs/real-rig.md): two wings of three revolute joints
     each (stroke, deviation, rotation, in that order from the body), and the 6-axis F/T
     sensor between the rig frame and the wing gearbox. Lengths in m, angles in rad (the
     joint units of the whole ros2_control side; the hardware interface maps them to stepper
     microsteps and servo pulses through the motor map). Geometry as config/rig/robofly.toml:
     stroke axes parallel, 0.11 m apart, stroke plane horizontal, sensor origin 0.35 m above
     the joints with its axes yawed 30°. Limits as the seed's rig (§9.3): |stroke| ≤ 90°,
     |deviation| ≤ 30°, rotation in [0°, 180°]. Joint names are robofly's (JOINT_NAMES). -->
<robot name="robofly">
  <link name="base_link"/>
  <!-- The rig frame: x forward, y right, z down (robofly's rig frame, FRD). -->
  <link name="rig"/>
  <joint name="base_to_rig" type="fixed">
    <parent link="base_link"/>
    <child link="rig"/>
    <origin xyz="0 0 0" rpy="3.14159265358979 0 0"/>
  </joint>
  <!-- The F/T sensor frame: the frame of every WrenchStamped (header.frame_id). -->
  <link name="ft_sensor"/>
  <joint name="rig_to_ft_sensor" type="fixed">
    <parent link="rig"/>
    <child link="ft_sensor"/>
    <origin xyz="0 0 -0.35" rpy="0 0 0.523598775598299"/>
  </joint>
  <link name="stroke_plane"/>
  <joint name="rig_to_stroke_plane" type="fixed">
    <parent link="rig"/>
    <child link="stroke_plane"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- Left wing (y < 0). -->
  <link name="left_stroke_link"/>
  <link name="left_deviation_link"/>
  <link name="left_wing"/>
  <joint name="left_stroke" type="revolute">
    <parent link="stroke_plane"/>
    <child link="left_stroke_link"/>
    <origin xyz="0 -0.055 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267949" upper="1.5707963267949" effort="1.9" velocity="6.0"/>
  </joint>
  <joint name="left_deviation" type="revolute">
    <parent link="left_stroke_link"/>
    <child link="left_deviation_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.523598775598299" upper="0.523598775598299" effort="1.0" velocity="6.0"/>
  </joint>
  <joint name="left_rotation" type="revolute">
    <parent link="left_deviation_link"/>
    <child link="left_wing"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="3.14159265358979" effort="1.0" velocity="8.0"/>
  </joint>

  <!-- Right wing (y > 0): the axes mirrored in y. -->
  <link name="right_stroke_link"/>
  <link name="right_deviation_link"/>
  <link name="right_wing"/>
  <joint name="right_stroke" type="revolute">
    <parent link="stroke_plane"/>
    <child link="right_stroke_link"/>
    <origin xyz="0 0.055 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.5707963267949" upper="1.5707963267949" effort="1.9" velocity="6.0"/>
  </joint>
  <joint name="right_deviation" type="revolute">
    <parent link="right_stroke_link"/>
    <child link="right_deviation_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.523598775598299" upper="0.523598775598299" effort="1.0" velocity="6.0"/>
  </joint>
  <joint name="right_rotation" type="revolute">
    <parent link="right_deviation_link"/>
    <child link="right_wing"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="3.14159265358979" effort="1.0" velocity="8.0"/>
  </joint>

  <ros2_control name="RoboFlyRig" type="system">
    <hardware>
      <!-- The lab's hardware_interface::SystemInterface: it converts each joint's position
           command (rad) to a stepper microstep index or a servo pulse (µs) through the motor
           map and the servo calibration tables, and reports the encoders' angles (rad). -->
      <plugin>robofly_hardware/RoboFlySystem</plugin>
      <param name="steps_per_rev">6400</param>
      <param name="servo_calibration_left">config/rig/servo_calibration_left.toml</param>
      <param name="servo_calibration_right">config/rig/servo_calibration_right.toml</param>
    </hardware>
    <joint name="left_stroke">
      <command_interface name="position"/>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="left_deviation">
      <command_interface name="position"/>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="left_rotation">
      <command_interface name="position"/>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="right_stroke">
      <command_interface name="position"/>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="right_deviation">
      <command_interface name="position"/>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="right_rotation">
      <command_interface name="position"/>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <!-- The 6-axis F/T sensor (e.g. an ATI Nano17 behind a Net F/T box), read by the same
         hardware interface or its own; in the sensor frame, N and N·m. -->
    <sensor name="ft_sensor">
      <state_interface name="force.x"/>
      <state_interface name="force.y"/>
      <state_interface name="force.z"/>
      <state_interface name="torque.x"/>
      <state_interface name="torque.y"/>
      <state_interface name="torque.z"/>
      <param name="frame_id">ft_sensor</param>
    </sensor>
  </ros2_control>
</robot>
